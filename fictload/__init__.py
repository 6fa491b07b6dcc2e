"""fictload: joint constraint loads of serial chains in DH notation via fictitious joints.

The public API, in the order of the data flow (every name below is importable from
``fictload`` itself; submodules are imported on first use, so ``import fictload`` is cheap):

Names and files
    resolve_model, resolve_task, bundled_models, bundled_tasks
        A model or task as a path: a file, a bundled name (``planar3r``,
        ``planar3r_pull_1N_fict``) or ``example-robot-data:<path>``; every function that
        takes a model or task file takes these too.

Robot models (DH table -> fictitious extension -> URDF -> Pinocchio)
    DHJoint, DHTable, load_table, save_table, table_from_dict
        DH tables (standard or modified convention) and their YAML/JSON files.
    FictitiousRequest, parse_request, extend
        The automated fictitious-joint extension of a DH table.
    table_to_urdf_string, write_urdf, add_fictitious_file
        DH table -> URDF; fictitious joints inserted into an existing URDF.
    RobotModel, ConstraintSite, JointTerms, model_from_table, model_from_urdf,
    model_with_fictitious, load_models
        Pinocchio models with fictload's metadata; ``load_models`` reads any source.
    bundled_table, model_path, planar_chain, human_table
        The bundled models (the paper's 3R arm, the 21-DOF human, planar chains).

Mechanics (loads on a model)
    ExternalLoad, InverseDynamics, ConstraintLoadSolver, JointLoads, StaticAnalysis
        Torques with external loads (eq. 7), constraint loads (eq. 25), statics.
    Verifier, Check, sine_motion, regular_sine_motion, embed
        Independent checks: Pinocchio's ``data.f``, replay, subtree balance, the DAE.

Planning (task -> B-spline transcription -> solver -> result)
    Task, load_task, task_from_dict, plan, PlanResult, BSplineBasis, write_outputs
        Optimal dynamic motion planning (the paper's sections 4 and 5.2).
    read_motion, read_loads, motion_loads, MotionLoads
        Loads along a recorded motion (joint angles from a CSV, e.g. motion capture).

Views
    write_view, show_view
        The 3-D view of a result or output folder: one offline HTML file (meshcat), or
        inline in a Jupyter notebook.

Solvers (know no robot)
    NLPProblem, SQPOptions, SQPResult, solve_sqp, solve_slsqp, solve_ipopt
        Our SQP on ProxSuite QPs, SciPy's SLSQP as the baseline, IPOPT (CasADi,
        optional) as the interior-point peer.

Applications
    run_sweep, expand_cases
        Parameter sweeps over task files.

Errors
    FictloadError (``source`` and ``field`` say which file and field) and its subclasses
    FileError (MissingFileError), TableError, ExtensionError, ConversionError, ModelError,
    TaskError, SolverError, UsageError, SweepError, MissingExtraError (an optional part
    used without its extra: the message names the ``pip install 'fictload[...]'``).

Example::

    import fictload
    result = fictload.plan("planar3r_pull_1N_fict")  # a bundled task's name, a file or a Task
    print(result.status, result.cost)
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_MODULES: dict[str, tuple[str, ...]] = {
    "names": ("resolve_model", "resolve_task", "bundled_models", "bundled_tasks"),
    "robot.dh": ("DHJoint", "DHTable"),
    "robot.dh_io": ("load_table", "save_table", "table_from_dict"),
    "robot.fictitious": ("FictitiousRequest", "parse_request", "extend"),
    "robot.urdf": ("table_to_urdf_string", "write_urdf"),
    "robot.urdf_fictitious": ("add_fictitious_file", "model_with_fictitious"),
    "robot.model": ("RobotModel", "ConstraintSite", "model_from_table", "model_from_urdf"),
    "robot.joint_terms": ("JointTerms",),
    "robot.loading": ("load_models",),
    "models.bundled": ("bundled_table", "model_path", "planar_chain"),
    "models.human": ("human_table",),
    "mechanics.loads": ("ExternalLoad",),
    "mechanics.dynamics": ("InverseDynamics",),
    "mechanics.constraints": ("ConstraintLoadSolver", "JointLoads"),
    "mechanics.statics": ("StaticAnalysis",),
    "mechanics.verify": ("Verifier", "Check", "sine_motion", "regular_sine_motion", "embed"),
    "planning.task": ("Task", "load_task", "task_from_dict"),
    "planning.planner": ("plan", "PlanResult"),
    "planning.bspline": ("BSplineBasis",),
    "planning.outputs": ("write_outputs",),
    "planning.recorded": ("read_motion", "read_loads", "motion_loads", "MotionLoads"),
    "view": ("write_view", "show_view"),
    "solvers.problem": ("NLPProblem", "SQPOptions", "SQPResult"),
    "solvers.sqp": ("solve_sqp",),
    "solvers.slsqp": ("solve_slsqp",),
    "solvers.ipopt": ("solve_ipopt",),
    "sweep": ("run_sweep", "expand_cases"),
    "exceptions": (
        "FictloadError", "FileError", "TableError", "ExtensionError", "ConversionError",
        "ModelError", "TaskError", "SolverError", "UsageError", "SweepError",
        "MissingFileError", "MissingExtraError",
    ),
}
_EXPORTS = {name: module for module, names in _MODULES.items() for name in names}

__all__ = [
    "BSplineBasis",
    "Check",
    "ConstraintLoadSolver",
    "ConstraintSite",
    "ConversionError",
    "DHJoint",
    "DHTable",
    "ExtensionError",
    "ExternalLoad",
    "FictitiousRequest",
    "FictloadError",
    "FileError",
    "InverseDynamics",
    "JointLoads",
    "JointTerms",
    "MissingExtraError",
    "MissingFileError",
    "ModelError",
    "MotionLoads",
    "NLPProblem",
    "PlanResult",
    "RobotModel",
    "SQPOptions",
    "SQPResult",
    "SolverError",
    "StaticAnalysis",
    "SweepError",
    "TableError",
    "Task",
    "TaskError",
    "UsageError",
    "Verifier",
    "__version__",
    "add_fictitious_file",
    "bundled_models",
    "bundled_table",
    "bundled_tasks",
    "embed",
    "expand_cases",
    "extend",
    "human_table",
    "load_models",
    "load_table",
    "load_task",
    "model_from_table",
    "model_from_urdf",
    "model_path",
    "model_with_fictitious",
    "motion_loads",
    "parse_request",
    "plan",
    "planar_chain",
    "read_loads",
    "read_motion",
    "regular_sine_motion",
    "resolve_model",
    "resolve_task",
    "run_sweep",
    "save_table",
    "show_view",
    "sine_motion",
    "solve_ipopt",
    "solve_slsqp",
    "solve_sqp",
    "table_from_dict",
    "table_to_urdf_string",
    "task_from_dict",
    "write_outputs",
    "write_urdf",
    "write_view",
]


def __getattr__(name: str) -> Any:
    # Lazy: a CLI call that only converts a table must not pay for the planner's imports.
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'fictload' has no attribute '{name}'")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


if TYPE_CHECKING:  # pragma: no cover - static analysers see the eager imports
    from .exceptions import (
        ConversionError,
        ExtensionError,
        FictloadError,
        FileError,
        MissingExtraError,
        MissingFileError,
        ModelError,
        SolverError,
        SweepError,
        TableError,
        TaskError,
        UsageError,
    )
    from .mechanics.constraints import ConstraintLoadSolver, JointLoads
    from .mechanics.dynamics import InverseDynamics
    from .mechanics.loads import ExternalLoad
    from .mechanics.statics import StaticAnalysis
    from .mechanics.verify import Check, Verifier, embed, regular_sine_motion, sine_motion
    from .models.bundled import bundled_table, model_path, planar_chain
    from .models.human import human_table
    from .names import bundled_models, bundled_tasks, resolve_model, resolve_task
    from .planning.bspline import BSplineBasis
    from .planning.outputs import write_outputs
    from .planning.planner import PlanResult, plan
    from .planning.recorded import MotionLoads, motion_loads, read_loads, read_motion
    from .planning.task import Task, load_task, task_from_dict
    from .robot.dh import DHJoint, DHTable
    from .robot.dh_io import load_table, save_table, table_from_dict
    from .robot.fictitious import FictitiousRequest, extend, parse_request
    from .robot.joint_terms import JointTerms
    from .robot.loading import load_models
    from .robot.model import ConstraintSite, RobotModel, model_from_table, model_from_urdf
    from .robot.urdf import table_to_urdf_string, write_urdf
    from .robot.urdf_fictitious import add_fictitious_file, model_with_fictitious
    from .solvers.ipopt import solve_ipopt
    from .solvers.problem import NLPProblem, SQPOptions, SQPResult
    from .solvers.slsqp import solve_slsqp
    from .solvers.sqp import solve_sqp
    from .sweep import expand_cases, run_sweep
    from .view import show_view, write_view

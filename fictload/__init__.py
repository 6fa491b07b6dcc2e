"""fictload: joint constraint loads of serial chains in DH notation via fictitious joints.

The public API, in the order of the data flow (every name below is importable from
``fictload`` itself; submodules are imported on first use, so ``import fictload`` is cheap):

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
    Verifier, Check, sine_motion
        Independent checks: Pinocchio's ``data.f``, replay, subtree balance, the DAE.

Planning (task -> B-spline transcription -> solver -> result)
    Task, load_task, task_from_dict, plan, PlanResult, BSplineBasis, write_outputs
        Optimal dynamic motion planning (the paper's sections 4 and 5.2).

Solvers (know no robot)
    NLPProblem, SQPOptions, SQPResult, solve_sqp, solve_slsqp
        Our SQP on ProxSuite QPs, and SciPy's SLSQP as the baseline.

Applications
    run_sweep, expand_cases
        Parameter sweeps over task files.

Errors
    FictloadError and its subclasses TableError, ExtensionError, ConversionError,
    ModelError, TaskError, SolverError, UsageError, SweepError.

Example::

    import fictload
    result = fictload.plan("fictload/tasks/planar3r_pull_1N_fict.yaml")  # a path or a Task
    print(result.status, result.cost)
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS: dict[str, str] = {
    # robot
    "DHJoint": "dh", "DHTable": "dh", "load_table": "dh", "save_table": "dh",
    "table_from_dict": "dh",
    "FictitiousRequest": "fictitious", "parse_request": "fictitious", "extend": "fictitious",
    "table_to_urdf_string": "urdf", "write_urdf": "urdf",
    "add_fictitious_file": "urdf_fictitious", "model_with_fictitious": "urdf_fictitious",
    "RobotModel": "model", "ConstraintSite": "model", "model_from_table": "model",
    "model_from_urdf": "model",
    "JointTerms": "joint_terms",
    "load_models": "loading",
    "bundled_table": "bundled", "model_path": "bundled", "planar_chain": "bundled",
    "human_table": "human",
    # mechanics
    "ExternalLoad": "loads", "InverseDynamics": "dynamics",
    "ConstraintLoadSolver": "constraints", "JointLoads": "constraints",
    "StaticAnalysis": "statics",
    "Verifier": "verify", "Check": "verify", "sine_motion": "verify",
    # planning
    "Task": "task", "load_task": "task", "task_from_dict": "task",
    "plan": "planner", "PlanResult": "planner",
    "BSplineBasis": "bspline", "write_outputs": "outputs",
    # solvers
    "NLPProblem": "sqp", "SQPOptions": "sqp", "SQPResult": "sqp", "solve_sqp": "sqp",
    "solve_slsqp": "sqp",
    # applications
    "run_sweep": "sweep", "expand_cases": "sweep",
    # errors
    "FictloadError": "exceptions", "TableError": "exceptions",
    "ExtensionError": "exceptions", "ConversionError": "exceptions",
    "ModelError": "exceptions", "TaskError": "exceptions", "SolverError": "exceptions",
    "UsageError": "exceptions", "SweepError": "exceptions",
}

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
    "InverseDynamics",
    "JointLoads",
    "JointTerms",
    "ModelError",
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
    "bundled_table",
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
    "parse_request",
    "plan",
    "planar_chain",
    "run_sweep",
    "save_table",
    "sine_motion",
    "solve_slsqp",
    "solve_sqp",
    "table_from_dict",
    "table_to_urdf_string",
    "task_from_dict",
    "write_outputs",
    "write_urdf",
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
    from .bspline import BSplineBasis
    from .bundled import bundled_table, model_path, planar_chain
    from .constraints import ConstraintLoadSolver, JointLoads
    from .dh import DHJoint, DHTable, load_table, save_table, table_from_dict
    from .dynamics import InverseDynamics
    from .exceptions import (
        ConversionError,
        ExtensionError,
        FictloadError,
        ModelError,
        SolverError,
        SweepError,
        TableError,
        TaskError,
        UsageError,
    )
    from .fictitious import FictitiousRequest, extend, parse_request
    from .human import human_table
    from .joint_terms import JointTerms
    from .loading import load_models
    from .loads import ExternalLoad
    from .model import ConstraintSite, RobotModel, model_from_table, model_from_urdf
    from .outputs import write_outputs
    from .planner import PlanResult, plan
    from .sqp import NLPProblem, SQPOptions, SQPResult, solve_slsqp, solve_sqp
    from .statics import StaticAnalysis
    from .sweep import expand_cases, run_sweep
    from .task import Task, load_task, task_from_dict
    from .urdf import table_to_urdf_string, write_urdf
    from .urdf_fictitious import add_fictitious_file, model_with_fictitious
    from .verify import Check, Verifier, sine_motion

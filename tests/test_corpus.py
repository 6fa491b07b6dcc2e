"""A corpus of named bad inputs run through the CLI: each exits 2 with one line that names
the file and the field (or option), and writes nothing - outputs that already exist are
left exactly as they were."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from helpers import ROOT

from fictload.cli import main

MODEL_TEXT = (ROOT / "fictload" / "models" / "planar3r.yaml").read_text()
URDF_TEXT = (ROOT / "urdf" / "planar3r.urdf").read_text()
TASK_DATA = yaml.safe_load((ROOT / "fictload" / "tasks" / "planar3r_pull_1N.yaml").read_text())
TASK_DATA["model"] = "model.yaml"  # relative to the task: the corpus folder's copy


@dataclass(frozen=True)
class Bad:
    """One bad input: files to create, the command ({d}: the folder), what the error names."""

    name: str
    files: dict[str, str | bytes]
    argv: tuple[str, ...]
    needles: tuple[str, ...]


def table(old: str, new: str) -> str:
    assert old in MODEL_TEXT, old
    return MODEL_TEXT.replace(old, new, 1)


def urdf(old: str, new: str) -> str:
    assert old in URDF_TEXT, old
    return URDF_TEXT.replace(old, new, 1)


def task(**changes) -> str:
    data = {**TASK_DATA}
    for key, value in changes.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = value
    return yaml.safe_dump(data, sort_keys=False)


J2 = "  - name: j2\n"
J2_LIMIT = ('<limit effort="4300.0" velocity="1000000000.0" lower="-3.141592653589793" '
            'upper="3.141592653589793"/>')

TABLES = [  # (name, text, needles beyond the file)
    ("table-missing-joint-type", table("    type: revolute\n", ""), ("joint j1", "'type'")),
    ("table-theta-text", table("theta: 0.0", "theta: zero"), ("joint j1", "'theta'")),
    ("table-theta-nan", table("theta: 0.0", "theta: .nan"), ("joint j1", "'theta'", "finite")),
    ("table-mass-inf", table("mass: 10.0", "mass: .inf"), ("joint j1", "'mass'")),
    ("table-mass-negative", table("mass: 10.0", "mass: -10.0"), ("joint j1", "'mass'")),
    ("table-com-two-numbers", table("com: [-0.5, 0, 0]", "com: [-0.5, 0]"),
     ("joint j1", "'com'")),
    ("table-lower-above-upper", table("lower: -3.141592653589793", "lower: 4.0"),
     ("joint j1", "'lower'")),
    ("table-effort-zero", table("effort: 8500", "effort: 0"), ("joint j1", "'effort'")),
    ("table-effort-text", table("effort: 4300", "effort: lots"), ("joint j2", "'effort'")),
    ("table-unknown-joint-key", table("    theta: 0.0", "    thetaa: 0.0"),
     ("joint j1", "thetaa", "did you mean 'theta'")),
    ("table-unknown-top-key", "conventoin: standard\n" + MODEL_TEXT,
     ("conventoin", "did you mean 'convention'")),
    ("table-bad-convention", table("convention: standard", "convention: craig"),
     ("'convention'", "craig")),
    ("table-gravity-two", table("gravity: [0, -9.81, 0]", "gravity: [0, -9.81]"),
     ("'gravity'",)),
    ("table-duplicate-joint", table(J2, "  - name: j1\n"), ("joint j1", "'name'", "duplicate")),
    ("table-joints-empty", MODEL_TEXT.split("joints:")[0] + "joints: []\n", ("'joints'",)),
    ("table-joints-mapping", MODEL_TEXT.split("joints:")[0] + "joints: {j1: 1}\n",
     ("'joints'",)),
    ("table-fictitious-yes", table("    type: revolute\n", "    type: revolute\n    "
                                   "fictitious: 'yes'\n"), ("joint j1", "'fictitious'")),
    ("table-duplicate-key", table("convention: standard\n", "convention: standard\n"
                                  "convention: modified\n"), ("duplicate key 'convention'",
                                                              "line")),
    ("table-truncated-flow", MODEL_TEXT[:MODEL_TEXT.index("com: [-0.5") + 9], ("YAML", "line")),
    ("table-top-level-list", "- 1\n- 2\n", ("expected a mapping",)),
    ("table-empty-file", "", ("expected a mapping",)),
    ("table-latin-1", ("# für\n" + MODEL_TEXT).encode("latin-1", "replace"),
     ("not UTF-8", "line 1")),
    ("table-binary", bytes(range(128, 256)), ("not UTF-8",)),
    ("table-utf16", MODEL_TEXT.encode("utf-16"), ("not UTF-8",)),
    ("table-inertia-negative", table("inertia: {ixx: 0.0,", "inertia: {ixx: -5.0,"),
     ("joint j1", "'inertia'", "negative")),
    ("table-name-with-space", table("  - name: j1\n", "  - name: j 1\n"), ("'name'",)),
    ("table-coulomb-negative", table("    type: revolute\n", "    type: revolute\n"
                                     "    coulomb: -1\n"), ("joint j1", "'coulomb'")),
]

TASKS = [  # (name, task text, needles beyond the file)
    ("task-duration-missing", task(duration=None), ("'duration'", "required")),
    ("task-duration-negative", task(duration=-1), ("'duration'", "positive")),
    ("task-duration-text", task(duration="2 s"), ("'duration'",)),
    ("task-samples-two", task(samples=2), ("'samples'",)),
    ("task-samples-huge", task(samples=10**9), ("'samples'",)),
    ("task-simpson-even", task(quadrature="simpson", samples=40), ("'samples'", "odd")),
    ("task-spline-degree-zero", task(spline={"degree": 0, "control_points": 13}),
     ("'spline.degree'",)),
    ("task-spline-too-few-rest", task(spline={"degree": 2, "control_points": 3}),
     ("'spline.control_points'",)),
    ("task-rest-to-rest-no", task(rest_to_rest="no"), ("'rest_to_rest'", "true or false")),
    ("task-cost-unknown", task(cost="power"), ("'cost'",)),
    ("task-path-type", task(path={"type": "spiral"}), ("'path.type'",)),
    ("task-path-no-to", task(path={"type": "line", "from": [0, 0, 0]}), ("'path.to'",)),
    ("task-path-short-point", task(path={"from": [0, 0], "to": [1, 0, 0]}), ("'path.from'",)),
    ("task-path-coincide", task(path={"from": [1, 0, 0], "to": [1, 0, 0]}), ("'path'",)),
    ("task-path-tolerance-zero", task(path={**TASK_DATA["path"], "tolerance": 0}),
     ("'path.tolerance'",)),
    ("task-loads-mapping", task(loads={"link": "j3_link"}), ("'loads'",)),
    ("task-load-no-link", task(loads=[{"force": [1, 0, 0]}]), ("'loads[0].link'",)),
    ("task-load-force-short", task(loads=[{"link": "j3_link", "force": [1, 0]}]),
     ("'loads[0].force'",)),
    ("task-load-frame", task(loads=[{"link": "j3_link", "frame": "body"}]),
     ("'loads[0].frame'",)),
    ("task-load-unknown-link", task(loads=[{"link": "j3_lnk", "force": [1, 0, 0]}]),
     ("'loads[0].link'",)),
    ("task-ee-unknown-link", task(end_effector={"link": "hand"}), ("'end_effector.link'",)),
    ("task-orientation-zero", task(orientation={"direction": [0, 0, 0]}),
     ("'orientation.direction'",)),
    ("task-torque-limits-word", task(torque_limits="huge"), ("'torque_limits'",)),
    ("task-torque-limits-joint", task(torque_limits={"j9": 10}), ("'torque_limits'", "j9")),
    ("task-guess-word", task(initial_guess="zero"), ("'initial_guess'",)),
    ("task-solver-name", task(solver={"name": "ipopts"}), ("'solver.name'",)),
    ("task-solver-max-iter", task(solver={"max_iter": 0}), ("'solver.max_iter'",)),
    ("task-solver-key", task(solver={"tol": 1e-6}), ("'solver.tol'", "did you mean")),
    ("task-typo-key", task(durration=2.0), ("durration", "did you mean 'duration'")),
    ("task-model-missing", task(model="nowhere.yaml"), ("'model'", "file not found")),
    ("task-model-number", task(model=3), ("'model'",)),
    ("task-fictitious-mapping", task(fictitious={"at": "j3"}), ("'fictitious'",)),
    ("task-fictitious-component", task(fictitious=[{"at": "j3", "components": ["fw"]}]),
     ("'fictitious[0]'", "fw")),
    # found by tests/test_fuzz.py: these crashed with TypeError inside the reader
    ("task-fictitious-components-null", task(fictitious=[{"at": "j3", "components": [None]}]),
     ("'fictitious[0]'", "components")),
    ("task-fictitious-components-true", task(fictitious=[{"at": "j3", "components": True}]),
     ("'fictitious[0]'", "components")),
    ("task-fictitious-at-number", task(fictitious=[{"at": 3}]), ("'fictitious[0]'", "text")),
    ("task-fictitious-joint", task(fictitious=[{"at": "j9"}]),
     ("'fictitious[0]'", "no joint 'j9'")),
    ("task-lock-on-table", task(lock=["j1"]), ("'lock'", "URDF")),
    ("task-cl-limit-no-rows", task(constraint_load_limits={"j3": {"force": 10}}),
     ("'constraint_load_limits.j3.force'",)),
    ("task-cl-weight-negative", task(constraint_load_weight={"j3": -1}),
     ("'constraint_load_weight.j3'",)),
    ("task-gravity-short", task(gravity=[0, -9.81]), ("'gravity'",)),
    ("task-description-list", task(description=[1]), ("'description'",)),
    ("task-duplicate-key", task() + "duration: 3.0\n", ("duplicate key 'duration'", "line")),
    ("task-latin-1", ("# Zugkraft für\n" + task()).encode("latin-1"), ("not UTF-8",)),
    ("task-truncated", yaml.safe_dump(TASK_DATA, default_flow_style=True)[:200],
     ("YAML", "line")),
    ("task-top-level-list", "- model\n", ("expected a mapping",)),
]

URDFS = [  # (name, URDF text, needles beyond the file)
    ("urdf-not-xml", "robot: planar3r\n", ("XML",)),
    ("urdf-root-not-robot", "<?xml version='1.0'?><model name='x'/>", ("<model>",)),
    ("urdf-no-limit", urdf(J2_LIMIT, ""), ("Joint [j2]", "does not specify limits")),
    ("urdf-unknown-parent", urdf('<parent link="j1_link"/>', '<parent link="j1_lnk"/>'),
     ("j1_lnk",)),
    ("urdf-truncated", URDF_TEXT[: len(URDF_TEXT) // 2], ("XML",)),
    ("urdf-latin-1", urdf("<robot", "<!-- Roboter für -->\n<robot").encode("latin-1"),
     ("not UTF-8",)),
    ("urdf-binary", bytes(range(256)), ("not UTF-8",)),
    ("urdf-bad-record", urdf("</joint>", '<fictload:constraint xmlns:fictload="urn:fictload:'
                                         'constraint-loads:1" joint="j1" component="fq" '
                                         'frame="child" parent_link="base_link"/></joint>'),
     ("component 'fq'",)),
]

CASES = [Bad(n, {"bad.yaml": text}, ("show", "{d}/bad.yaml"), ("{d}/bad.yaml", *needles))
         for n, text, needles in TABLES]
CASES += [Bad(f"{n}-dh2urdf", {"bad.yaml": text},
              ("dh2urdf", "{d}/bad.yaml", "-f", "j3", "-o", "{d}/out.urdf"),
              ("{d}/bad.yaml", *needles)) for n, text, needles in TABLES[:8]]
CASES += [Bad(n, {"task.yaml": text, "model.yaml": MODEL_TEXT},
              ("plan", "{d}/task.yaml", "-o", "{d}/outdir", "--quiet", "--no-plots"),
              ("{d}/task.yaml", *needles)) for n, text, needles in TASKS]
CASES += [Bad(n, {"bad.urdf": text}, ("add-fictitious", "{d}/bad.urdf", "-f", "j3", "-o",
                                      "{d}/out.urdf"), ("{d}/bad.urdf", *needles))
          for n, text, needles in URDFS]
GOOD = {"model.yaml": MODEL_TEXT, "task.yaml": task()}
# Unwritable outputs, verify's --duration/--samples and sweep's --scheduler have their own
# parametrised tests (test_reliability.py classes 2, 3, 5 and 6), not repeated here.
CASES += [
    Bad("cli-extend-no-request", GOOD, ("extend", "{d}/model.yaml"), ("--fictitious",)),
    Bad("cli-extend-bad-component", GOOD, ("extend", "{d}/model.yaml", "-f", "j3:fq", "-o",
                                           "{d}/out.yaml"), ("fq",)),
    Bad("cli-extend-actuated", GOOD, ("dh2urdf", "{d}/model.yaml", "-f", "j3:mz", "-o",
                                      "{d}/out.urdf"), ("mz", "j3")),
    Bad("cli-verify-no-request", GOOD, ("verify", "{d}/model.yaml"), ("{d}/model.yaml",
                                                                      "--fictitious")),
    Bad("cli-verify-bad-result", GOOD | {"outdir/summary.json": "{}"},
        ("verify", "{d}/task.yaml", "--result", "{d}/outdir"), ("{d}/task.yaml",
                                                                "fictitious")),
    Bad("cli-show-unknown-name", {}, ("show", "planar3x"), ("planar3x",
                                                            "did you mean 'planar3r'")),
    Bad("cli-plan-unknown-task", {}, ("plan", "planar3r_pull_1M", "-o", "{d}/outdir"),
        ("planar3r_pull_1M", "did you mean")),
    Bad("cli-show-erd-missing", {}, ("show", "example-robot-data:nope/robot.urdf"),
        ("example-robot-data:nope/robot.urdf", "robots folder")),
    Bad("cli-sweep-bad-set", GOOD, ("sweep", "{d}/task.yaml", "--set", "duration", "-o",
                                    "{d}/outdir"), ("--set", "PATH=VALUES")),
    Bad("cli-sweep-bad-case", GOOD, ("sweep", "{d}/task.yaml", "--set", "samples=9,2", "-o",
                                     "{d}/outdir"), ("case 1", "{d}/task.yaml", "'samples'")),
    Bad("cli-unknown-option", GOOD, ("plan", "{d}/task.yaml", "-o", "{d}/outdir", "--fast"),
        ("--fast",)),
]


PROGRESS = ("sweep: validating",)
"""Progress lines that may precede an error (a stage that ran before the error)."""


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """Every file under ``folder`` with its bytes and mode."""
    return {str(p.relative_to(folder)): (p.read_bytes(), p.stat().st_mode)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_the_corpus_is_large_and_named():
    assert len(CASES) >= 60
    assert len({c.name for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(case, tmp_path, capsys):
    for name, content in case.files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    # Outputs from an earlier run, which a failed run must not touch.
    (tmp_path / "out.urdf").write_text("<robot name='earlier run'/>\n")
    (tmp_path / "out.yaml").write_text("earlier: run\n")
    (tmp_path / "outdir").mkdir(exist_ok=True)
    (tmp_path / "outdir" / "trajectory.csv").write_text("t\n0\n")
    before = snapshot(tmp_path)
    argv = [a.format(d=tmp_path) for a in case.argv]
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    # One error line, last; before it at most the progress lines of stages that ran.
    *progress, error = err.splitlines()
    assert error.startswith("fictload: error: ") and err.endswith("\n"), err
    assert all(line.startswith(PROGRESS) for line in progress), err
    err = error
    for needle in case.needles:
        assert needle.format(d=tmp_path) in err, f"{needle!r} not in {err!r}"
    assert snapshot(tmp_path) == before
    assert json.dumps(sorted(p.name for p in tmp_path.iterdir())) == json.dumps(
        sorted({*(Path(n).parts[0] for n in case.files), "out.urdf", "out.yaml", "outdir"}))

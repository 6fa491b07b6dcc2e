"""The 3-D view (fictload.view): its scene, its HTML, and the page in headless Chromium."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT

from fictload.cli import main
from fictload.mechanics.verify import sine_motion
from fictload.robot.fictitious import parse_request
from fictload.robot.loading import load_models
from fictload.view import scene_from_outdir, scene_from_result, write_view
from fictload.view.browser import Shot, capture, missing_browser

MOTIONS = ROOT / "fictload" / "motions"
PLANAR3R = ROOT / "fictload" / "models" / "planar3r.yaml"
HUMAN = ROOT / "fictload" / "models" / "human21.yaml"
TASK_3R = ROOT / "fictload" / "tasks" / "planar3r_pull_1N_fict.yaml"


def _recorded_3r(folder: Path) -> Path:
    assert main(["loads", str(PLANAR3R), "--motion", str(MOTIONS / "planar3r_pull_1N_recorded"
                                                          ".csv"), "-f", "j3:fx,fy",
                 "--loads", str(MOTIONS / "planar3r_pull_1N_loads.yaml"), "-o", str(folder),
                 "--no-plots"]) == 0
    return folder


def _sine_loads(folder: Path, source: str, spec: str, load: str, samples: int,
                seed: int) -> Path:
    """``fictload loads`` on a smooth motion inside the model's limits (derivatives given),
    ``load`` the YAML mapping of one external load; returns the output folder."""
    folder.mkdir(parents=True, exist_ok=True)
    _, original = load_models(source)
    t = np.linspace(0.0, 2.0, samples)
    q, qd, qdd = sine_motion(original.lower, original.upper, 2.0, seed=seed)(t)
    motion = folder / "motion.csv"
    with motion.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["t", *(f"{k}:{n}" for k in ("q", "qd", "qdd")
                                for n in original.names)])
        writer.writerows(np.column_stack([t, q, qd, qdd]).tolist())
    loads = folder / "loads.yaml"
    loads.write_text(f"loads: [{load}]\n")
    out = folder / "out"
    assert main(["loads", source, "--motion", str(motion), "-f", spec, "--loads", str(loads),
                 "-o", str(out), "--no-plots"]) == 0
    return out


def _human_motion(folder: Path) -> Path:
    """The 21-DOF human, 500 N on the hand, loads at the elbow (as the paper's lever pull
    measures them)."""
    return _sine_loads(folder, str(HUMAN), "elbow_flex:fx,fy,fz,mx",
                       "{link: tool, force: [0, 0, 500], frame: world}", 81, seed=4)


def test_scene_from_folder_equals_scene_from_result(tmp_path):
    from fictload.planning.recorded import motion_loads, read_loads, read_motion

    folder = _recorded_3r(tmp_path / "rec")
    extended, original = load_models(PLANAR3R, [parse_request("j3:fx,fy")])
    rec = read_motion(MOTIONS / "planar3r_pull_1N_recorded.csv", ["j1", "j2", "j3"])
    result = motion_loads(extended, original, rec,
                          read_loads(MOTIONS / "planar3r_pull_1N_loads.yaml"))
    a, b = scene_from_result(result, frames=201), scene_from_outdir(folder)
    assert np.allclose(a.times, b.times) and np.allclose(a.q, b.q, atol=1e-7)
    # fx, fy measured at j3: a force arrow, no moment arrow (the wrench's mz there is the
    # motor torque, not a constraint moment).
    assert [x.name for x in a.arrows] == [x.name for x in b.arrows] == [
        "load0_force", "j3_force"]
    for x, y in zip(a.arrows, b.arrows, strict=True):
        assert np.allclose(x.origins, y.origins, atol=1e-7)
        assert np.allclose(x.vectors, y.vectors, rtol=1e-8, atol=1e-6)
    assert np.allclose(a.readouts["j3"][1], b.readouts["j3"][1], atol=1e-5)
    assert a.readouts["j3"][0] == ["fx [N]", "fy [N]", "|(fx, fy)| [N]"]
    # The view draws gravity down: the 3R's gravity is -y.
    assert np.allclose(b.gravity, [0, -9.81, 0])
    # Oracle: the arrow is the measured part of the full wrench (Pinocchio's data.f through
    # the joint, in world axes): the planar 3R's wrench has no fz, so the force arrow is
    # the whole world force, and |arrow| is the readout's |(fx, fy)|.
    jl = result.constraint_loads(a.times)["j3"]
    force = a.arrows[1].vectors
    assert np.allclose(force, jl.wrench_world[:, :3], atol=1e-6 * np.abs(force).max())
    assert np.allclose(np.linalg.norm(force, axis=1), a.readouts["j3"][1][:, 2], rtol=1e-9)
    assert np.allclose(a.arrows[1].origins, jl.frames[:, :3, 3])


def test_scene_draws_only_the_measured_components():
    """The human's elbow with fx, fy, fz, mx measured: the force arrow is the full force
    (all three measured; oracle: data.f's world wrench) and the moment arrow the mx part
    alone, along J's x axis -- not the elbow's motor torque (mz) nor my."""
    from fictload.planning.recorded import RecordedMotion, motion_loads
    from fictload.view.scene import FRAMES

    extended, original = load_models(HUMAN, [parse_request("elbow_flex:fx,fy,fz,mx")])
    t = np.linspace(0.0, 2.0, 41)
    q, qd, qdd = sine_motion(original.lower, original.upper, 2.0, seed=4)(t)
    recording = RecordedMotion(t, q, qd, qdd, tuple(original.names), "sine motion")
    result = motion_loads(extended, original, recording, ())
    scene = scene_from_result(result)
    arrows = {a.name: a for a in scene.arrows}
    assert set(arrows) == {"elbow_flex_force", "elbow_flex_moment"}
    jl = result.constraint_loads(scene.times)["elbow_flex"]
    assert len(scene.times) == FRAMES
    force, moment = arrows["elbow_flex_force"].vectors, arrows["elbow_flex_moment"].vectors
    assert np.allclose(force, jl.wrench_world[:, :3], atol=1e-7 * np.abs(force).max())
    x_axis = jl.frames[:, :3, 0]
    mx = jl.wrench[:, 3]
    assert np.allclose(moment, mx[:, None] * x_axis, atol=1e-9 * np.abs(mx).max())
    # The full moment (with the motor torque mz and my) is not what is drawn.
    assert np.abs(jl.wrench[:, 4:]).max() > 0.1 * np.abs(mx).max()
    labels, values = scene.readouts["elbow_flex"]
    assert sorted(jl.components) == ["fx", "fy", "fz", "mx"]
    assert labels == [f"{c} [{'N' if c[0] == 'f' else 'N m'}]" for c in jl.components] + [
        "|F| [N]", "|(mx)| [N m]"]
    assert np.allclose(values[:, 4], np.linalg.norm(force, axis=1), rtol=1e-6)
    assert np.allclose(values[:, 5], np.abs(mx), rtol=1e-6, atol=1e-9)


def _commands(text: str) -> list[dict]:
    """The meshcat commands a view page replays (base64 msgpack blobs), decoded."""
    import base64
    import json

    import umsgpack

    blobs = json.loads(re.search(r"var blobs = (\[.*?\]);\n", text).group(1))
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def _config(text: str) -> dict:
    import json

    return json.loads(re.search(r"const cfg = (\{.*?\});\n", text).group(1))


def _tracks(commands: list[dict]) -> dict[tuple[str, str], np.ndarray]:
    """(node path, property) -> key values over the frames, from the set_animation command."""
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    out = {}
    for entry in animation["animations"]:
        for track in entry["clip"]["tracks"]:
            out[(entry["path"], track["name"])] = np.array([k["value"] for k in track["keys"]])
    return out


def test_html_is_one_offline_file(tmp_path, capsys):
    folder = _recorded_3r(tmp_path / "rec")
    assert main(["view", str(folder), "-o", str(tmp_path / "v.html")]) == 0
    text = (tmp_path / "v.html").read_text()
    assert "offline" in capsys.readouterr().out
    # Nothing is fetched: no external script, stylesheet, image or module URL.
    assert not re.search(r"""<(script|link|img)[^>]+(src|href)\s*=\s*["']?https?:""", text)
    assert "<script src" not in text
    # The scene data in the page: the robot's meshes, one key frame per dense sample, the
    # readouts as the folder's CSV has them.
    scene = scene_from_outdir(folder)
    commands = _commands(text)
    objects = [c["path"] for c in commands if c["type"] == "set_object"]
    visuals = scene.urdf.count("<visual")
    assert visuals > 3 and sum("/robot/visuals/" in p for p in objects) == visuals
    tracks = _tracks(commands)
    assert all(len(v) == len(scene.times) for v in tracks.values())
    config = _config(text)
    assert np.allclose(config["times"], scene.times, atol=1e-6)
    assert np.allclose(config["readouts"]["j3"]["values"], scene.readouts["j3"][1], atol=1e-5)


def test_html_arrows_are_scaled_by_the_load_at_every_frame(tmp_path):
    """The arrow's parts are key-framed: the shaft's scale track plus the head's length is
    the load's magnitude times one scale, and the shaft starts at the point of action along
    the load (meshcat's animation keeps position, quaternion and scale tracks)."""
    folder = _recorded_3r(tmp_path / "rec")
    scene = scene_from_outdir(folder)
    commands = _commands(write_view(folder, tmp_path / "v.html").read_text())
    tracks = _tracks(commands)
    base = "/meshcat/fictload/arrows/"
    for arrow in scene.arrows:
        shaft = tracks[(base + arrow.name + "/shaft", ".scale")][:, 1]
        centre = tracks[(base + arrow.name + "/shaft", ".position")]
        heads = tracks[(base + arrow.name + "/head", ".scale")][:, 1]
        (head,) = [c["object"]["geometries"][0]["height"] for c in commands
                   if c["type"] == "set_object" and c["path"] == base + arrow.name + "/head"]
        length = shaft + heads * head
        mags = np.linalg.norm(arrow.vectors, axis=1)
        if arrow.name == "j3_force":
            assert np.ptp(mags) > 0.1 * mags.max(), "the load must vary for this test"
        per = length / mags
        assert np.allclose(per, per[0], rtol=1e-6), arrow.name
        units = arrow.vectors / mags[:, None]
        assert np.allclose(centre, arrow.origins + units * shaft[:, None] / 2, atol=1e-9)
    # The first frame is also the static scene: the page opens on it before any seek.
    first = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in commands
             if c["type"] == "set_transform"}
    shaft = base + "j3_force/shaft"
    assert np.allclose(first[shaft][:3, 3], tracks[(shaft, ".position")][0], atol=1e-12)
    assert np.allclose(np.linalg.norm(first[shaft][:3, :3], axis=0)[1],
                       tracks[(shaft, ".scale")][0][1], rtol=1e-9)


def test_view_of_a_missing_folder_is_a_usage_error(tmp_path, capsys):
    assert main(["view", str(tmp_path / "nothing")]) == 2
    assert "not a fictload result folder" in capsys.readouterr().err


def test_view_of_a_folder_without_the_joint_orientation_is_a_usage_error(tmp_path, capsys):
    """A folder whose loads table lacks J's orientation (written before the view drew only
    the measured components) is refused with one line naming the column, not drawn wrong."""
    folder = _recorded_3r(tmp_path / "rec")
    capsys.readouterr()
    table = folder / "constraint_loads_dense.csv"
    with table.open(newline="") as handle:
        rows = list(csv.reader(handle))
    keep = [i for i, name in enumerate(rows[0]) if ":quat_" not in name]
    assert len(keep) == len(rows[0]) - 4  # j3:quat_x, y, z, w
    with table.open("w", newline="") as handle:
        csv.writer(handle).writerows([[row[i] for i in keep] for row in rows])
    assert main(["view", str(folder), "-o", str(tmp_path / "v.html")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no column j3:quat_x" in err[0] and "rerun" in err[0], err
    assert not (tmp_path / "v.html").exists()


def _load(path: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"), dtype=int)


def _mask(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a - b).sum(axis=2) > 30


def browser_checks(html: Path, outdir: Path, t0: float, t1: float) -> dict[str, float]:
    """Open the page; measure the robot's pose change and the arrows (see the asserts)."""
    shots = [Shot("full_t0", t0), Shot("full_t1", t1),
             Shot("robot_t0", t0, ("arrows", "path_tube", "tip_trace")),
             Shot("robot_t1", t1, ("arrows", "path_tube", "tip_trace")),
             Shot("bare_t0", t0, ("robot", "arrows", "path_tube", "tip_trace")),
             Shot("noarrows_t0", t0, ("arrows",))]
    run = capture(html, shots, outdir)
    img = {name: _load(path) for name, path in run.screenshots.items()}
    robot0, robot1 = _mask(img["robot_t0"], img["bare_t0"]), _mask(img["robot_t1"],
                                                                     img["bare_t0"])
    rows, cols = np.nonzero(robot0 | robot1)
    region = (slice(rows.min(), rows.max() + 1), slice(cols.min(), cols.max() + 1))
    moved = _mask(img["robot_t0"], img["robot_t1"])[region]
    arrows = _mask(img["full_t0"], img["noarrows_t0"])
    return {"errors": run.errors, "played": run.played, "robot_px": int(robot0.sum()),
            "moved_px": int(moved.sum()), "region_px": int(moved.size),
            "arrow_px": int(arrows.sum())}


@pytest.fixture
def browser():
    """Skip, with the reason on one line, where no headless Chromium can run."""
    reason = missing_browser()
    if reason:
        pytest.skip(f"headless-browser view test skipped: {reason}")


def _assert_view(stats: dict) -> None:
    assert stats["errors"] == [], stats["errors"]
    assert stats["played"] > 0.05, "the animation did not advance after play"
    assert stats["robot_px"] > 500, "no robot on the screen"
    # Two poses: a sizeable part of the robot's region changes between the two times.
    assert stats["moved_px"] > 0.2 * stats["robot_px"], stats
    assert stats["arrow_px"] > 200, "no arrows drawn"


@pytest.mark.slow
def test_browser_recorded_3r_and_human(tmp_path, browser):
    """Headless Chromium, 3R (recorded motion) and 21-DOF human: no console error, the
    animation runs, two poses differ in the robot's region, arrows are drawn."""
    for name, folder, (t0, t1) in (("3r", _recorded_3r(tmp_path / "rec"), (0.0, 2.0)),
                                   ("human", _human_motion(tmp_path / "human"), (0.0, 1.0))):
        html = write_view(folder, folder / "view.html")
        stats = browser_checks(html, tmp_path / f"shots_{name}", t0, t1)
        print(name, stats)
        _assert_view(stats)


@pytest.mark.slow
def test_browser_planned_3r_with_plan_view(tmp_path, browser):
    """``fictload plan --view`` on the paper's 3R task, checked in the browser."""
    out = tmp_path / "plan"
    assert main(["plan", str(TASK_3R), "-o", str(out), "-q", "--no-plots", "--view"]) == 0
    stats = browser_checks(out / "view.html", tmp_path / "shots", 0.0, 2.0)
    print(stats)
    _assert_view(stats)


HIDE_ALL = ("robot", "arrows", "path_tube", "tip_trace")


def _drawn_scale(scene) -> dict:
    """Arrow length per unit of load [m/N, m/(N m)] as the page draws it."""
    import pinocchio as pin

    from fictload.view.html import arrow_scales, robot_points, scene_size

    return arrow_scales(scene, scene_size(robot_points(scene, pin.buildModelFromXML(
        scene.urdf))))


def _along(mask: np.ndarray, start: np.ndarray, end: np.ndarray) -> tuple[float, float]:
    """Extent of the mask's pixels along the on-screen segment start -> end [px]: where the
    drawn arrow begins and ends, measured from ``start`` (pixels more than 12 px off the
    segment's line are ignored)."""
    rows, cols = np.nonzero(mask)
    points = np.column_stack([cols, rows]).astype(float)
    unit = (end - start) / np.linalg.norm(end - start)
    along = (points - start) @ unit
    across = np.abs((points - start) @ np.array([-unit[1], unit[0]]))
    along = along[across < 12]
    return (float(along.min()), float(along.max())) if along.size else (np.inf, -np.inf)


def _near(mask: np.ndarray, pixel: np.ndarray, radius: int = 6) -> bool:
    """Whether the mask has a pixel within ``radius`` px of ``pixel`` (x, y)."""
    x, y = np.round(pixel).astype(int)
    window = mask[max(y - radius, 0):y + radius + 1, max(x - radius, 0):x + radius + 1]
    return bool(window.any())


@pytest.fixture(scope="module")
def seen_3r(tmp_path_factory):
    """The 3R's recorded pull in the browser, never played before the shots: the page as it
    opens, the j3 force arrow alone at the frames of its largest and smallest load, the
    robot alone at two times reached by seeking, and where the scene's points fall."""
    reason = missing_browser()
    if reason:
        pytest.skip(f"headless-browser view test skipped: {reason}")
    tmp = tmp_path_factory.mktemp("seen_3r")
    folder = _recorded_3r(tmp / "rec")
    scene = scene_from_outdir(folder)
    arrow = {a.name: a for a in scene.arrows}["j3_force"]
    scale = _drawn_scale(scene)[("constraint", "force")]
    mags = np.linalg.norm(arrow.vectors, axis=1)
    big, small = int(np.argmax(mags)), int(np.argmin(mags[1:])) + 1
    t0, t1 = scene.times[0], scene.times[len(scene.times) * 3 // 4]
    alone = ("robot", "path_tube", "tip_trace",
             *(f"arrows/{a.name}" for a in scene.arrows if a.name != "j3_force"))
    robot_only = ("arrows", "path_tube", "tip_trace")
    # Each shot has a bare background at its time (the panel's numbers change with it).
    shots = [Shot("load", None), Shot("load_arrow", None, alone),
             Shot("load_robot", None, robot_only), Shot("bare", None, HIDE_ALL)]
    for name, t, hidden in (("arrow_big", scene.times[big], alone),
                            ("arrow_small", scene.times[small], alone),
                            ("robot_t1", t1, robot_only), ("robot_t0", t0, robot_only)):
        # t1 through the panel's slider, as a user drags it; the others by seek(t).
        shots += [Shot(name, t, hidden, slider=name == "robot_t1"),
                  Shot(f"{name}_bare", t, HIDE_ALL)]
    frames = [0, big, small]
    points = np.vstack([arrow.origins[frames], arrow.origins[frames]
                        + scale * arrow.vectors[frames], scene.tip[[0, len(scene.times) * 3
                                                                    // 4]]])
    run = capture(folder / "view.html" if (folder / "view.html").exists()
                  else write_view(folder, folder / "view.html"), shots, tmp / "shots",
                  points=points)
    img = {name: _load(path) for name, path in run.screenshots.items()}
    px = run.pixels
    return {"run": run, "img": img, "mags": mags[frames], "start": px[:3], "end": px[3:6],
            "tip": px[6:], "bare": img["bare"]}


def _arrow_check(mask: np.ndarray, start: np.ndarray, end: np.ndarray) -> None:
    """The drawn arrow starts at the projected point of action and is as long on the
    screen as the projection of its load times the legend's scale."""
    expected = float(np.linalg.norm(end - start))
    first, last = _along(mask, start, end)
    assert expected > 30, "too short on the screen to measure"
    assert abs(first) < 5, f"arrow starts {first:.1f} px from its point of action"
    assert abs(last - expected) < max(5.0, 0.06 * expected), (
        f"arrow {last:.1f} px long on the screen, its load says {expected:.1f} px")


@pytest.mark.slow
def test_browser_arrow_length_follows_the_load(seen_3r):
    """j3's constraint force at its largest and smallest load (ratio > 1.3): each drawn
    from J's origin, as long as the load times the legend's scale, projected by the page's
    camera; so the on-screen lengths change in proportion to the load."""
    d, img = seen_3r, seen_3r["img"]
    assert d["run"].errors == []
    assert d["mags"][1] > 1.3 * d["mags"][2]
    lengths = []
    for k, name in ((1, "arrow_big"), (2, "arrow_small")):
        mask = _mask(img[name], img[f"{name}_bare"])
        _arrow_check(mask, d["start"][k], d["end"][k])
        lengths.append(_along(mask, d["start"][k], d["end"][k])[1])
    projected = [np.linalg.norm(d["end"][k] - d["start"][k]) for k in (1, 2)]
    print(f"|F| {d['mags'][1]:.2f} / {d['mags'][2]:.2f} N; drawn {lengths[0]:.1f} / "
          f"{lengths[1]:.1f} px; projected {projected[0]:.1f} / {projected[1]:.1f} px")
    assert lengths[0] / lengths[1] == pytest.approx(projected[0] / projected[1], rel=0.08)


@pytest.mark.slow
def test_browser_first_frame_is_drawn_on_load(seen_3r):
    """Before any seek or play: the robot is on the screen and the arrow is the first
    frame's (from J's origin, scaled by its load), not a placeholder."""
    d, img = seen_3r, seen_3r["img"]
    robot = _mask(img["load_robot"], d["bare"])
    print(f"on load: {robot.sum()} robot px")
    assert robot.sum() > 500, "no robot on the screen on load"
    assert _near(robot, d["tip"][0]), "the robot on load is not at the first pose"
    _arrow_check(_mask(img["load_arrow"], d["bare"]), d["start"][0], d["end"][0])


@pytest.mark.slow
def test_browser_seek_without_play_moves_the_robot(seen_3r):
    """Moving the slider to t = 1.5 s, never playing: the robot leaves the first pose and
    its end effector is where the kinematics puts it at that time."""
    d, img = seen_3r, seen_3r["img"]
    at0 = _mask(img["robot_t0"], img["robot_t0_bare"])
    at1 = _mask(img["robot_t1"], img["robot_t1_bare"])
    moved = at0 ^ at1
    print(f"seek: {at0.sum()} / {at1.sum()} robot px, {moved.sum()} px changed")
    assert moved.sum() > 0.2 * at0.sum(), "seek did not move the robot"
    assert _near(at1, d["tip"][1]) and _near(at0, d["tip"][0])
    assert not _near(at0, d["tip"][1], radius=2), "the test's two poses must differ"


def _ur5_motion(folder: Path) -> Path:
    """example-robot-data's UR5, 100 N down on the wrist, loads at the elbow."""
    return _sine_loads(folder, "example-robot-data:ur_description/urdf/ur5_robot.urdf",
                       "elbow_joint", "{link: wrist_3_link, force: [0, 0, -100], frame: world}",
                       41, seed=1)


@pytest.mark.slow
def test_browser_ur5_is_drawn_whole(tmp_path, browser):
    """The UR5's Collada meshes, robot alone at three times: its pixels form one body (the
    largest 8-connected piece holds >= 99 % of them) and every joint origin Pinocchio
    computes is covered by a mesh (multi-material parts -- shoulder, upper arm and wrist
    bodies -- vanished before, leaving end caps floating)."""
    import pinocchio as pin
    from scipy import ndimage

    folder = _ur5_motion(tmp_path / "ur5")
    html = write_view(folder, folder / "view.html")
    scene = scene_from_outdir(folder)
    model = pin.buildModelFromXML(scene.urdf)
    data = model.createData()
    frames = [0, len(scene.times) // 2, len(scene.times) - 1]
    joints = []
    for k in frames:
        pin.forwardKinematics(model, data, scene.q[k])
        joints.append([data.oMi[j].translation.copy() for j in range(1, model.njoints)])
    robot_only = ("arrows", "path_tube", "tip_trace")
    shots = [shot for k in frames for shot in (Shot(f"robot_{k}", scene.times[k], robot_only),
                                               Shot(f"bare_{k}", scene.times[k], HIDE_ALL))]
    run = capture(html, shots, tmp_path / "shots", points=np.vstack(joints))
    assert run.errors == []
    pixels = run.pixels.reshape(len(frames), -1, 2)
    for i, k in enumerate(frames):
        mask = _mask(_load(run.screenshots[f"robot_{k}"]), _load(run.screenshots[f"bare_{k}"]))
        labels, count = ndimage.label(mask, structure=np.ones((3, 3)))
        sizes = np.bincount(labels.ravel())[1:]
        assert mask.sum() > 2000, "no robot on the screen"
        assert sizes.max() >= 0.99 * mask.sum(), (
            f"t = {scene.times[k]:.2f} s: the robot is in {count} pieces, sizes "
            f"{sorted(sizes.tolist(), reverse=True)[:5]} px")
        print(f"t = {scene.times[k]:.2f} s: {mask.sum()} robot px, {count} piece(s)")
        uncovered = [model.names[j + 1] for j, p in enumerate(pixels[i])
                     if not _near(mask, p, radius=3)]
        assert uncovered == [], f"t = {scene.times[k]:.2f} s: no mesh at {uncovered}"


def test_show_view_is_an_inline_notebook_frame(tmp_path):
    import html as html_text

    import fictload

    folder = _recorded_3r(tmp_path / "rec")
    shown = fictload.show_view(folder, height=300)
    frame = shown._repr_html_()
    assert "height: 300px" in frame
    # The page is escaped into the attribute, so the notebook's HTML stays well formed ...
    assert "<script>" not in frame
    page = html_text.unescape(re.search(r'<iframe srcdoc="([^"]*)"', frame).group(1))
    # ... and unescaped it is the folder's view: the same scene data as write_view's page.
    written = write_view(folder, tmp_path / "v.html").read_text()
    assert _config(page) == _config(written)
    ours, theirs = _commands(page), _commands(written)
    assert [(c["type"], c.get("path")) for c in ours] == [
        (c["type"], c.get("path")) for c in theirs]
    assert _tracks(ours).keys() == _tracks(theirs).keys()
    for key, values in _tracks(ours).items():
        assert np.array_equal(values, _tracks(theirs)[key]), key


@pytest.mark.slow
def test_browser_planned_human(tmp_path, browser):
    """A planned 21-DOF human result (the lever pull, stopped after a few SLSQP iterations:
    the view, not the optimum, is under test) through write_outputs and fictload view."""
    from dataclasses import replace

    import fictload
    from fictload.planning.outputs import write_outputs

    task = fictload.load_task(ROOT / "fictload" / "tasks" / "human_lever_pull_energy.yaml")
    task = task.with_changes(solver=replace(task.solver, max_iter=10))
    result = fictload.plan(task)
    out = tmp_path / "plan"
    write_outputs(result, out, plots=False)
    assert main(["view", str(out)]) == 0
    stats = browser_checks(out / "view.html", tmp_path / "shots", 0.0, 2.0)
    print(result.status, stats)
    _assert_view(stats)

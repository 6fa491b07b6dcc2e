"""A :class:`~fictload.view.scene.Scene` as one self-contained HTML file, drawn by meshcat.

The robot is loaded and posed by Pinocchio's ``MeshcatVisualizer``; the motion is a meshcat
``Animation`` (one key frame per scene time); arrows, the end-effector trace and the path
tube are meshcat primitives. Instead of a meshcat server, a recording window collects the
commands, and the page replays them into meshcat's own viewer (``main.min.js``, shipped by
the ``meshcat`` package and inlined), the way meshcat's ``static_html`` export does -- so
the file opens offline. A small panel on top adds play/pause, a time slider and the
current constraint-load values; it drives meshcat's animator (``seek``, ``play``,
``pause``) and exposes ``window.fictloadView`` (``seek(t)``, ``play()``, ``time()``,
``setVisible(group, flag)`` for the groups ``robot``, ``arrows``, ``path_tube``,
``tip_trace``) for scripted checks.

Arrows: length proportional to magnitude, one scale per colour (external force and moment,
constraint force and moment; the largest arrow of each is :data:`ARROW_LENGTH` of the scene
size, the legend gives the scale); moments are double-headed (right-hand rule).
"""

from __future__ import annotations

import base64
import html
import json
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..files import write_text_atomic
from .scene import Scene

ARROW_LENGTH = 0.35
"""Length of the largest force (and of the largest moment) arrow, as a fraction of the
scene's size."""

COLOURS = {("external", "force"): 0xD62728, ("external", "moment"): 0x9467BD,
           ("constraint", "force"): 0x1F77B4, ("constraint", "moment"): 0x2CA02C}
"""Arrow colours: external loads red / purple, constraint force blue, moment green."""


class _RecordingWindow:
    """Stands in for meshcat's server connection: keeps every command, in order."""

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower()))


def _up_rotation(gravity: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) that turns ``-gravity`` into +z (meshcat's up)."""
    norm = np.linalg.norm(gravity)
    up = -gravity / norm if norm > 0 else np.array([0.0, 0.0, 1.0])
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(up, z)
    s, c = np.linalg.norm(axis), float(up @ z)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    return pin.exp3(axis / s * np.arctan2(s, c))


def _pose(origin: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Pose (4, 4) at ``origin`` with its y axis (three.js cylinders' axis) along
    ``direction``."""
    out = np.eye(4)
    out[:3, 3] = origin
    norm = np.linalg.norm(direction)
    if norm > 0:
        y = direction / norm
        helper = np.array([0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        x = np.cross(y, helper)
        x /= np.linalg.norm(x)
        out[:3, :3] = np.column_stack([x, y, np.cross(x, y)])
    return out


def _size(scene: Scene, points: np.ndarray) -> float:
    return float(max(np.ptp(points, axis=0).max(), 1e-3))


def _robot_points(scene: Scene, model: pin.Model) -> np.ndarray:
    data = model.createData()
    out = []
    for qk in scene.q[:: max(1, len(scene.q) // 10)]:
        pin.forwardKinematics(model, data, qk)
        out += [data.oMi[j].translation.copy() for j in range(model.njoints)]
    return np.array(out)


def render(scene: Scene) -> str:
    """The HTML text of a scene."""
    with warnings.catch_warnings():  # meshcat imports pyzmq's deprecated eventloop module
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        import meshcat.geometry as g
        from meshcat.animation import Animation
        from pinocchio.visualize import MeshcatVisualizer

    model = pin.buildModelFromXML(scene.urdf)
    visual = pin.buildGeomFromUrdfString(model, scene.urdf, pin.GeometryType.VISUAL,
                                         package_dirs=list(scene.package_dirs))
    window = _RecordingWindow()
    root = meshcat.Visualizer(window=window)
    world = root["fictload"]
    up = np.eye(4)
    up[:3, :3] = _up_rotation(scene.gravity)
    world.set_transform(up)
    # A light background so the arrows' colours stand out; meshcat's axes would read as
    # loads, so they go.
    root["/Background"].set_property("top_color", [0.98, 0.98, 0.98])
    root["/Background"].set_property("bottom_color", [0.8, 0.82, 0.86])
    root["/Axes"].set_property("visible", False)
    viz = MeshcatVisualizer(model, pin.GeometryModel(), visual)
    viz.initViewer(viewer=world)
    viz.loadViewerModel(rootNodeName="robot")
    viz.display(scene.q[0])

    points = _robot_points(scene, model)
    size = _size(scene, points)
    thick = 0.012 * size
    if scene.path is not None:
        width = max(scene.tolerance or 0.0, 0.5 * thick)
        tube = g.MeshLambertMaterial(color=0xFFBB33, opacity=0.35)
        for k in range(0, len(scene.path) - 1, max(1, len(scene.path) // 40)):
            a, b = scene.path[k], scene.path[min(k + max(1, len(scene.path) // 40),
                                                 len(scene.path) - 1)]
            if np.linalg.norm(b - a) > 1e-9:
                node = world["path_tube"][f"s{k}"]
                node.set_object(g.Cylinder(float(np.linalg.norm(b - a)), width), tube)
                node.set_transform(_pose((a + b) / 2, b - a))
    if scene.tip is not None:
        world["tip_trace"].set_object(g.Line(
            g.PointsGeometry(scene.tip.T.astype(np.float32)),
            g.LineBasicMaterial(color=0xFF7F0E, linewidth=2)))

    scale = {}
    for key in COLOURS:
        mags = [np.linalg.norm(a.vectors, axis=1).max() for a in scene.arrows
                if (a.group, a.kind) == key]
        scale[key] = ARROW_LENGTH * size / max(mags) if mags and max(mags) > 0 else 0.0
    for arrow in scene.arrows:
        material = g.MeshLambertMaterial(color=COLOURS[(arrow.group, arrow.kind)])
        node = world["arrows"][arrow.name]
        node["shaft"].set_object(g.Cylinder(1.0, 0.35 * thick), material)
        heads = ("head", "head2") if arrow.kind == "moment" else ("head",)
        for head in heads:
            node[head].set_object(g.Cylinder(3.0 * thick, radiusTop=0.0,
                                             radiusBottom=1.0 * thick), material)

    animation = Animation(default_framerate=(len(scene.times) - 1) / max(
        scene.times[-1] - scene.times[0], 1e-9))
    for k, qk in enumerate(scene.q):
        with animation.at_frame(world, k) as frame:
            viz.viewer = frame
            viz.display(qk)
            for arrow in scene.arrows:
                _arrow_frame(frame["arrows"][arrow.name], arrow.kind, arrow.origins[k],
                             arrow.vectors[k] * scale[(arrow.group, arrow.kind)], thick)
    viz.viewer = world
    world.set_animation(animation, play=False, repetitions=1)

    upright = points @ up[:3, :3].T
    centre = (upright.min(axis=0) + upright.max(axis=0)) / 2
    tool = (scene.tip if scene.tip is not None else points[-1:]).mean(axis=0) @ up[:3, :3].T
    direction = _view_direction(upright, upright[0], tool)
    return _page(scene, window.commands, centre, direction, size, scale)


def _view_direction(points: np.ndarray, base: np.ndarray, tool: np.ndarray) -> np.ndarray:
    """Camera direction (3,) from the scene centre, meshcat's z up.

    A planar motion is seen face on (across its plane, from the -y side, raised a little).
    Otherwise the camera looks across the motion's main horizontal direction from the side
    the tool is on, seen from the base (a human's right arm is not hidden behind the
    trunk), turned 30 deg and raised to show depth.
    """
    spread = points - points.mean(axis=0)
    values, axes = np.linalg.svd(spread, full_matrices=False)[1:]
    planar = values[-1] < 0.05 * values[0]
    if planar and abs(axes[-1][2]) < 0.9:
        normal = axes[-1] * np.array([1.0, 1.0, 0.0])
        normal /= np.linalg.norm(normal)
        if normal[1] > 0:  # from the -y side, like a plot with x to the right
            normal = -normal
        direction = normal + np.array([0.0, 0.0, 0.35])
        return direction / np.linalg.norm(direction)
    flat = spread[:, :2]
    minor = np.linalg.svd(flat, full_matrices=False)[2][-1]
    if minor @ (tool[:2] - base[:2]) < 0:
        minor = -minor
    turn = np.radians(30.0)
    side = np.array([np.cos(turn) * minor[0] - np.sin(turn) * minor[1],
                     np.sin(turn) * minor[0] + np.cos(turn) * minor[1], 0.0])
    direction = side + np.array([0.0, 0.0, 0.5])
    return direction / np.linalg.norm(direction)


def _arrow_frame(node, kind: str, origin: np.ndarray, vector: np.ndarray,
                 thick: float) -> None:
    length = float(np.linalg.norm(vector))
    head = min(3.0 * thick, 0.5 * length)
    shaft = max(length - head, 1e-6)
    direction = vector if length > 0 else np.array([0.0, 0.0, 1.0])
    pose = _pose(origin + direction / max(length, 1e-12) * shaft / 2, direction)
    pose[:3, :3] = pose[:3, :3] @ np.diag([1.0, shaft, 1.0])
    node["shaft"].set_transform(pose)
    tip = origin + direction / max(length, 1e-12) * (length - head / 2)
    scale = np.diag([1.0, head / (3.0 * thick), 1.0]) if length > 0 else np.diag([1e-6] * 3)
    pose = _pose(tip, direction)
    pose[:3, :3] = pose[:3, :3] @ scale
    node["head"].set_transform(pose)
    if kind == "moment":
        pose = _pose(tip - direction / max(length, 1e-12) * head, direction)
        pose[:3, :3] = pose[:3, :3] @ scale
        node["head2"].set_transform(pose)


def _page(scene: Scene, commands: list[bytes], centre: np.ndarray, view: np.ndarray,
          size: float, scale: dict[tuple[str, str], float]) -> str:
    import meshcat

    js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
    blobs = json.dumps([base64.b64encode(c).decode() for c in commands])
    readouts = {joint: {"labels": labels, "values": np.round(values, 6).tolist()}
                for joint, (labels, values) in scene.readouts.items()}
    legend = []
    for (group, kind), colour in COLOURS.items():
        if any(a.group == group and a.kind == kind for a in scene.arrows):
            unit = "N" if kind == "force" else "N m"
            per = 1.0 / scale[(group, kind)] if scale[(group, kind)] else 0.0
            legend.append(f'<span style="color:#{colour:06x}">&#9632;</span> {group} {kind} '
                          f"(1 m = {per:.4g} {unit})")
    if scene.path is not None:
        legend.append('<span style="color:#ffbb33">&#9632;</span> path tube'
                      + (f" (tolerance {1000 * scene.tolerance:.3g} mm)"
                         if scene.tolerance else ""))
    if scene.tip is not None:
        legend.append('<span style="color:#ff7f0e">&#9632;</span> end effector')
    config = {"times": np.round(scene.times, 6).tolist(), "readouts": readouts,
              "target": centre.tolist(), "view": view.tolist(), "distance": 1.4 * size}
    return _TEMPLATE.format(title=html.escape(scene.title), js=js, blobs=blobs,
                            config=json.dumps(config), legend="<br>".join(legend))


def write_html(scene: Scene, path: str | Path) -> Path:
    """Write the scene's HTML file (atomically); returns the path."""
    return write_text_atomic(Path(path), render(scene))


_TEMPLATE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; font: 13px sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#fl-panel {{ position: absolute; left: 8px; bottom: 8px; background: rgba(255,255,255,0.88);
  padding: 6px 10px; border-radius: 4px; max-width: 46vw; }}
#fl-panel table {{ border-collapse: collapse; }}
#fl-panel td {{ padding: 0 6px; text-align: right; font-variant-numeric: tabular-nums;
  white-space: nowrap; }}
#fl-slider {{ width: 260px; vertical-align: middle; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="fl-panel"><b>{title}</b><br>
<button id="fl-play">play</button>
<input id="fl-slider" type="range" min="0" max="1000" value="0">
<span id="fl-time">t = 0 s</span><br>
<div id="fl-values"></div><div>{legend}</div></div>
<script>{js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var blobs = {blobs};
for (const b of blobs) {{
  const raw = atob(b);
  const bytes = new Uint8Array(raw.length);
  for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}}
(function () {{
  const cfg = {config};
  const anim = viewer.animator;
  const t0 = cfg.times[0], t1 = cfg.times[cfg.times.length - 1];
  const slider = document.getElementById("fl-slider");
  const button = document.getElementById("fl-play");
  const c = cfg.target, d = cfg.distance;
  // meshcat's camera sits in a y-up frame: world (x, y, z) is (x, z, -y) there.
  viewer.controls.target.set(c[0], c[2], -c[1]);
  viewer.camera.position.set(c[0] + cfg.view[0] * d, c[2] + cfg.view[2] * d,
                             -c[1] - cfg.view[1] * d);
  viewer.controls.update();
  viewer.set_dirty();
  function frame(t) {{
    let k = Math.round((t - t0) / Math.max(t1 - t0, 1e-9) * (cfg.times.length - 1));
    return Math.max(0, Math.min(cfg.times.length - 1, k));
  }}
  function show(t) {{
    document.getElementById("fl-time").textContent = "t = " + t.toFixed(3) + " s";
    slider.value = Math.round(1000 * (t - t0) / Math.max(t1 - t0, 1e-9));
    const k = frame(t);
    let rows = "";
    for (const [joint, r] of Object.entries(cfg.readouts)) {{
      rows += "<tr><td style='text-align:left'><b>" + joint + "</b></td>";
      r.labels.forEach((label, i) => {{
        rows += "<td>" + label + " " + r.values[k][i].toPrecision(4) + "</td>";
      }});
      rows += "</tr>";
    }}
    document.getElementById("fl-values").innerHTML = rows ? "<table>" + rows + "</table>" : "";
  }}
  function seek(t) {{
    anim.pause();
    anim.seek(t - t0);
    anim.display_progress(t - t0);
    button.textContent = "play";
    show(t);
  }}
  slider.addEventListener("input", () => seek(t0 + slider.value / 1000 * (t1 - t0)));
  button.addEventListener("click", () => {{
    if (anim.playing) {{ anim.pause(); button.textContent = "play"; }}
    else {{
      if (anim.time >= t1 - t0 - 1e-6) anim.reset();
      anim.play(); button.textContent = "pause";
    }}
  }});
  function tick() {{
    if (anim.playing) show(t0 + anim.time);
    else if (button.textContent === "pause") button.textContent = "play";
    requestAnimationFrame(tick);
  }}
  show(t0);
  tick();
  function setVisible(name, visible) {{
    viewer.scene_tree.find(["meshcat", "fictload", name]).object.visible = visible;
    viewer.set_dirty();
  }}
  window.fictloadView = {{ seek: seek, play: () => button.click(), setVisible: setVisible,
                           time: () => t0 + anim.time, duration: t1 - t0 }};
}})();
</script>
</body>
</html>
"""

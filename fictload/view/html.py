"""A :class:`~fictload.view.scene.Scene` as one self-contained HTML file, drawn by meshcat.

The robot is loaded and posed by Pinocchio's ``MeshcatVisualizer``; the motion is a meshcat
``Animation`` (one key frame per scene time); arrows, the end-effector trace and the path
tube are meshcat primitives. Instead of a meshcat server, a recording window collects the
commands, and the page replays them into meshcat's own viewer (``main.min.js``, shipped by
the ``meshcat`` package and inlined), the way meshcat's ``static_html`` export does -- so
the file opens offline. A small panel on top adds play/pause, a time slider and the
current constraint-load values; it drives meshcat's animator (``seek``, ``play``,
``pause``) and exposes ``window.fictloadView`` (``seek(t)``, ``play()``, ``pause()``,
``time()``, ``start``, ``duration``, ``setVisible(name, flag)`` for the groups ``robot``,
``arrows``, ``path_tube``, ``tip_trace`` or one arrow ``arrows/<name>``,
``project(points)``: pixel coordinates of scene points) for scripted checks.

Arrows: from the point of action, length proportional to magnitude at every frame, one
scale per colour (external force and moment, constraint force and moment; the largest arrow
of each over the motion is :data:`ARROW_LENGTH` of the scene size, the legend gives the
scale); moments are double-headed (right-hand rule). Each arrow is a fixed unit shaft and
head that the animation poses and stretches with ``scale`` tracks (meshcat's animation
keys position, quaternion and any property; a scale inside a transform is dropped). They
are drawn over the robot (no depth test): a constraint load acts inside a joint.

The page opens on the first frame (the static scene is frame 0, and the animation's actions
are started paused there), so seeking -- the slider, ``fictloadView.seek(t)`` -- poses the
robot and the arrows without pressing play. The camera frames every joint origin over the
motion, the path, the trace and the arrows' ends.
"""

from __future__ import annotations

import base64
import html
import json
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..files import write_text_atomic
from .collada import split_materials
from .scene import Scene

ARROW_LENGTH = 0.35
"""Length of the largest force (and of the largest moment) arrow, as a fraction of the
scene's size."""

COLOURS = {("external", "force"): 0xD62728, ("external", "moment"): 0x9467BD,
           ("constraint", "force"): 0x1F77B4, ("constraint", "moment"): 0x2CA02C}
"""Arrow colours: external loads red / purple, constraint force blue, moment green."""


class _RecordingWindow:
    """Stands in for meshcat's server connection: keeps every command, in order.

    Collada meshes pass through :func:`~fictload.view.collada.split_materials` on the way
    (one material per geometry, else meshcat's viewer drops multi-material parts)."""

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack

        if hasattr(command, "dae_raw"):  # Pinocchio's DaeMeshGeometry
            command.dae_raw = split_materials(command.dae_raw)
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


def robot_points(scene: Scene, model: pin.Model) -> np.ndarray:
    """Joint origins [m] at every scene time, shape (N * njoints, 3)."""
    data = model.createData()
    out = []
    for qk in scene.q:
        pin.forwardKinematics(model, data, qk)
        out += [data.oMi[j].translation.copy() for j in range(model.njoints)]
    return np.array(out)


@dataclass(frozen=True)
class ArrowPart:
    """Where one part of an arrow goes at one time: a rigid pose and a scale.

    The parts are fixed geometries (a unit-height shaft, a head :data:`HEAD` thicknesses
    long) that meshcat's animation poses (position and quaternion tracks) and stretches
    (a ``scale`` track): the animation keeps no scale inside a transform.

    Attributes:
        pose: Rigid pose (4, 4) in the scene's frame.
        scale: Scale (3,) along the part's own axes (y: along the arrow).
    """

    pose: np.ndarray
    scale: tuple[float, float, float]


HEAD = 3.0
"""Arrowhead length, in shaft thicknesses (a shorter arrow gets a proportionally smaller
head: at most half its length)."""

HIDDEN = 1e-6
"""Scale of the parts of a zero-length arrow (three.js cannot invert a zero scale)."""


def arrow_parts(kind: str, origin: np.ndarray, vector: np.ndarray,
                thick: float) -> dict[str, ArrowPart]:
    """Shaft and head(s) of an arrow from ``origin`` [m] along ``vector`` (already scaled to
    a length [m]); moments get a second head (double-headed arrow)."""
    length = float(np.linalg.norm(vector))
    if length <= 0:
        tiny = ArrowPart(_pose(origin, np.zeros(3)), (HIDDEN,) * 3)
        return {name: tiny for name in ("shaft", "head", "head2")[:3 if kind == "moment"
                                                                    else 2]}
    unit = vector / length
    head = min(HEAD * thick, 0.5 * length)
    shaft = length - head
    shrink = head / (HEAD * thick)
    parts = {"shaft": ArrowPart(_pose(origin + unit * shaft / 2, unit), (1.0, shaft, 1.0)),
             "head": ArrowPart(_pose(origin + unit * (length - head / 2), unit),
                               (shrink,) * 3)}
    if kind == "moment":
        parts["head2"] = ArrowPart(_pose(origin + unit * (length - 1.5 * head), unit),
                                   (shrink,) * 3)
    return parts


def _key(frame, rotation: np.ndarray, translation: np.ndarray) -> None:
    """Position and quaternion key of a rigid pose in an animation frame (what meshcat's
    ``set_transform`` keys, with Pinocchio's quaternion: no eigen-solve per key)."""
    frame.set_property("position", "vector3", [float(x) for x in translation])
    frame.set_property("quaternion", "quaternion",
                       [float(x) for x in pin.Quaternion(rotation).coeffs()])  # x y z w


def _place(node, part: ArrowPart, animated: bool) -> None:
    """Pose and stretch a part: an animation frame gets a scale track beside its pose; the
    static scene takes the scale inside the transform (meshcat decomposes it)."""
    if animated:
        _key(node, part.pose[:3, :3], part.pose[:3, 3])
        node.set_property("scale", "vector3", [float(x) for x in part.scale])
    else:
        node.set_transform(part.pose @ np.diag([*part.scale, 1.0]))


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
    viz.display(scene.q[0])  # the first pose, with each mesh's scale (kept by the animation)

    points = robot_points(scene, model)
    size = scene_size(points)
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

    scale = arrow_scales(scene, size)
    for arrow in scene.arrows:
        # Drawn over the robot (no depth test, rendered last): a constraint load acts
        # inside a joint, where the meshes would hide it.
        material = g.MeshLambertMaterial(color=COLOURS[(arrow.group, arrow.kind)],
                                         depthTest=False)
        node = world["arrows"][arrow.name]
        node["shaft"].set_object(g.Cylinder(1.0, 0.35 * thick), material)
        for head in ("head", "head2") if arrow.kind == "moment" else ("head",):
            node[head].set_object(g.Cylinder(HEAD * thick, radiusTop=0.0,
                                             radiusBottom=1.0 * thick), material)
        # The first frame as the static scene: drawn as soon as the page loads.
        parts = arrow_parts(arrow.kind, arrow.origins[0],
                            arrow.vectors[0] * scale[(arrow.group, arrow.kind)], thick)
        for name, part in parts.items():
            _place(node[name], part, animated=False)
            node[name].set_property("renderOrder", 1)

    animation = Animation(default_framerate=(len(scene.times) - 1) / max(
        scene.times[-1] - scene.times[0], 1e-9))
    data, placements = model.createData(), pin.GeometryData(visual)
    names = [(viz.getViewerNodeName(obj, pin.GeometryType.VISUAL), visual.getGeometryId(
        obj.name)) for obj in visual.geometryObjects]
    for k, qk in enumerate(scene.q):
        with animation.at_frame(world, k) as frame:
            # Rigid placements only: a mesh's scale stays the one viz.display set (the
            # animation's quaternion of a scaled matrix would be wrong).
            pin.forwardKinematics(model, data, qk)
            pin.updateGeometryPlacements(model, data, visual, placements)
            for name, gid in names:
                _key(frame[name], placements.oMg[gid].rotation, placements.oMg[gid].translation)
            for arrow in scene.arrows:
                parts = arrow_parts(arrow.kind, arrow.origins[k], arrow.vectors[k]
                                    * scale[(arrow.group, arrow.kind)], thick)
                for name, part in parts.items():
                    _place(frame["arrows"][arrow.name][name], part, animated=True)
    world.set_animation(animation, play=False, repetitions=1)

    upright = points @ up[:3, :3].T
    shown = [upright]
    for extra in (scene.tip, scene.path):
        if extra is not None:
            shown.append(extra @ up[:3, :3].T)
    for arrow in scene.arrows:
        ends = arrow.origins + arrow.vectors * scale[(arrow.group, arrow.kind)]
        shown += [arrow.origins @ up[:3, :3].T, ends @ up[:3, :3].T]
    tool = (scene.tip if scene.tip is not None else points[-1:]).mean(axis=0) @ up[:3, :3].T
    camera = frame_camera(np.vstack(shown), upright, upright[0], tool, size)
    return _page(scene, window.commands, camera, scale)


def scene_size(points: np.ndarray) -> float:
    """The scene's size [m]: the largest extent of the robot's joint origins over the motion
    (:func:`robot_points`), at least a millimetre."""
    return float(max(np.ptp(points, axis=0).max(), 1e-3))


def arrow_scales(scene: Scene, size: float) -> dict[tuple[str, str], float]:
    """Length per unit of load [m/N or m/(N m)] per arrow colour: the largest arrow of a
    colour over the whole motion is :data:`ARROW_LENGTH` times ``size`` [m] long."""
    scale = {}
    for key in COLOURS:
        mags = [np.linalg.norm(a.vectors, axis=1).max() for a in scene.arrows
                if (a.group, a.kind) == key]
        scale[key] = ARROW_LENGTH * size / max(mags) if mags and max(mags) > 0 else 0.0
    return scale


FOV = 75.0
"""meshcat's camera: vertical field of view [deg]."""


MARGIN = 1.25
"""Camera distance over the least that frames the scene: room around it (the panel covers
the window's lower left)."""

MESH_PAD = 0.1
"""How far meshes reach beyond the joint origins, as a fraction of the scene's size (the
human's trunk is wide)."""

ASPECTS = (0.5, 0.75, 1.0, 4 / 3, 16 / 9, 2.5, 4.0)
"""Window aspect ratios (width / height) for which :func:`frame_camera` keeps the points
that bound the view; the page frames them for its actual window."""


@dataclass(frozen=True)
class Camera:
    """Where the page's camera looks from (meshcat's z up).

    Attributes:
        target: Point looked at [m], shape (3,).
        direction: Unit vector from the target to the camera, shape (3,).
        distance: Camera distance from the target [m] for a 1000 x 700 window.
        bounds: The points that decide the distance, in the camera's axes about the target
            (right, up, towards the scene) [m], shape (k, 3); the page computes the distance
            for its own window from them.
    """

    target: np.ndarray
    direction: np.ndarray
    distance: float
    bounds: np.ndarray


def framing_distance(bounds: np.ndarray, aspect: float) -> float:
    """Camera distance [m] that puts every point of ``bounds`` (camera axes, see
    :class:`Camera`) inside the field of view of a window ``aspect`` wide, times
    :data:`MARGIN` (the page's JavaScript computes the same)."""
    tan_v = np.tan(np.radians(FOV) / 2)
    need = np.maximum(np.abs(bounds[:, 0]) / (tan_v * aspect),
                      np.abs(bounds[:, 1]) / tan_v) - bounds[:, 2]
    return MARGIN * float(need.max())


def frame_camera(shown: np.ndarray, robot: np.ndarray, base: np.ndarray, tool: np.ndarray,
                 size: float) -> Camera:
    """A camera that frames every point of ``shown`` (robot, path, trace, arrow ends).

    The direction is :func:`_view_direction`'s. The target centres the points' extent across
    the view; the distance is :data:`MARGIN` times the least that keeps every point (widened
    by :data:`MESH_PAD` of the robot's ``size`` [m], for its meshes) inside meshcat's field of
    view :data:`FOV`.
    """
    direction = _view_direction(robot, base, tool)
    forward = -direction
    right = np.cross(forward, np.array([0.0, 0.0, 1.0]))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    centre = (shown.min(axis=0) + shown.max(axis=0)) / 2
    local = (shown - centre) @ np.column_stack([right, up, forward])
    shift = (local.min(axis=0) + local.max(axis=0)) / 2
    shift[2] = 0.0
    local -= shift
    pad = MESH_PAD * size
    local[:, :2] += np.sign(local[:, :2]) * pad
    tan_v = np.tan(np.radians(FOV) / 2)
    keep = {int(np.argmax(np.abs(local[:, 1]) / tan_v - local[:, 2]))}
    keep |= {int(np.argmax(np.abs(local[:, 0]) / (tan_v * a) - local[:, 2])) for a in ASPECTS}
    bounds = local[sorted(keep)]
    target = centre + shift[0] * right + shift[1] * up
    return Camera(target, direction, framing_distance(bounds, 1000 / 700), bounds)


def _view_direction(points: np.ndarray, base: np.ndarray, tool: np.ndarray) -> np.ndarray:
    """Camera direction (3,) from the scene centre, meshcat's z up.

    A planar motion is seen face on (across its plane, from the -y side, raised 20 deg).
    Otherwise the camera looks across the motion's main horizontal direction from the side
    the tool is on, seen from the base (a human's right arm is not hidden behind the
    trunk), turned 30 deg and raised 30 deg to show depth.
    """
    spread = points - points.mean(axis=0)
    values, axes = np.linalg.svd(spread, full_matrices=False)[1:]
    planar = values[-1] < 0.05 * values[0]
    if planar and abs(axes[-1][2]) < 0.9:
        normal = axes[-1] * np.array([1.0, 1.0, 0.0])
        normal /= np.linalg.norm(normal)
        if normal[1] > 0:  # from the -y side, like a plot with x to the right
            normal = -normal
        return _raised(normal, 20.0)
    flat = spread[:, :2]
    minor = np.linalg.svd(flat, full_matrices=False)[2][-1]
    if minor @ (tool[:2] - base[:2]) < 0:
        minor = -minor
    turn = np.radians(30.0)
    side = np.array([np.cos(turn) * minor[0] - np.sin(turn) * minor[1],
                     np.sin(turn) * minor[0] + np.cos(turn) * minor[1], 0.0])
    return _raised(side, 30.0)


def _raised(horizontal: np.ndarray, elevation: float) -> np.ndarray:
    """Unit vector ``elevation`` [deg] above the horizontal unit vector ``horizontal``."""
    e = np.radians(elevation)
    return np.cos(e) * horizontal + np.array([0.0, 0.0, np.sin(e)])


def _page(scene: Scene, commands: list[bytes], camera: Camera,
          scale: dict[tuple[str, str], float]) -> str:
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
              "target": camera.target.tolist(), "view": camera.direction.tolist(),
              "distance": camera.distance, "bounds": np.round(camera.bounds, 6).tolist(),
              "fov": FOV, "margin": MARGIN}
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
/* A readout item is a label over its value; items wrap inside the panel (a 6-component
   joint is wider than the panel may be) and keep their width while the values change. */
.fl-joint {{ margin: 2px 0; }}
.fl-item {{ display: inline-block; min-width: 6.5em; margin-right: 6px; text-align: right;
  vertical-align: top; font-variant-numeric: tabular-nums; white-space: nowrap; }}
.fl-item small {{ display: block; color: #555; }}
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
  // meshcat applies an animation only to actions that were started once (play): start
  // them paused at the first frame, so that the page opens on it and seek works at once.
  for (const action of anim.actions) action.play();
  anim.seek(0);
  anim.display_progress(0);
  // The least distance that frames the scene in this window (html.framing_distance).
  const canvas = viewer.renderer.domElement;
  const aspect = canvas.clientWidth / Math.max(canvas.clientHeight, 1) || 1000 / 700;
  const tanV = Math.tan(cfg.fov * Math.PI / 360);
  let d = 0;
  for (const b of cfg.bounds) {{
    d = Math.max(d, Math.max(Math.abs(b[0]) / (tanV * aspect), Math.abs(b[1]) / tanV) - b[2]);
  }}
  d = d > 0 ? cfg.margin * d : cfg.distance;
  const c = cfg.target;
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
      rows += "<div class='fl-joint'><b>" + joint + "</b><br>";
      r.labels.forEach((label, i) => {{
        rows += "<span class='fl-item'><small>" + label + "</small>" +
                r.values[k][i].toPrecision(4) + "</span>";
      }});
      rows += "</div>";
    }}
    document.getElementById("fl-values").innerHTML = rows;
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
  function node(name) {{
    return viewer.scene_tree.find(["meshcat", "fictload", ...name.split("/")]).object;
  }}
  function setVisible(name, visible) {{
    node(name).visible = visible;
    viewer.set_dirty();
  }}
  // Pixel coordinates (from the canvas' top left) of points given in the scene's frame.
  function project(points) {{
    const world = node("robot").parent, canvas = viewer.renderer.domElement;
    world.updateMatrixWorld(true);
    viewer.camera.updateMatrixWorld(true);
    const Vector3 = world.position.constructor;
    return points.map((p) => {{
      const v = new Vector3(p[0], p[1], p[2]).applyMatrix4(world.matrixWorld)
        .project(viewer.camera);
      return [(v.x + 1) / 2 * canvas.clientWidth, (1 - v.y) / 2 * canvas.clientHeight];
    }});
  }}
  window.fictloadView = {{ seek: seek, play: () => button.click(), pause: () => anim.pause(),
                           setVisible: setVisible, project: project,
                           time: () => t0 + anim.time, start: t0, duration: t1 - t0 }};
}})();
</script>
</body>
</html>
"""

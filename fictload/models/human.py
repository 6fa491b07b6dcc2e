"""A 21-DOF torso + right-arm human model in standard DH, from anthropometric inputs.

Like the paper's Santos model (section 6, Fig. 12): 12 spine DOF (four levels of three
rotations), clavicle 2, shoulder 3, elbow 2 (flexion, then pronation/supination about the
forearm's long axis), wrist 2. :func:`human_table` scales the segment parameters of
de Leva (1996) (male, Table 4) to a stature and body mass; ``fictload/models/human21.yaml``
is its output at 1.75 m, 75 kg (``scripts/make_human.py``).

Global frame (world)
    Right-handed, origin at the base of the spine (the L5/S1 joint centre), **Y up,
    Z forward, X to the subject's left** (the right arm is on the -X side). Gravity is
    ``[0, -9.81, 0]`` m/s^2. The table's ``base`` rotates DH frame {0} into this frame
    (z_0 is the first joint's axis, +Z).

Zero posture (all q = 0)
    Standing upright with a straight, vertical spine; right arm hanging vertically from
    the shoulder, elbow fully extended, forearm in neutral rotation (palm facing the thigh,
    thumb forward), wrist straight. All joint limits are relative to this zero.

Joint order and positive senses
    The order follows the paper's Fig. 14 numbering (q2 torso flexion, axial rotations
    q3/q6/q9/q12, q14 clavicle elevation, q15 shoulder flexion, q16 shoulder abduction,
    q18 elbow flexion, q21 wrist flexion):

    =====  ===================  ===================================================
    q      joint                positive sense (axis at q = 0)
    =====  ===================  ===================================================
    1-3    spine1_lat/flex/rot  L5/S1: bend right (+Z) / flex forward (+X) / turn the
                                front of the trunk to the left (+Y)
    4-6    spine2_*             T12/L1, same senses
    7-9    spine3_*             T6/T7, same senses
    10-12  spine4_*             T1/T2, same senses
    13     clavicle_prot        protraction (+Y through the sternoclavicular joint)
    14     clavicle_elev        elevation (-Z through the sternoclavicular joint)
    15     shoulder_flex        flexion (-X through the shoulder joint centre)
    16     shoulder_abd         abduction (-Z)
    17     shoulder_rot         external rotation (-Y, down the humerus)
    18     elbow_flex           flexion (-X through the elbow joint centre)
    19     elbow_pron           supination (-Y, down the forearm, elbow -> wrist);
                                negative is pronation. d = forearm length (0.247 m)
    20     wrist_dev            radial deviation (-X through the wrist joint centre)
    21     wrist_flex           flexion, towards the palm (+Z)
    =====  ===================  ===================================================

    Long-axis rotations of the right arm use the distally pointing axis, so positive is
    outward rotation (external rotation, supination) and the DH offsets d are positive.

Segments and masses (de Leva 1996, Table 4, males; lengths scaled by stature / 1.741 m)
    * spine1 (lumbar link) carries the lower trunk (OMPH-MIDH, 11.17 %), spine2 the
      middle trunk (XYPH-OMPH, 16.33 %), spine3 the upper trunk (SUPR-XYPH, 15.96 %; it
      includes the shoulder girdle), spine4 the head and neck (VERT-CERV, 6.94 %): the
      model has no neck joint, so the head moves with the top spine level. The clavicle
      links are massless (their mass is in de Leva's upper trunk).
    * shoulder_rot carries the upper arm (2.71 %), elbow_pron the forearm (1.62 %),
      wrist_flex the hand (0.61 %).
    * Centres of mass lie on the segments' longitudinal axes at de Leva's fractions; the
      trunk centres of mass are on the (straight) spine line, i.e. no anteroposterior
      offset, a simplification. The lower-trunk centre of mass (largely pelvis) lies
      below L5/S1 but moves with the lumbar link so that the whole de Leva trunk is
      carried; its lever arm is small (0.043 m at 1.741 m).
    * Radii of gyration: de Leva's "sagittal" radius is taken about the anteroposterior
      axis, "transverse" about the mediolateral axis, "longitudinal" about the segment's
      long axis (Zatsiorsky's axis naming; de Leva's table does not say, and for the
      hand this reading gives the largest moment about the palm normal, as it should).
      Forearm and hand hang in neutral rotation at q = 0, so their anatomical
      anteroposterior axis (palm normal) is world X there.

Known discrepancy with the paper
    de Leva's forearm + hand is 1.62 % + 0.61 % = 2.23 % of body mass, 1.67 kg at 75 kg;
    the paper's validation uses 2.2 kg (weight 21.56 N), which is 2.23 % of about 99 kg.
    The default keeps de Leva at 75 kg; ``forearm_hand_mass=2.2`` reproduces the paper's
    value (forearm and hand scaled together, inertias with them). The paper's forearm
    length 0.247 m is the default ``forearm_length``; de Leva's elbow-to-wrist joint
    centre distance is 0.2689 m x stature / 1.741 m (0.270 m at 1.75 m), obtained with
    ``forearm_length=None``.

The numbers and their sources are in the module-level tables :data:`DE_LEVA_MALE`,
:data:`GEOMETRY` and :data:`JOINT_SPECS` (ranges of motion and torque limits); each DH
row's ``source`` repeats what applies to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..robot.dh import DHJoint, DHTable
from ..robot.fictitious import solve_row

DE_LEVA_STATURE = 1.741
"""de Leva's (1996) reference stature of the male sample [m]; lengths scale by h / 1.741."""

DE_LEVA_MASS = 73.0
"""de Leva's (1996) reference body mass of the male sample [kg] (for information)."""

PAPER_FOREARM_LENGTH = 0.247
"""Forearm length of the paper's Santos model, Table 3 row 23 "24.7 + q23" cm [m]."""

PAPER_FOREARM_HAND_MASS = 2.2
"""Forearm + hand mass the paper uses in its Table 4 check (weight 21.56 N) [kg]."""

GRIP_OFFSET = 0.08
"""Wrist joint centre to the grip point along the hand, at 1.75 m stature [m]."""

REFERENCES: dict[str, str] = {
    "de Leva 1996": "de Leva P. (1996) Adjustments to Zatsiorsky-Seluyanov's segment inertia "
                    "parameters. J. Biomech. 29(9):1223-1230 (Table 4, males)",
    "AAOS 1965": "American Academy of Orthopaedic Surgeons (1965) Joint Motion: Method of "
                 "Measuring and Recording; values as reprinted in Greene W.B., Heckman J.D. "
                 "(eds.) (1994) The Clinical Measurement of Joint Motion, AAOS",
    "Neumann 2010": "Neumann D.A. (2010) Kinesiology of the Musculoskeletal System, 2nd ed., "
                    "Mosby (shoulder complex chapter: sternoclavicular joint motion)",
    "Chaffin 2006": "Chaffin D.B., Andersson G.B.J., Martin B.J. (2006) Occupational "
                    "Biomechanics, 4th ed., Wiley (mean static strength moments of males, "
                    "data of Stobbe T.J. 1982)",
    "Askew 1987": "Askew L.J., An K.N., Morrey B.F., Chao E.Y. (1987) Isometric elbow strength "
                  "in normal individuals. Clin. Orthop. Relat. Res. 222:261-266",
    "Delp 1996": "Delp S.L., Grierson A.E., Buchanan T.S. (1996) Maximum isometric moments "
                 "generated by the wrist muscles in flexion-extension and radial-ulnar "
                 "deviation. J. Biomech. 29(10):1371-1375",
}
"""Full citations of the short keys used in :data:`JOINT_SPECS` and the rows' ``source``."""

@dataclass(frozen=True)
class Segment:
    """Inertial parameters of one de Leva (1996) segment (Table 4, males).

    Attributes:
        name: Segment name.
        endpoints: de Leva's proximal and distal landmarks (origin first).
        length: Longitudinal length at the reference stature 1.741 m [m].
        mass: Mass as a fraction of body mass [-].
        com: Centre-of-mass distance from the first endpoint, fraction of the length [-].
        r_sag: Radius of gyration about the anteroposterior axis, fraction of length [-].
        r_trans: Radius of gyration about the mediolateral axis, fraction of length [-].
        r_long: Radius of gyration about the longitudinal axis, fraction of length [-].
    """

    name: str
    endpoints: tuple[str, str]
    length: float
    mass: float
    com: float
    r_sag: float
    r_trans: float
    r_long: float

    def describe(self) -> str:
        """One-line citation of the numbers used."""
        return (f"{self.name} ({self.endpoints[0]}-{self.endpoints[1]}, "
                f"{self.length * 1000:.1f} mm at 1.741 m): mass {self.mass * 100:.2f} %, "
                f"CM {self.com * 100:.2f} % from {self.endpoints[0]}, r_sag/r_trans/r_long "
                f"{self.r_sag * 100:.1f}/{self.r_trans * 100:.1f}/{self.r_long * 100:.1f} % "
                "of length [de Leva 1996]")


DE_LEVA_MALE: dict[str, Segment] = {
    "lower_trunk": Segment("lower trunk", ("OMPH", "MIDH"), 0.1457, 0.1117, 0.6115,
                           0.615, 0.551, 0.587),
    "middle_trunk": Segment("middle trunk", ("XYPH", "OMPH"), 0.2155, 0.1633, 0.4502,
                            0.482, 0.383, 0.468),
    "upper_trunk": Segment("upper trunk", ("SUPR", "XYPH"), 0.1707, 0.1596, 0.2999,
                           0.716, 0.454, 0.659),
    "head": Segment("head and neck", ("VERT", "CERV"), 0.2429, 0.0694, 0.5002,
                    0.303, 0.315, 0.261),
    "upper_arm": Segment("upper arm", ("SJC", "EJC"), 0.2817, 0.0271, 0.5772,
                         0.285, 0.269, 0.158),
    "forearm": Segment("forearm", ("EJC", "WJC"), 0.2689, 0.0162, 0.4574,
                       0.276, 0.265, 0.121),
    "hand": Segment("hand", ("WJC", "MET3"), 0.0862, 0.0061, 0.7900,
                    0.628, 0.513, 0.401),
}
"""de Leva (1996) Table 4, male values. Landmarks: VERT vertex, CERV C7 spinous process,
SUPR suprasternale, XYPH xiphion, OMPH omphalion, MIDH mid-point of the hip joint centres,
SJC/EJC/WJC shoulder/elbow/wrist joint centres, MET3 third metacarpale. The whole trunk
(SUPR-MIDH 531.9 mm, 43.46 %) is the sum of the three trunk parts (lengths and masses)."""

BODY_SEGMENTS: dict[str, str] = {
    "spine1_rot": "lower_trunk",
    "spine2_rot": "middle_trunk",
    "spine3_rot": "upper_trunk",
    "spine4_rot": "head",
    "shoulder_rot": "upper_arm",
    "elbow_pron": "forearm",
    "wrist_flex": "hand",
}
"""Which DH row (link) carries which de Leva segment; every other link is massless."""

GEOMETRY: dict[str, tuple[float, str]] = {
    # Heights above MIDH (the hip-joint-centre line) at the reference stature 1.741 m.
    "L5S1": (0.100, "assumed: L5/S1 about 0.10 m above the hip joint centres (typical "
                    "pelvic geometry; not a de Leva landmark)"),
    "T12L1": (0.280, "assumed: lumbar spine L1-L5 with discs about 0.18 m"),
    "T6T7": (0.430, "assumed: about mid-way up the thoracic spine"),
    "T1T2": (0.575, "assumed: about 0.03 m below CERV (C7 spinous process)"),
    "OMPH": (0.1457, "de Leva 1996: lower trunk OMPH-MIDH 145.7 mm"),
    "XYPH": (0.3612, "de Leva 1996: + middle trunk XYPH-OMPH 215.5 mm"),
    "SUPR": (0.5319, "de Leva 1996: + upper trunk SUPR-XYPH 170.7 mm (trunk 531.9 mm)"),
    "CERV": (0.6033, "de Leva 1996: trunk CERV-MIDH 603.3 mm"),
    # Sternoclavicular (SC) and shoulder joint centres (SJC), right side.
    "SC_height": (0.520, "assumed: SC joint just below SUPR"),
    "SC_lateral": (0.020, "assumed: SC joint 0.02 m right of the midline"),
    "SC_forward": (0.070, "assumed: SC joint 0.07 m anterior of the spine line"),
    "SJC_height": (0.505, "assumed: SJC about 0.04 m below the acromion, ~0.03 m below SUPR"),
    "SJC_lateral": (0.175, "assumed: SJC 0.175 m right of the midline (joint centres "
                           "~0.35 m apart; biacromial breadth ~0.40 m)"),
    "SJC_forward": (0.020, "assumed: SJC 0.02 m anterior of the spine line"),
}
"""Joint-centre geometry at the reference stature 1.741 m [m] and where each number comes
from. Only the de Leva lengths are published values; the rest are documented modelling
assumptions. All are scaled by stature / 1.741 m."""


@dataclass(frozen=True)
class JointSpec:
    """Range of motion and strength of one DH joint.

    Attributes:
        lower: Lower limit relative to the zero posture [deg].
        upper: Upper limit [deg].
        rom_source: Where the range comes from.
        effort: Symmetric torque limit |tau| [N m] (the stronger direction).
        effort_source: Where the strength comes from, with both directions if known.
    """

    lower: float
    upper: float
    rom_source: str
    effort: float
    effort_source: str


_SPINE_ROM = ("thoracolumbar totals flexion 80, extension 25, lateral bending 35 and "
              "rotation 45 deg each side shared equally over the four levels (approximate) "
              "[AAOS 1965]")
_TRUNK = ("approximate: whole-trunk male static strength about L5/S1 (flexion ~145, extension "
          "~225, lateral bending ~185 N m [Chaffin 2006]; axial rotation ~80 N m, assumed), "
          "used unchanged at every level")
_ARM = "approximate male mean static strength, of the order of [Chaffin 2006]"

_SPINE_SPECS: dict[str, JointSpec] = {}
for _k in range(1, 5):
    _SPINE_SPECS[f"spine{_k}_lat"] = JointSpec(-35 / 4, 35 / 4, _SPINE_ROM, 185.0, _TRUNK)
    _SPINE_SPECS[f"spine{_k}_flex"] = JointSpec(-25 / 4, 80 / 4, _SPINE_ROM, 225.0, _TRUNK)
    _SPINE_SPECS[f"spine{_k}_rot"] = JointSpec(-45 / 4, 45 / 4, _SPINE_ROM, 80.0, _TRUNK)

JOINT_SPECS: dict[str, JointSpec] = {
    **_SPINE_SPECS,
    "clavicle_prot": JointSpec(-15, 15, "protraction/retraction ~15 deg each way "
                               "(approximate) [Neumann 2010]", 60.0,
                               "assumed ~60 N m (no direct joint-torque data)"),
    "clavicle_elev": JointSpec(-10, 45, "elevation ~45, depression ~10 deg (approximate) "
                               "[Neumann 2010]", 60.0,
                               "assumed ~60 N m (no direct joint-torque data)"),
    "shoulder_flex": JointSpec(-60, 180, "flexion 180, extension 60 deg [AAOS 1965]", 70.0,
                               f"{_ARM}: flexion/extension ~60-90 N m, 70 used"),
    "shoulder_abd": JointSpec(-30, 180, "abduction 180 deg [AAOS 1965]; adduction past the "
                              "trunk (needs some flexion) assumed 30 deg", 65.0,
                              f"{_ARM}: abduction ~65 N m"),
    "shoulder_rot": JointSpec(-70, 90, "external rotation 90 (positive), internal 70 deg "
                              "[AAOS 1965]", 50.0,
                              f"{_ARM}: internal ~50, external ~35 N m"),
    "elbow_flex": JointSpec(0, 150, "flexion 0-150 deg [AAOS 1965]", 77.0,
                            "male mean static strength at 90 deg: flexion ~77, extension ~46 "
                            "N m [Chaffin 2006]"),
    "elbow_pron": JointSpec(-80, 80, "supination 80 (positive), pronation 80 deg [AAOS 1965]",
                            10.0, "approximate: male isometric pronation/supination of the "
                            "order of 10 N m [Askew 1987]"),
    "wrist_dev": JointSpec(-30, 20, "radial deviation 20 (positive), ulnar 30 deg "
                           "[AAOS 1965]", 11.0,
                           "maximum isometric radial deviation 11.0, ulnar 9.5 N m [Delp 1996]"),
    "wrist_flex": JointSpec(-70, 80, "flexion 80 (positive), extension 70 deg [AAOS 1965]",
                            12.2, "maximum isometric flexion 12.2, extension 7.1 N m "
                            "[Delp 1996]"),
}
"""Joint ranges [deg] and torque limits [N m] with sources, in chain order. Torque limits
are symmetric (|tau| <= effort, the stronger direction); several are approximate, as
stated in their source text. The paper ignores torque limits in its human example."""

JOINT_NAMES: tuple[str, ...] = tuple(JOINT_SPECS)
"""The 21 joint names in chain order."""

_LEVELS = (("spine1", "L5S1", "L5/S1"), ("spine2", "T12L1", "T12/L1"),
           ("spine3", "T6T7", "T6/T7"), ("spine4", "T1T2", "T1/T2"))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _frame(origin: np.ndarray, z: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, 0], out[:3, 1], out[:3, 2], out[:3, 3] = x, np.cross(z, x), z, origin
    return out


def _next_frame(prev: np.ndarray, point: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Standard-DH frame {i} whose z is the line (point, z), after frame {i-1} = ``prev``."""
    o0, z0, x0 = prev[:3, 3], prev[:3, 2], prev[:3, 0]
    cross = np.cross(z0, z)
    if np.linalg.norm(cross) > 1e-12:
        # closest points of the two lines: o0 + s z0 and point + t z
        w = o0 - point
        b = z0 @ z
        s = (b * (z @ w) - (z0 @ w)) / (1 - b * b)
        t = ((z @ w) - b * (z0 @ w)) / (1 - b * b)
        p, q = o0 + s * z0, point + t * z
        if np.linalg.norm(q - p) > 1e-12:
            x = _unit(q - p)
        else:
            x = _unit(cross)
            x = x if x @ x0 >= -1e-12 else -x
        return _frame(q, z, x)
    q = point + ((o0 - point) @ z) * z  # foot of the perpendicular from o0
    v = q - o0
    x = _unit(v) if np.linalg.norm(v) > 1e-12 else x0
    return _frame(q, z, x)


def _tidy(values: np.ndarray) -> np.ndarray:
    """Drop rounding dust (|x| < 1e-15), as the file writer does, so files round-trip."""
    return np.where(np.abs(values) < 1e-15, 0.0, values)


def _inertia(seg: Segment, mass: float, length: float, neutral_forearm: bool) -> np.ndarray:
    """Principal inertia about the COM in world axes at the zero posture [kg m^2]."""
    i_sag, i_trans, i_long = (mass * (r * length) ** 2 for r in (seg.r_sag, seg.r_trans,
                                                                 seg.r_long))
    if neutral_forearm:  # anatomical AP axis (palm normal) is world X, ML is world Z
        return np.diag([i_sag, i_long, i_trans])
    return np.diag([i_trans, i_long, i_sag])  # X mediolateral, Y long, Z anteroposterior


def human_table(height: float = 1.75, mass: float = 75.0, *,
                forearm_length: float | None = PAPER_FOREARM_LENGTH,
                forearm_hand_mass: float | None = None,
                grip: float | None = None, name: str = "human21") -> DHTable:
    """Standard-DH table of the 21-DOF torso + right arm (see the module docstring).

    Args:
        height: Stature [m]; de Leva lengths and the joint geometry scale by height / 1.741.
        mass: Body mass [kg]; segment masses are de Leva's fractions of it.
        forearm_length: Elbow-to-wrist joint-centre distance [m], the d of ``elbow_pron``
            (default the paper's 0.247 m); ``None`` uses de Leva's 0.2689 m x height / 1.741.
            The forearm's centre of mass and radii of gyration scale with it.
        forearm_hand_mass: Override of forearm + hand mass [kg] (e.g. the paper's 2.2);
            both are scaled by the same factor. ``None`` keeps de Leva (2.23 % of ``mass``).
        grip: Wrist joint centre to grip point along the hand [m]; default 0.08 m x
            height / 1.75 (the tool frame).
        name: Table name.

    Returns:
        The table; gravity ``[0, -9.81, 0]``, ``base`` maps DH frame {0} to the global frame
        (origin L5/S1, Y up, Z forward, X left), ``tool`` is the grip point.

    Raises:
        ValueError: Non-positive height, mass or lengths.
    """
    for label, value in (("height", height), ("mass", mass), ("forearm_length", forearm_length),
                         ("forearm_hand_mass", forearm_hand_mass), ("grip", grip)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ValueError(f"human_table: {label} must be a positive number, got {value!r}")
    s = height / DE_LEVA_STATURE
    seg = DE_LEVA_MALE
    geo = {key: value * s for key, (value, _) in GEOMETRY.items()}
    base_h = geo["L5S1"]

    def up(key: str) -> float:
        return geo[key] - base_h  # height above L5/S1 [m]

    l_ua = seg["upper_arm"].length * s
    l_fa = seg["forearm"].length * s if forearm_length is None else forearm_length
    l_hand = seg["hand"].length * s
    grip = GRIP_OFFSET * (height / 1.75) if grip is None else grip

    ex, ey, ez = np.eye(3)
    levels = [np.array([0.0, up(key), 0.0]) for _, key, _ in _LEVELS]
    sc = np.array([-geo["SC_lateral"], up("SC_height"), geo["SC_forward"]])
    sjc = np.array([-geo["SJC_lateral"], up("SJC_height"), geo["SJC_forward"]])
    ejc = sjc - l_ua * ey
    wjc = ejc - l_fa * ey

    axes: list[tuple[str, np.ndarray, np.ndarray, str]] = []
    for (prefix, _, label), point in zip(_LEVELS, levels, strict=True):
        axes += [(f"{prefix}_lat", point, ez, f"{label} lateral bending, +Z: bend right"),
                 (f"{prefix}_flex", point, ex, f"{label} flexion/extension, +X: flex forward"),
                 (f"{prefix}_rot", point, ey, f"{label} axial rotation, +Y: turn left")]
    axes += [
        ("clavicle_prot", sc, ey, "sternoclavicular protraction/retraction, +Y: protraction"),
        ("clavicle_elev", sc, -ez, "sternoclavicular elevation/depression, -Z: elevation"),
        ("shoulder_flex", sjc, -ex, "shoulder flexion/extension, -X: flexion"),
        ("shoulder_abd", sjc, -ez, "shoulder abduction/adduction, -Z: abduction"),
        ("shoulder_rot", sjc, -ey, "humeral rotation about the humerus (down): external"),
        ("elbow_flex", ejc, -ex, "elbow flexion/extension, -X: flexion"),
        ("elbow_pron", ejc, -ey, "forearm rotation about elbow->wrist: supination "
                                 "(negative: pronation); d = forearm length"),
        ("wrist_dev", wjc, -ex, "wrist radial/ulnar deviation, -X: radial"),
        ("wrist_flex", wjc, ez, "wrist flexion/extension, +Z: flexion (palm side)"),
    ]
    assert tuple(a[0] for a in axes) == JOINT_NAMES

    # DH frames at q = 0 in the world: {0} on the first axis, x_0 = x_1 (theta_1 = 0).
    first = _frame(axes[0][1], axes[0][2], _unit(np.cross(axes[0][2], axes[1][2])))
    frames = [first]
    lines = [(p, z) for _, p, z, _ in axes[1:]] + [(wjc, -ey)]  # z_n runs down the hand
    for point, z in lines:
        frames.append(_next_frame(frames[-1], point, z))

    # Bodies: mass [kg], centre of mass in the world at q = 0 [m], inertia in world axes.
    arm_scale = 1.0
    if forearm_hand_mass is not None:
        arm_scale = forearm_hand_mass / ((seg["forearm"].mass + seg["hand"].mass) * mass)
    lt, mt, ut, hd = (seg[k] for k in ("lower_trunk", "middle_trunk", "upper_trunk", "head"))
    bodies = {
        "lower_trunk": (lt.mass * mass, up("OMPH") - lt.com * lt.length * s, lt.length * s),
        "middle_trunk": (mt.mass * mass, up("XYPH") - mt.com * mt.length * s, mt.length * s),
        "upper_trunk": (ut.mass * mass, up("SUPR") - ut.com * ut.length * s, ut.length * s),
        "head": (hd.mass * mass, up("CERV") + (1 - hd.com) * hd.length * s, hd.length * s),
    }
    com_world = {key: np.array([0.0, h, 0.0]) for key, (_, h, _) in bodies.items()}
    seg_mass = {key: m for key, (m, _, _) in bodies.items()}
    seg_len = {key: length for key, (_, _, length) in bodies.items()}
    seg_mass["upper_arm"], seg_len["upper_arm"] = seg["upper_arm"].mass * mass, l_ua
    com_world["upper_arm"] = sjc - seg["upper_arm"].com * l_ua * ey
    seg_mass["forearm"], seg_len["forearm"] = seg["forearm"].mass * mass * arm_scale, l_fa
    com_world["forearm"] = ejc - seg["forearm"].com * l_fa * ey
    seg_mass["hand"], seg_len["hand"] = seg["hand"].mass * mass * arm_scale, l_hand
    com_world["hand"] = wjc - seg["hand"].com * l_hand * ey

    joints = []
    for i, (jname, _, _, axis_text) in enumerate(axes):
        params = solve_row("standard", frames[i], frames[i + 1])
        if params is None:  # pragma: no cover - construction guard
            raise RuntimeError(f"human_table: no DH row reaches the frame of {jname}")
        spec = JOINT_SPECS[jname]
        values = dict(zip(("theta", "d", "a", "alpha"), params, strict=True))
        source = [f"axis: {axis_text}",
                  f"range {spec.lower:g}..{spec.upper:g} deg: {spec.rom_source}",
                  f"effort {spec.effort:g} N m: {spec.effort_source}"]
        if jname == "elbow_pron":
            source.append("d: forearm length " + (
                f"{l_fa:.4g} m (paper, Table 3 row 23 '24.7 + q23' cm)"
                if forearm_length == PAPER_FOREARM_LENGTH else f"{l_fa:.4g} m"))
        extra = {}
        key = BODY_SEGMENTS.get(jname)
        if key is not None:
            rot, origin = frames[i + 1][:3, :3], frames[i + 1][:3, 3]
            inertia = _inertia(seg[key], seg_mass[key], seg_len[key],
                               neutral_forearm=key in ("forearm", "hand"))
            extra = {"mass": seg_mass[key], "com": _tidy(rot.T @ (com_world[key] - origin)),
                     "inertia": _tidy(rot.T @ inertia @ rot)}
            body = f"body: {seg[key].describe()}"
            if key in ("forearm", "hand") and forearm_hand_mass is not None:
                body += f"; mass scaled so forearm + hand = {forearm_hand_mass:g} kg"
            if key == "forearm":
                body += f"; CM and radii as fractions of the modelled length {l_fa:.4g} m"
            source.append(body)
        joints.append(DHJoint(
            name=jname, type="revolute", **values,
            lower=math.radians(spec.lower), upper=math.radians(spec.upper),
            effort=spec.effort, source="; ".join(source), **extra))

    # Frame {n} sits at the wrist joint centre with z down the hand: the grip is along z_n.
    tool = np.eye(4)
    tool[2, 3] = grip
    return DHTable(
        name=name, convention="standard", joints=tuple(joints),
        gravity=np.array([0.0, -9.81, 0.0]), base=frames[0], tool=tool,
        description=(
            f"21-DOF torso + right arm (paper section 6, Santos-like), {height:g} m, "
            f"{mass:g} kg, de Leva 1996 male segments. Global frame: origin at L5/S1, Y up, "
            "Z forward, X to the subject's left (right arm on -X); gravity -Y. Zero posture: "
            "upright, straight spine, right arm hanging, elbow extended, forearm neutral "
            "(palm to the thigh, thumb forward), wrist straight. Tool = grip point "
            f"{grip:.4g} m distal to the wrist joint centre. Built by "
            "fictload.models.human.human_table; see its docstring for joint senses and sources."),
        source=("; ".join(f"[{key}] {text}" for key, text in REFERENCES.items())
                + "; joint-centre geometry partly assumed (fictload.models.human.GEOMETRY); "
                "several strengths approximate (see each row)"),
    )

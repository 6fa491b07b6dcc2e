# The paper's lever pull (section 6; human_lever_pull_energy.yaml on the bundled DH human
# human21.yaml) on the Gepetto human URDF of example-robot-data
# (human_description/robots/human.urdf, "human_36dof_ISB_model", 74.7 kg, ~1.75 m),
# as a cross-check of the DH model: same path, load, cost and fictitious joints, expressed
# in the URDF's world frame.
#
# Frame mapping (read off the URDF with Pinocchio at q = 0, ISB axes):
#   up      = URDF +Y  (middle_cervical_Z at y = +0.473, ankles at y = -0.979)
#   forward = URDF +X  (the feet's centres of mass lie +0.068 in x from the ankles)
#   left    = URDF -Z  (left hip at z = -0.082, right hip at z = +0.082; +Z is the
#                       subject's right)
#   paper (X left, Y up, Z forward) -> URDF (x, y, z) = (Z_p, Y_p, -X_p); both right-handed.
# Origin: the paper's L5/S1 is the origin of middle_lumbar_Z (pelvis -> abdomen joint, the
# lumbar joint centre, the origin of the pelvis segment in this ISB model), which is the
# world origin at q = 0 (the root link middle_pelvis sits at the identity). No offset.
# Path: paper (-0.30, 0.10, 0.60) -> (-0.30, 0.10, 0.20) m becomes URDF
# (0.60, 0.10, 0.30) -> (0.20, 0.10, 0.30) m: 0.30 m to the right, 0.10 m above L5/S1,
# from 0.60 m to 0.20 m in front of it. Lever: 500 N ON the hand along paper +Z (forward,
# opposing the pull towards the body) = URDF +X, fixed in the world.
#
# Gravity: this URDF is Y-up, and a URDF carries no gravity, so the task sets it:
# gravity [0, -9.81, 0] (without it, fictload would use Pinocchio's (0, 0, -9.81), i.e.
# towards the subject's left here).
#
# Model reduction: keep = torso + right arm (13 DOF, as in docs/fictitious.md, "Fictitious joints
# on any URDF"); legs, neck and left arm are locked at 0 (upright, arms hanging, palms
# forward), so the head and left arm move rigidly with middle_thorax.
#
# End effector: link right_hand (frame at the wrist joint centre, the hand along -y), grip
# point 0.08 m distal to the wrist like the DH human's tool frame (fictload/human.py
# GRIP_OFFSET, 0.08 m at 1.75 m stature); the lever load acts at the same point.
#
# Fictitious joints at right_elbow_Z, child side. Its URDF axis is (0, 0, 1) in
# right_upperarm, so R_align = I and the reporting frame J = right_upperarm *
# origin(0, -0.276, 0) * Rz(q_elbow): z_J = the flexion axis (medio-lateral at q = 0), so
# mz is the flexion torque (right_elbow_Z); right_elbow_Y (axis (0, 1, 0), origin 0, in
# right_lowerarm_virtual = J) is pronation/supination about y_J, which runs along the
# forearm (the wrist is at -0.287 y_J), so my is its torque. The one moment neither elbow
# DOF carries is mx (varus/valgus, about x_J). [fx, fy, fz, mx] as in the DH task.
# Sign: the forearm points along -y_J here (the DH human's fy reads the tension as
# negative), so a forearm in tension gives fy > 0.
#
# Cost, timing, spline: as human_lever_pull_energy.yaml; torque limits ignored as in the
# paper; SLSQP with 300 iterations.
description: Lever pull of the paper's human example on the Gepetto human URDF (500 N, 2 s, energy cost), elbow loads
model: example-robot-data:human_description/robots/human.urdf
keep: [middle_lumbar_Z, middle_lumbar_X, middle_thoracic_Z, middle_thoracic_X, middle_thoracic_Y,
       right_clavicle_joint_X, right_shoulder_Z, right_shoulder_X, right_shoulder_Y,
       right_elbow_Z, right_elbow_Y, right_wrist_Z, right_wrist_X]
fictitious: [{at: right_elbow_Z, components: [fx, fy, fz, mx], frame: child}]
duration: 2.0
samples: 41
spline: {degree: 3, control_points: 13}
rest_to_rest: true
cost: energy
end_effector: {link: right_hand, point: [0, -0.08, 0]}
path: {type: line, from: [0.60, 0.10, 0.30], to: [0.20, 0.10, 0.30], timing: quintic, tolerance: 0.001}
loads:
  # loads[0]: the lever, 500 N ON the hand along URDF +X (paper +Z), world-fixed.
  - {link: right_hand, point: [0, -0.08, 0], force: [500, 0, 0], moment: [0, 0, 0], frame: world}
gravity: [0, -9.81, 0]
torque_limits: none
initial_guess: auto
solver: {max_iter: 300}

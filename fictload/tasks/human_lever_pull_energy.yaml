# The paper's lever pull with the 21-DOF human model (section 6, Figs. 12-16, Tables 3-4):
# the right hand (grip point = the model's `tool` link) moves in 2 s along a straight line
# from (-0.30, 0.10, 0.60) to (-0.30, 0.10, 0.20) m, i.e. 0.30 m to the subject's right,
# 0.10 m above L5/S1, from 0.60 m to 0.20 m in front of it, minimising the energy cost
# (eq. 11; human_lever_pull.yaml uses the metabolic cost, eq. 12), with the constraint loads
# at the right elbow computed by fictitious joints.
#
# Global frame (fictload/human.py): origin L5/S1, Y up, Z forward, X to the subject's left.
#
# Load: the hand pulls the lever towards the body (-Z); the lever resists with 500 N, so the
# force ON the hand (the manipulator) is +Z * 500 N, fixed in the world. (A force of -Z on
# the hand would instead help the pull.) The paper's Table 4 reports a constraint force of
# about -468 N along the forearm at the start: the reaction that holds the hand against it.
#
# Fictitious joints at elbow_flex, child side: in its reporting frame J = F_{i-1} Rz(theta+q)
# (d = 0) z_J is the flexion axis (mz is the flexion torque), y_J runs along the forearm,
# i.e. the pronation axis (my is carried by elbow_pron), so the one moment neither elbow DOF
# can take is mx, about x_J (perpendicular to the flexion axis and the forearm: the
# varus/valgus moment). [fx, fy, fz, mx] gives one revolute and three prismatic rows, like
# the paper's Table 3 rows 20-23 (fictload orders them fx, fy, mx, fz).
#
# Torque limits: the paper ignores them for this example ("none").
# The forearm + hand here weigh 1.67 kg (de Leva at 75 kg), not the paper's 2.2 kg.
description: Lever pull of the paper's human example (500 N, 2 s, energy cost), elbow loads
model: ../models/human21.yaml
fictitious: [{at: elbow_flex, components: [fx, fy, fz, mx], frame: child}]
duration: 2.0
samples: 41
spline: {degree: 3, control_points: 13}
rest_to_rest: true
cost: energy
end_effector: {link: tool, point: [0, 0, 0]}
path: {type: line, from: [-0.30, 0.10, 0.60], to: [-0.30, 0.10, 0.20], timing: quintic, tolerance: 0.001}
loads: [{link: tool, point: [0, 0, 0], force: [0, 0, 500], moment: [0, 0, 0], frame: world}]
torque_limits: none
initial_guess: auto

# Elbow loads as a design objective: the energy lever pull with the varus/valgus moment at
# the elbow (mx, measured by the fictitious revolute joint) bounded to 28 N m, half its
# unbounded peak (56 N m). docs/human.md: -50 % peak for +0.007 % energy.
description: Lever pull of the paper's human example (500 N, 2 s, energy cost), elbow loads, the elbow's varus/valgus moment bounded to 28 N m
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
solver: {max_iter: 1000}
constraint_load_limits: {elbow_flex: {moment: 28.0}}   # |mx| at the elbow [N m]

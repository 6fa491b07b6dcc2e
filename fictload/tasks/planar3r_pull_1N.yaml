# The paper's 3R pull (section 6): the tip moves from (2.6, 0.866) to (1.5, 0.866) m along
# a straight line in 2 s against a 1 N pull along -X, minimising energy (eq. 11).
model: ../models/planar3r.yaml
duration: 2.0
samples: 41
quadrature: trapezoid
spline: {degree: 3, control_points: 13}
rest_to_rest: true
cost: energy
end_effector: {link: j3_link, point: [0, 0, 0]}
path: {type: line, from: [2.6, 0.866, 0], to: [1.5, 0.866, 0], timing: quintic, tolerance: 0.001}
loads: [{link: j3_link, point: [0, 0, 0], force: [-1, 0, 0], moment: [0, 0, 0], frame: world}]
torque_limits: model
initial_guess: auto

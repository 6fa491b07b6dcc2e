# The paper's 3R pull with 10000 N along -X as stated (limits 8500 / 4300 / 1500 N m).
# Infeasible: near the end of the path joint 1 needs about 1 % more than its limit; the
# planner's phase-1 on the dynamic problem finds no motion below 0.98 % over (the static
# screen: 0.97 % holding still), and fictload reports that instead of a violating "optimal".
model: ../models/planar3r.yaml
duration: 2.0
samples: 41
quadrature: trapezoid
spline: {degree: 3, control_points: 13}
rest_to_rest: true
cost: energy
end_effector: {link: j3_link, point: [0, 0, 0]}
path: {type: line, from: [2.6, 0.866, 0], to: [1.5, 0.866, 0], timing: quintic, tolerance: 0.001}
loads: [{link: j3_link, point: [0, 0, 0], force: [-10000, 0, 0], moment: [0, 0, 0], frame: world}]
torque_limits: model
initial_guess: auto

# The nearest feasible variant of the paper's 10000 N pull: joint 1's limit raised from
# 8500 to 8700 N m, with the paper's fictitious joints between links 2 and 3.
model: ../models/planar3r.yaml
fictitious: [{at: j3, components: [fx, fy], frame: child}]   # the paper's Table 2: between links 2 and 3, in link 3's frame
duration: 2.0
samples: 41
quadrature: trapezoid
spline: {degree: 3, control_points: 13}
rest_to_rest: true
cost: energy
end_effector: {link: j3_link, point: [0, 0, 0]}
path: {type: line, from: [2.6, 0.866, 0], to: [1.5, 0.866, 0], timing: quintic, tolerance: 0.001}
loads: [{link: j3_link, point: [0, 0, 0], force: [-10000, 0, 0], moment: [0, 0, 0], frame: world}]
torque_limits: {j1: 8700, j2: 4300, j3: 1500}   # the nearest feasible variant: joint 1 raised
initial_guess: auto

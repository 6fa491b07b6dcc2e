# Constraint loads as a design quantity: the 1 N pull with the joint-3 constraint force
# bounded to 100 N (unbounded peak: about 116 N), at some cost in energy.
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
loads: [{link: j3_link, point: [0, 0, 0], force: [-1, 0, 0], moment: [0, 0, 0], frame: world}]
torque_limits: model
initial_guess: auto
constraint_load_limits: {j3: {force: 100.0}}   # |F| at joint 3 [N], from the fictitious joints

# The paper's 3R planar manipulator (Fig. 6, Table 1): three revolute joints about z,
# links of 1 m modelled as thin rods of 10 kg with the centre of mass at mid-link,
# joint limits ±π rad, actuator limits 8500 / 4300 / 1500 N m, gravity along −Y.
name: planar3r
description: 3R planar manipulator of the paper (Fig. 6, Table 1)
source: "Table 1 and Section 6 of the reference paper (fictitious joints for joint constraint loads in DH representation)"
convention: standard
gravity: [0, -9.81, 0]
joints:
  - name: j1
    type: revolute
    theta: 0.0
    d: 0.0
    a: 1.0
    alpha: 0.0
    lower: -3.141592653589793
    upper: 3.141592653589793
    effort: 8500
    mass: 10.0
    com: [-0.5, 0, 0]
    inertia: {ixx: 0.0, iyy: 0.8333333333333334, izz: 0.8333333333333334}
  - name: j2
    type: revolute
    theta: 0.0
    d: 0.0
    a: 1.0
    alpha: 0.0
    lower: -3.141592653589793
    upper: 3.141592653589793
    effort: 4300
    mass: 10.0
    com: [-0.5, 0, 0]
    inertia: {ixx: 0.0, iyy: 0.8333333333333334, izz: 0.8333333333333334}
  - name: j3
    type: revolute
    theta: 0.0
    d: 0.0
    a: 1.0
    alpha: 0.0
    lower: -3.141592653589793
    upper: 3.141592653589793
    effort: 1500
    mass: 10.0
    com: [-0.5, 0, 0]
    inertia: {ixx: 0.0, iyy: 0.8333333333333334, izz: 0.8333333333333334}

# The external load of planar3r_pull_1N_fict.yaml: 1 N along -X on the tip.
loads: [{link: j3_link, point: [0, 0, 0], force: [-1, 0, 0], moment: [0, 0, 0], frame: world}]

# A 2 kg payload held 5 cm beyond the UR5's tool flange (tool0's z axis), its weight
# world-fixed: for fictload loads --loads.
loads: [{link: tool0, point: [0, 0, 0.05], force: [0, 0, -19.62], moment: [0, 0, 0], frame: world}]

# Evaluation layout "medium" (thesis §7.2.1, table 7.3, figure D.2): 9 fixed obstacles in a
# 20 x 10 m enclosure (obstacle band |x| <= 4 m, 8.9 m^2 per obstacle). Smaller openings than
# "easy"; a trajectory passes about four obstacles. Format: common/sim/layout.h.
name: medium
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: stone, position: [-3.6, 0.3], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pyramid, position: [-3.0, 2.8], yaw: 0.3, scale: [1, 1, 1]}
  - {type: fence, position: [-2.8, -2.5], yaw: 0.2, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-1.0, -0.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: u_arch, position: [-0.5, 3.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: chair, position: [0.8, 1.3], yaw: 0.9, scale: [1, 1, 1]}
  - {type: pyramid, position: [1.2, -3.0], yaw: 0.6, scale: [1, 1, 1]}
  - {type: pine_tree, position: [2.8, 3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: stone, position: [3.0, -0.8], yaw: 0.0, scale: [1, 1, 1]}

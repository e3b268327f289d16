# Evaluation layout "easy" (thesis §7.2.1, table 7.3, figure D.1): 7 fixed obstacles in a
# 20 x 10 m enclosure (obstacle band |x| <= 4 m, 11.4 m^2 per obstacle). A pyramid stands
# straight in front of the spawn and a U-arch in the centre, so every straight line to the goal
# is blocked, but the openings are spacious. Format: common/sim/layout.h.
name: easy
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: pyramid, position: [-3.5, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-2.5, 3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: stone, position: [-2.0, -2.8], yaw: 0.5, scale: [1, 1, 1]}
  - {type: u_arch, position: [0.0, 0.8], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [0.8, 3.9], yaw: 0.0, scale: [1, 1, 1]}
  - {type: chair, position: [1.5, -2.0], yaw: 0.6, scale: [1, 1, 1]}
  - {type: fence, position: [3.2, 1.5], yaw: 0.4, scale: [1, 1, 1]}

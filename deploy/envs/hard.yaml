# Evaluation layout "hard" (thesis §7.2.1, table 7.3, figure D.3): 12 fixed obstacles in a
# 20 x 10 m enclosure (obstacle band |x| <= 4 m, 6.7 m^2 per obstacle). The left half (+y, the
# side a left-biased policy prefers) has tight openings of about 1.0-1.4 m between obstacles
# and walls; the right half (-y) is more open. The stone (a 3 m pillar) blocks the centre and
# the chair stands on the left; hard-swapped.yaml exchanges the two. Format: common/sim/layout.h.
name: hard
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: pyramid, position: [-3.5, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-3.5, 3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-2.9, -3.4], yaw: 0.0, scale: [1, 1, 1]}
  - {type: chair, position: [-1.3, 1.9], yaw: 0.4, scale: [1, 1, 1]}
  - {type: u_arch, position: [-1.2, 3.85], yaw: 1.5707963267948966, scale: [1, 1, 1]}
  - {type: stone, position: [0.0, 0.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pyramid, position: [1.3, 2.5], yaw: 0.7853981633974483, scale: [1, 1, 1]}
  - {type: u_arch, position: [0.6, -3.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pyramid, position: [3.0, 0.0], yaw: 0.7853981633974483, scale: [1, 1, 1]}
  - {type: fence, position: [3.6, 3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [3.0, -3.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-1.6, -0.9], yaw: 0.0, scale: [1, 1, 1]}

# Evaluation layout "large" (thesis §7.2.2, figure D.5): 25 fixed obstacles in a 30 x 15 m
# enclosure (obstacle band |x| <= 9 m, 10.8 m^2 per obstacle), in six staggered columns so that
# a straight line to the goal is always blocked. Tests generalisation to a world larger than
# the 20 x 10 m one. Format: common/sim/layout.h.
name: large
size: [30, 15]   # X, Y [m]
height: 3.0      # [m]
max_steps: 250   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-12, 0, 1.5], yaw: 0}
goal: [12, 0, 1.5]
obstacles:
  - {type: pine_tree, position: [-8.0, -5.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-8.4, -2.6], yaw: 1.1, scale: [1, 1, 1]}
  - {type: pyramid, position: [-7.8, 0.3], yaw: 0.2, scale: [1, 1, 1]}
  - {type: stone, position: [-8.1, 3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: u_arch, position: [-7.9, 5.8], yaw: 1.5707963267948966, scale: [1, 1, 1]}
  - {type: chair, position: [-4.5, -4.2], yaw: 1.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-4.7, -1.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: u_arch, position: [-4.3, 1.5], yaw: 0.6, scale: [1, 1, 1]}
  - {type: pyramid, position: [-4.6, 4.5], yaw: 0.6, scale: [1, 1, 1]}
  - {type: stone, position: [-1.0, -5.8], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pyramid, position: [-1.2, -2.8], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-0.9, 0.0], yaw: -0.4, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-1.1, 2.9], yaw: 0.0, scale: [1, 1, 1]}
  - {type: chair, position: [-0.8, 5.6], yaw: 2.1, scale: [1, 1, 1]}
  - {type: u_arch, position: [2.5, -4.3], yaw: 0.3, scale: [1, 1, 1]}
  - {type: stone, position: [2.3, -1.4], yaw: 0.0, scale: [1, 1, 1]}
  - {type: chair, position: [2.6, 1.5], yaw: -0.7, scale: [1, 1, 1]}
  - {type: fence, position: [2.4, 4.4], yaw: 0.9, scale: [1, 1, 1]}
  - {type: pyramid, position: [6.0, -5.6], yaw: 0.4, scale: [1, 1, 1]}
  - {type: pine_tree, position: [5.8, -2.6], yaw: 0.0, scale: [1, 1, 1]}
  - {type: stone, position: [6.1, 0.4], yaw: 0.0, scale: [1, 1, 1]}
  - {type: u_arch, position: [5.9, 3.1], yaw: -0.5, scale: [1, 1, 1]}
  - {type: pine_tree, position: [6.0, 6.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: chair, position: [8.8, -1.0], yaw: 0.2, scale: [1, 1, 1]}
  - {type: pyramid, position: [8.6, 2.2], yaw: 0.0, scale: [1, 1, 1]}

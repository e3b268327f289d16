# Evaluation layout "hard-swapped" (thesis §7.2.1, table 7.4, figure D.4): hard.yaml with the
# chair and the stone exchanged. Every position is kept; the chair (with its yaw and scale) now
# stands in the stone's centre slot and the stone in the chair's slot on the left, which opens
# the centre (a drone can pass above the 1.7 m chair but not beside the 3 m pillar).
# Format: common/sim/layout.h.
name: hard-swapped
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
  - {type: stone, position: [-1.3, 1.9], yaw: 0.0, scale: [1, 1, 1]}
  - {type: u_arch, position: [-1.2, 3.85], yaw: 1.5707963267948966, scale: [1, 1, 1]}
  - {type: chair, position: [0.0, 0.2], yaw: 0.4, scale: [1, 1, 1]}
  - {type: pyramid, position: [1.3, 2.5], yaw: 0.7853981633974483, scale: [1, 1, 1]}
  - {type: u_arch, position: [0.6, -3.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pyramid, position: [3.0, 0.0], yaw: 0.7853981633974483, scale: [1, 1, 1]}
  - {type: fence, position: [3.6, 3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [3.0, -3.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-1.6, -0.9], yaw: 0.0, scale: [1, 1, 1]}

# Held-out evaluation layout "forest" (not a thesis layout; made on 2026-12-17 to test policies
# on a structure that no training world has and that no run was tuned on): 11 ceiling-height
# pine trees (0.70 m branch radius) and 3 stones in four staggered rows across the 20 x 10 m
# enclosure, 2.5 m apart. Rows at x = -3.5 and 1.5 stand at y = -3, 0, 3 (1.6 m between
# crowns, 1.3 m to the walls); rows at x = -1 and 4 at y = -4.2, -1.5, 1.5, 4.2 (1.6 and 1.3 m
# between crowns, closed at the walls). The straight line meets a tree in the first row; every
# way through weaves between crowns about 1.5 m apart, against the drone's 0.5 m body and its
# 0.2 m collision margin on each side. Format: common/sim/layout.h.
name: forest
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: pine_tree, position: [-3.5, -3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-3.5, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-3.5, 3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-1.0, -4.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: stone, position: [-1.0, -1.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-1.0, 1.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-1.0, 4.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [1.5, -3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: stone, position: [1.5, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [1.5, 3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [4.0, -4.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [4.0, -1.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: stone, position: [4.0, 1.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [4.0, 4.2], yaw: 0.0, scale: [1, 1, 1]}

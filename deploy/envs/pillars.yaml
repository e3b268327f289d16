# Held-out evaluation layout "pillars" (not a thesis layout; made on 2026-12-18, before any
# policy flew it, to test policies on structures no training world has and no run was tuned
# on): a 3 x 3 grid of ceiling-height columns, aligned rather than staggered, at x = -3, 0, 3
# and y = -2.5, 0, 2.5. The middle row is stones (0.3-0.4 m radius), the outer rows pine
# trees (0.70 m branch radius), so the straight line meets a stone in every column and the
# ways through run along the lanes between rows (1.1-1.8 m between crowns) or around the
# grid along the side walls. Format: common/sim/layout.h.
name: pillars
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: pine_tree, position: [-3.0, -2.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: stone, position: [-3.0, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-3.0, 2.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [0.0, -2.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: stone, position: [0.0, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [0.0, 2.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [3.0, -2.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: stone, position: [3.0, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [3.0, 2.5], yaw: 0.0, scale: [1, 1, 1]}

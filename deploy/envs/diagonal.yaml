# Held-out evaluation layout "diagonal" (not a thesis layout; made on 2026-12-18, before any
# policy flew it): spawn low in one corner (-7, -3.5, 1.0), goal high in the opposite one
# (7, 3.5, 2.2), so the drone must climb 1.2 m while crossing the enclosure diagonally
# (15.6 m). On the diagonal stand a fence across it at (-2.5, -1.2) turned 60 degrees, a
# pyramid at (1.0, 0.6) and a pine tree at (4.0, 2.2); a chair at (-3.8, 2.5) and a stone at
# (2.5, -3.0) sit off the line. Every obstacle reaches the 3 m top. Format:
# common/sim/layout.h.
name: diagonal
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, -3.5, 1.0], yaw: 0}
goal: [7, 3.5, 2.2]
obstacles:
  - {type: fence, position: [-2.5, -1.2], yaw: 1.0471975511965976, scale: [1, 1, 1]}
  - {type: pyramid, position: [1.0, 0.6], yaw: 0.3, scale: [1, 1, 1]}
  - {type: pine_tree, position: [4.0, 2.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: chair, position: [-3.8, 2.5], yaw: 0.7, scale: [1, 1, 1]}
  - {type: stone, position: [2.5, -3.0], yaw: 0.0, scale: [1, 1, 1]}

# Held-out evaluation layout "wall-door-wide" (made on 2026-12-21 for issue #18, before any
# policy flew it; no run trains on it): wall-door in the 24 x 12 m enclosure of level 6. A
# ceiling-height wall of fences across it at x = -1 whose only door is a U-arch at y = -5
# (2 m wide, 1.4 x 2.7 m opening at y in [-5.7, -4.3], 0.3 m from the side wall), 4.5 to 5.5
# m off the straight spawn-goal line; a pine tree and a stone stand between the wall and the
# goal. Fences at y = -3, -1, 1, 3 and 5 (2 m wide; posts 0.40 m apart: no 0.5 m drone fits
# between them) cover y in [-4, 6]. Format: common/sim/layout.h.
name: wall-door-wide
size: [24, 12]   # X, Y [m]
height: 3.0      # [m]
max_steps: 200   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-9, 0.5, 1.2], yaw: 0}
goal: [9, -0.5, 1.8]
obstacles:
  - {type: u_arch, position: [-1.0, -5.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-1.0, -3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-1.0, -1.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-1.0, 1.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-1.0, 3.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-1.0, 5.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [4.0, 1.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: stone, position: [5.5, -2.0], yaw: 0.7, scale: [1, 1, 1]}

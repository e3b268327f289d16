# Held-out evaluation layout "arch-gate" (not a thesis layout; made on 2026-12-18, before any
# policy flew it): a ceiling-height wall of fences across the 20 x 10 m enclosure at x = 0
# with a U-arch as its only door, 1.5 m off the straight spawn-goal line (the door of
# wall-door is 4 m off it) and in view from the spawn. Fences at y = -4, -2, -0.5, 3.5 and 4.5
# (2 m wide, overlapping; posts 0.40 m apart: no 0.5 m drone fits between them); the arch
# (2 m wide, 1.4 x 2.7 m opening) covers y in [0.5, 2.5], its opening y in [0.8, 2.2]. The way
# through is a short sidestep into a 1.4 m opening below its 2.7 m lintel. Format:
# common/sim/layout.h.
name: arch-gate
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: fence, position: [0.0, -4.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [0.0, -2.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [0.0, -0.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: u_arch, position: [0.0, 1.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [0.0, 3.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [0.0, 4.5], yaw: 0.0, scale: [1, 1, 1]}

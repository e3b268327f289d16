# Held-out evaluation layout "wall-gap" (made on 2026-12-21 for issue #18, before any policy
# flew it; no run trains on it): wall-door's problem mirrored and without an arch. A
# ceiling-height wall of fences across the 20 x 10 m enclosure at x = 1 whose only opening is
# a plain 1.7 m gap between the last fence and the side wall (y in [-5, -3.3]), 3.3 m off the
# straight spawn-goal line, on the other side from wall-door's door. Fences at y = -2.3,
# -0.3, 1.7, 3.7 and 4.0 (2 m wide, overlapping; posts 0.40 m apart: no 0.5 m drone fits
# between them) cover y in [-3.3, 5]. Training's wall worlds (sim.wall_fraction) keep an
# opening's edges 1 m from the side walls, so this gap is outside what they draw. Format:
# common/sim/layout.h.
name: wall-gap
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0.5, 1.3], yaw: 0}
goal: [7, -0.5, 1.7]
obstacles:
  - {type: fence, position: [1.0, -2.3], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [1.0, -0.3], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [1.0, 1.7], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [1.0, 3.7], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [1.0, 4.0], yaw: 0.0, scale: [1, 1, 1]}

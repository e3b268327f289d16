# Held-out evaluation layout "slalom" (not a thesis layout; made on 2026-12-17 to test
# policies on a structure that no training world has and that no run was tuned on): two
# ceiling-height walls of fences across the 20 x 10 m enclosure, each open on one side, the
# openings on opposite sides. Wall A at x = -2.5 covers y in [-5, 1] (opening y in [1, 5]);
# wall B at x = +2.5 covers y in [-1, 5] (opening y in [-5, -1]). The straight line is blocked
# twice; the way weaves left, then right. From the spawn the first opening is in view; the
# second comes into view only after turning towards it. Format: common/sim/layout.h.
name: slalom
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: fence, position: [-2.5, -4.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-2.5, -2.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-2.5, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [2.5, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [2.5, 2.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [2.5, 4.0], yaw: 0.0, scale: [1, 1, 1]}

# Held-out evaluation layout "staggered" (not a thesis layout; made on 2026-12-18 after the
# wall worlds of sim.wall_fraction were trained on, and before any policy flew it, as a
# structure those worlds do not have: partial walls at an angle): two ceiling-height fence
# lines, each from a side wall two thirds of the way across, slanted 18 degrees from the y
# axis. Line A runs from (-4, -5) to (-2, 1), line B from (2, 5) to (4, -1), each four 2 m
# fences (overlapping); a stone at (0, -2.5) and a pine tree at (0, 3) stand between them. The
# way weaves past A's open end (+y), then B's (-y). Format: common/sim/layout.h.
name: staggered
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: fence, position: [-3.68, -4.05], yaw: -0.3217, scale: [1, 1, 1]}
  - {type: fence, position: [-3.23, -2.68], yaw: -0.3217, scale: [1, 1, 1]}
  - {type: fence, position: [-2.77, -1.32], yaw: -0.3217, scale: [1, 1, 1]}
  - {type: fence, position: [-2.32, 0.05], yaw: -0.3217, scale: [1, 1, 1]}
  - {type: fence, position: [2.32, 4.05], yaw: 0.3217, scale: [1, 1, 1]}
  - {type: fence, position: [2.77, 2.68], yaw: 0.3217, scale: [1, 1, 1]}
  - {type: fence, position: [3.23, 1.32], yaw: 0.3217, scale: [1, 1, 1]}
  - {type: fence, position: [3.68, -0.05], yaw: 0.3217, scale: [1, 1, 1]}
  - {type: stone, position: [0.0, -2.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [0.0, 3.0], yaw: 0.0, scale: [1, 1, 1]}

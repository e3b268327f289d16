# Held-out evaluation layout "funnel" (not a thesis layout; made on 2026-12-18 after the wall
# worlds of sim.wall_fraction were trained on, and before any policy flew it, as a structure
# those worlds do not have: walls at an angle): two ceiling-height fence lines converge like a
# V from the side walls at x = -3 to a 1.8 m throat at x = 0 on the straight line, and a
# pyramid stands 2.5 m behind the throat, so the way is into the funnel, through the throat
# and around the pyramid. Each line is three 2 m fences (overlapping) from (-3, +-4.5) to
# (0, +-0.9), turned 39.8 degrees from the y axis; 0.5 m is left at the side walls, too narrow
# for the drone. Format: common/sim/layout.h.
name: funnel
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: fence, position: [-2.36, 3.73], yaw: 0.695, scale: [1, 1, 1]}
  - {type: fence, position: [-1.50, 2.70], yaw: 0.695, scale: [1, 1, 1]}
  - {type: fence, position: [-0.64, 1.67], yaw: 0.695, scale: [1, 1, 1]}
  - {type: fence, position: [-2.36, -3.73], yaw: -0.695, scale: [1, 1, 1]}
  - {type: fence, position: [-1.50, -2.70], yaw: -0.695, scale: [1, 1, 1]}
  - {type: fence, position: [-0.64, -1.67], yaw: -0.695, scale: [1, 1, 1]}
  - {type: pyramid, position: [2.5, 0.0], yaw: 0.0, scale: [1, 1, 1]}

# Layout "wall-door": a ceiling-height wall of fences across the whole 20 x 10 m enclosure at
# x = 0, with one U-arch as its only door, 4 m off the straight spawn-goal line. Four fences
# (2 m wide, posts 0.40 m apart: no 0.5 m drone fits between them) cover y in [-5, 3]; the
# arch (2 m wide, 1.4 x 2.7 m opening) covers y in [3, 5], its opening y in [3.3, 4.7]. At
# obstacle_height ceiling every part reaches the 3 m top, so the only way to the goal is
# through the door: a local planner must turn away from the goal to find it (thesis §7.2.1's
# "blocking off paths", §9.2.2's difficulty with U-arches). Used by the solvability tests;
# also an evaluation layout. Format: common/sim/layout.h.
name: wall-door
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: fence, position: [0.0, -4.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [0.0, -2.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [0.0, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [0.0, 2.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: u_arch, position: [0.0, 4.0], yaw: 0.0, scale: [1, 1, 1]}

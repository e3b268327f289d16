# Drawn 2026-12-25 after every committed policy was trained: a ceiling-height fence wall at
# x = 1 whose only door (a U-arch, opening y in [-2.7, -1.3]) is 2 m right of the line.
name: door-right-2m
size: [20, 10]
height: 3.0
max_steps: 160
obstacle_height: ceiling
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: fence, position: [1.0, -4.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: u_arch, position: [1.0, -2.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [1.0, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [1.0, 2.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [1.0, 4.0], yaw: 0.0, scale: [1, 1, 1]}

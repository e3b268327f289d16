# Drawn 2026-12-25 after every committed policy was trained: a ceiling-height fence wall
# slanted 0.3 rad across the enclosure, open only at its left (+y) end.
name: slanted-wall
size: [20, 10]
height: 3.0
max_steps: 160
obstacle_height: ceiling
spawn: {position: [-7, -1, 1.5], yaw: 0}
goal: [7, 1, 1.5]
obstacles:
  - {type: fence, position: [1.42, -4.1], yaw: 0.3, scale: [1, 1, 1]}
  - {type: fence, position: [1.18, -3.32], yaw: 0.3, scale: [1, 1, 1]}
  - {type: fence, position: [0.59, -1.41], yaw: 0.3, scale: [1, 1, 1]}
  - {type: fence, position: [0.0, 0.5], yaw: 0.3, scale: [1, 1, 1]}
  - {type: fence, position: [-0.59, 2.41], yaw: 0.3, scale: [1, 1, 1]}

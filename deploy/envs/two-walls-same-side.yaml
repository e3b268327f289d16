# Drawn 2026-12-25 after every committed policy was trained: two ceiling-height fence walls,
# both open at their right (-y) end, so the second opening is out of view from the first.
name: two-walls-same-side
size: [20, 10]
height: 3.0
max_steps: 160
obstacle_height: ceiling
spawn: {position: [-7, 0.5, 1.5], yaw: 0}
goal: [7, 0.5, 1.5]
obstacles:
  - {type: fence, position: [-2.0, -2.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-2.0, -0.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-2.0, 1.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-2.0, 3.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [-2.0, 4.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [3.0, -2.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [3.0, -0.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [3.0, 1.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [3.0, 3.5], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [3.0, 4.0], yaw: 0.0, scale: [1, 1, 1]}

# Held-out evaluation layout "clusters" (not a thesis layout; made on 2026-12-18, before any
# policy flew it): two tight clusters of mixed ceiling-height obstacles in the 20 x 10 m
# enclosure, the kind of clump random worlds have and the hand-placed layouts avoid. Cluster A
# around (-3, 0) (pyramid, chair, stone, pine tree, under 0.6 m apart) blocks the straight
# line; cluster B around (3, 0.5) (a fence turned 30 degrees, a U-arch along the line, a
# stone) blocks the way past A's open side. Format: common/sim/layout.h.
name: clusters
size: [20, 10]   # X, Y [m]
height: 3.0      # [m]
max_steps: 160   # [steps of 0.2 s]
obstacle_height: ceiling   # every obstacle reaches the 3 m top (sim/layout.h)
spawn: {position: [-7, 0, 1.5], yaw: 0}
goal: [7, 0, 1.5]
obstacles:
  - {type: pyramid, position: [-3.0, 0.0], yaw: 0.0, scale: [1, 1, 1]}
  - {type: chair, position: [-3.2, 1.6], yaw: 0.4, scale: [1, 1, 1]}
  - {type: stone, position: [-2.3, -1.3], yaw: 0.0, scale: [1, 1, 1]}
  - {type: pine_tree, position: [-3.9, -2.2], yaw: 0.0, scale: [1, 1, 1]}
  - {type: fence, position: [3.0, 2.0], yaw: 0.5235987755982988, scale: [1, 1, 1]}
  - {type: u_arch, position: [3.4, -0.4], yaw: 1.5707963267948966, scale: [1, 1, 1]}
  - {type: stone, position: [2.6, -2.6], yaw: 0.0, scale: [1, 1, 1]}

# navrl preset "fast": the embedded default for CPU machines (DESIGN.md §10). Same layer
# pattern as the thesis, smaller depth images, so a 2-core machine trains the early
# curriculum levels in minutes. Applied by --preset fast (the default), before --config.
sim:
  camera_width: 128
  camera_height: 72

# navrl preset "thesis": the paper's sizes (DESIGN.md §10): 480x270 depth (Intel RealSense
# D455 as in thesis §6.1). Applied by --preset thesis, before --config files.
sim:
  camera_width: 480
  camera_height: 270

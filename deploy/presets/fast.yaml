# navrl preset "fast": the embedded default for CPU machines (DESIGN.md §10). Same layer
# pattern as the thesis, smaller depth images, so a 2-core machine trains the early
# curriculum levels in minutes. Applied by --preset fast (the default), before --config.
sim:
  camera_width: 128
  camera_height: 72
# PPO for asynchronous actors on a few cores (README "Training", measured over 3 seeds):
# half the thesis' 8 mini-epochs, so the policy the actors fly (one version behind) stays
# nearer the one being updated, and a small entropy bonus, so exploration does not fade
# before level 5. The thesis preset keeps the thesis' 8 and 0.
ppo:
  mini_epochs: 4
  entropy_coef: 0.005

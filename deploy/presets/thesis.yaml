# navrl preset "thesis": the paper's sizes (DESIGN.md §10): 480x270 depth (Intel RealSense
# D455 as in thesis §6.1). Applied by --preset thesis, before --config files.
sim:
  camera_width: 480
  camera_height: 270
# 512 envs x 8 steps per iteration across all actors, minibatch 1024, 8 mini-epochs (§6.3).
ppo:
  steps_per_iteration: 4096
  minibatch: 1024
  mini_epochs: 8
actor:
  num_envs: 64
learner:
  reservoir_frames: 512   # 480x270 uint16 frames are 259 KB each
# Without a committed 480x270 VAE, `navrl train` pretrains one first; kept small so the
# stage takes minutes on a CPU (raise for a better encoder).
train:
  pretrain_frames: 1024
  pretrain_epochs: 2

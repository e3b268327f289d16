#pragma once
// navrl's configuration: plain structs with in-class defaults (the embedded defaults),
// described once for the YAML loader (STYLE.md §3). Every subcommand reads the same tree;
// later sections (sim, ppo, vae, ...) are added here by the issues that use them.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "config/fields.h"

namespace navrl {

struct RunConfig {
  std::string preset = "fast";   // the preset applied over the defaults (deploy/presets/)
  std::string run_id = "navrl";  // topic prefix: runs with different ids never mix
  std::int64_t seed = 1;         // root of every RNG (STYLE.md §9)
  std::string run_dir = "runs/latest";

  void describe(config::Fields& f);
};

struct DdsConfig {
  int domain_id = 0;
  // "local": deploy/dds/local.xml (large shared memory + UDP), "multihost": deploy/dds/
  // multihost.xml (UDP + discovery server), "builtin": Fast DDS' default transports, or a
  // path to any Fast DDS XML profiles file. FASTRTPS_DEFAULT_PROFILES_FILE, when set,
  // replaces the default "local".
  std::string profile = "local";
  std::string participant_profile;  // profile name inside the XML; "" = the file's default
  std::string discovery;            // "host:port" of a fast-discovery-server; "" = none
  std::int64_t weights_max_bytes = 256LL << 20;  // larger blobs are refused [bytes]
  int experience_writer_depth = 64;              // unacknowledged chunks before write() blocks
  int experience_reader_depth = 256;             // chunks the learner buffers before backpressure
  int depth_writer_depth = 4;
  int depth_reader_depth = 16;
  int write_block_timeout_ms = 1000;  // longest a blocked write() waits [ms]
  int heartbeat_period_ms = 100;      // reliable writers' heartbeat [ms]
  // DDS Security (OMG DDS Security 1.1, Fast DDS' builtin PKI-DH, Access-Permissions and
  // AES-GCM-GMAC plugins): a directory made by `navrl security init`; "" = off. Every
  // process then authenticates with its role's identity from it (common/dds/security.h).
  std::string security;
  std::string security_identity;  // "" = the process' role: learner, actor_<id>, recorder, ...

  void describe(config::Fields& f);
};

// The actors' worlds (DESIGN.md §4-§5, thesis chapters 5-6). Presets (deploy/presets/)
// change the camera resolution and env counts.
struct SimConfig {
  // rigid_body (ODE + controller) | kinematic (thesis' velocity override) | first_order (the
  // closed-loop response of sim/first_order.h, e.g. identified by `navrl sysid`)
  std::string dynamics = "rigid_body";
  std::string first_order_params;       // first_order: a params.yaml of navrl sysid; "" = built in
  double u_max_mps = 1.0;               // action 0 scale: body-x velocity (thesis, ActionScale)
  double w_max_mps = 1.0;               // action 1 scale: vertical velocity
  double r_max_radps = 1.0;             // action 2 scale: yaw rate
  double body_length_m = 0.50;          // collision box along x_B (sim/collision_body.h)
  double body_width_m = 0.50;           // ... along y_B
  double body_height_m = 0.15;          // ... along z_B
  double collision_margin_m = 0.2;      // seen points this near the box: collision (table 5.1)
  double out_of_bounds_penalty = -2.0;  // reward of the step that leaves the bounds (README)
  double physics_dt_s = 0.01;           // controller and ODE period
  int substeps = 20;                    // physics steps per RL step (0.2 s)
  int camera_width = 128;               // fast preset; thesis 480
  int camera_height = 72;               // fast preset; thesis 270
  double camera_hfov_rad = 1.5;
  double camera_min_range_m = 0.2;
  double camera_max_range_m = 10.0;
  double camera_x_m = 0.10;  // p_BC, camera position in B
  double camera_z_m = 0.03;
  double camera_pitch_rad = 0.0;        // positive looks down
  bool normalize_position = true;       // p_GB_B / (X / 16), DESIGN.md §4
  double state_action_noise_std = 0.0;  // multiplicative N(1, std) (thesis §7.2.2: 0.2)
  double depth_noise_std = 0.0;         // gaussian model: N(0, std) (thesis §7.2.3: 0.05)
  // What the camera reports (sim/depth_sensor.h): none, gaussian (depth_noise_std) or stereo
  // (a D435-class active-stereo model, the stereo_* keys); reward and VAE targets stay clean.
  std::string depth_noise = "none";
  double stereo_edge_jump = 0.1;              // relative depth step of an occlusion edge
  double stereo_edge_dropout = 0.5;           // P(far side of such an edge reads no return)
  double stereo_range_k = 0.01;               // sigma_z = k z^2 [1/m] (D435: < 2 % at 2 m)
  double stereo_inverse_depth_step = 0.0047;  // quantum of 1/z [1/m] (0.1 px disparity)
  double stereo_speckle = 0.002;              // P(false nearer match) per pixel
  double stereo_dropout = 0.01;               // P(no return) per pixel
  double stereo_holes = 2.0;                  // mean no-return discs per frame
  double stereo_hole_radius = 0.03;           // their radius [fraction of the image width]
  double stereo_no_return = 1.0;              // normalised reading of a pixel without depth
  int depth_latency_steps = 0;                // observation = frame of this many steps ago
  int level = 0;                              // curriculum level 0-7
  std::string layout;                         // a layout name or YAML file; "" = curriculum level
  std::string envs_dir = "deploy/envs";       // where named layouts live
  double layout_jitter_m = 0.0;               // fixed layouts: spawn/goal y, z drawn per episode
  bool mirror_world = false;                  // fly each world's mirror image (sim/layout.h)
  double spawn_z_min_m = 1.0;                 // spawn/goal heights (thesis §9.2.1)
  double spawn_z_max_m = 2.0;
  // asset: obstacles at their asset height (thesis-like); ceiling: stretched up to the
  // enclosure top so the way is around or through an opening. auto: what the layout file
  // says (fixed layouts) or level_obstacle_height (curriculum levels).
  std::string obstacle_height = "auto";
  std::string level_obstacle_height = "ceiling";  // one value, or 8 comma-separated (levels 0-7)
  // Ceiling-height obstacles continue this far above the height bound, as the walls do, so
  // the camera never shows open space above an obstacle the drone may not fly over
  // (sim/scene.h). 0: they end at the bound.
  double obstacle_cap_m = 0.0;
  double obstacle_cap_fraction = 1.0;  // training: the share of episodes with the caps
  // The share of curriculum worlds (levels 3-7) with a wall of fences across the enclosure
  // and one opening, a gap or a U-arch door (sim/layout.h); 0: none.
  double wall_fraction = 0.0;
  // The least distance from a wall's opening to the side walls; 0: openings may touch them.
  double wall_opening_to_side_m = 1.0;
  // The least distance from a wall's opening to where the straight spawn-goal line crosses
  // the wall (so that much wall blocks the line); 0: anywhere.
  double wall_opening_off_line_m = 0.0;
  // Curriculum worlds are regenerated until a conservative 3-D search at this grid size
  // proves them solvable (sim/solvability.h); 0 turns the check off.
  double world_check_resolution_m = 0.2;

  void describe(config::Fields& f);
};

// VAE training (thesis §5.2, §8.1; DESIGN.md §6): loss variant and optimiser.
struct VaeConfig {
  std::string reconstruction = "bce";  // mse | bce
  bool depth_weighted = true;          // K_depth, thesis eq. 5.11
  bool edge = true;                    // edge loss, K_edge
  double alpha_depth = 10.0;
  double k_edge = 100.0;
  double kl_weight = 1.0;
  double lr = 1e-3;  // Adam
  int batch_size = 32;
  int epochs = 20;
  double test_fraction = 0.1;
  std::int64_t max_memory_mb = 4096;  // datasets are loaded into memory up to this size
  int threads = 0;                    // libtorch intra-op threads in vae-train; 0 = all cores
  // Denoising VAE (thesis ch. 10): inputs pass through the sim.depth_noise model, targets
  // stay IP-Basic of the clean image.
  bool denoise = false;
  // Arithmetic of the training steps (vae-train, pretraining, fine-tuning): bf16 runs the
  // convolutions and linear layers in bf16 with fp32 weights, sums and loss (mixed precision;
  // AVX512-BF16 CPUs only); fp32; auto: bf16 where the CPU has it.
  std::string precision = "auto";

  void describe(config::Fields& f);
};

// PPO with rl_games semantics (DESIGN.md §7, thesis §6.3).
struct PpoConfig {
  std::string mode = "async";      // sync: every chunk from the current policy (reproducible);
                                   // async: actors never wait, chunks up to max_policy_lag old
  int max_policy_lag = 2;          // async: older chunks are dropped [policy versions]
  int horizon = 8;                 // T, steps per experience chunk
  int steps_per_iteration = 2048;  // transitions per PPO update (whole chunks, rounded up)
  int minibatch = 512;
  int mini_epochs = 8;
  double gamma = 0.99;
  double lambda = 0.95;
  double clip = 0.2;
  double critic_coef = 2.0;
  bool clip_value = true;
  double entropy_coef = 0.0;
  double bounds_coef = 1e-4;
  double bounds_soft = 1.1;  // |mu| beyond this is penalised
  double grad_norm = 1.0;
  double lr = 1e-3;
  std::string lr_schedule = "adaptive";  // adaptive (KL) | fixed
  double kl_threshold = 0.016;
  double lr_min = 1e-6;
  double lr_max = 1e-2;
  bool normalize_advantage = true;
  bool normalize_value = true;
  double obs_clip = 5.0;                       // normalised state clipped to +-obs_clip
  double obs_raw_clip = 5.0;                   // raw state clipped first (thesis §6.3.2)
  std::string minibatch_order = "contiguous";  // contiguous (rl_games) | shuffled
  std::string kl_reference = "previous_pass";  // previous_pass (rl_games) | behaviour
  double initial_log_std = 0.0;
  // Validation, and so checkpoints/best.ckpt, fly an exponential moving average of the
  // trained weights (Polyak averaging: w_avg <- d w_avg + (1 - d) w after each update;
  // 0.99 averages over ~100 updates), the actors the trained weights themselves. 0: off.
  double ema_decay = 0.0;
  // A GRU policy's recurrent weights (the GRU cell and the first layer's columns that read
  // its state) step by this fraction of Adam's step, i.e. learn at rnn_lr_scale * lr; the
  // rest at lr. 0 freezes them (a GRU warm-started from an MLP then stays that MLP as a
  // function). Issue #18: in sync mode 0.1 and 0.3 held the curriculum where 1 collapsed
  // (deploy/models/README.md, GRU section).
  double rnn_lr_scale = 1.0;
  // Mirror-symmetry loss (Yu et al. 2018; Mittal et al. 2024): the task is symmetric under
  // the reflection y -> -y, so the policy's mean on the mirror image of an observation
  // sequence should be the mirror image of its mean on the sequence (yaw rate negated).
  // Weight of that squared difference in the PPO loss; 0: off. When on, actors also encode
  // each depth image flipped left-right and send the latent with the step (obs_dim 141,
  // idl/experience_chunk.idl); a GRU policy also runs on the mirror images, and its state
  // there starts each chunk's mirrored replay.
  double mirror_coef = 0.0;

  void describe(config::Fields& f);
};

// The policy network (nets/policy.h): the thesis' MLP, or a GRU in front of it (issue #18,
// the thesis' future work §9.2.4; Aerial Gym's navigation policy has one).
struct PolicyConfig {
  std::string recurrent = "none";  // none | gru
  int rnn_units = 64;              // GRU hidden size (recurrent: gru)
  // The symmetrised policy: mean (mu(o) + S mu(M o)) / 2 and value (V(o) + V(M o)) / 2 of the
  // network on the observation and its mirror image (sim/observation_layout.h). Actors act
  // with it, PPO trains it (learner/ppo.h), navrl eval and validation fly it.
  bool symmetric = false;

  // The recurrent state's size: rnn_units with a GRU, else 0.
  int hidden_units() const { return recurrent == "gru" ? rnn_units : 0; }
  void describe(config::Fields& f);
};

// One actor process (`navrl actor`).
struct ActorConfig {
  int num_envs = 32;                       // B, envs stepped in lockstep
  int depth_every = 32;                    // one DepthFrame per this many env steps (0: none)
  int heartbeat_ms = 1000;                 // ActorStatus period [ms]
  bool stochastic = true;                  // sample actions (training); false: policy mean
  double wait_log_s = 10.0;                // "waiting for weights" reminder period [s]
  double reconnect_after_s = 10.0;         // learner unreachable this long: new DDS participant
  int wait_readers = 1;                    // experience readers to wait for before the first chunk
  std::string encoder_precision = "auto";  // fp32 | bf16 | auto (bf16 where the CPU has it)

  void describe(config::Fields& f);
};

// The learner process (`navrl learner`): curriculum, VAE fine-tuning, checkpoints.
struct LearnerConfig {
  std::string vae;  // VAE weights file (vae-train's vae_model.blob or vae_checkpoint.bin);
                    // "" = the committed reference for the preset (deploy/models/)
  // Start a new run from a trained policy (a policy file such as deploy/models/
  // policy_128x72.ckpt, or a checkpoint): its PPO state, the VAE it was trained with, its
  // level and counters (TrainingState::init_from). "" = from scratch.
  std::string init_from;
  // With init_from: each action's sigma raised to at least this (0: the file's). A trained
  // policy's yaw sigma ends near 0.06 (README, Training), too little to explore a turn the
  // policy never takes; raising it re-opens exploration without relearning the rest.
  double init_sigma_min = 0.0;
  int episode_window = 1000;                    // episode-end rates over this many episodes
  std::string promote_metric = "goal_reached";  // goal_reached | timeout
  double promote_threshold = 0.85;              // promote when the rate at the level passes this
  int promote_window = 300;                     // ... over this many episodes at the level
  // Aerial Gym moves up above 0.7 and down below 0.6; at a fixed 0.95 a level could hold a
  // run for most of its budget (README, Training).
  double demote_threshold = 0.6;  // back a level when the rate over the window is below (0: never)
  double review_fraction = 0.2;   // episodes drawn from a level below the current one
  int max_level = 7;
  int vae_every = 50;  // fine-tune the VAE every K iterations (0: never)
  int vae_steps = 4;   // Adam steps per fine-tuning round
  int vae_batch = 32;
  double vae_lr = 1e-4;
  double vae_anchor = 10.0;      // weight of |mu_new - mu_old|^2 (DESIGN.md §6)
  int reservoir_frames = 2048;   // depth frames kept for fine-tuning
  int checkpoint_every = 50;     // iterations between checkpoints (0: only at the end)
  double actor_timeout_s = 5.0;  // an actor without heartbeat this long is dead
  double wait_log_s = 10.0;      // "waiting for experience" reminder period [s]
  double sync_timeout_s = 30.0;  // sync: give up on a missing actor's chunk after this
  int threads = 1;               // libtorch intra-op threads
  // Validation (learner/validation.h): every validate_every iterations the policy flies
  // validate_episodes episodes in random worlds of each of validate_levels, drawn from
  // validate_seed (held back: never a training seed); the best becomes checkpoints/best.ckpt.
  int validate_every = 200;    // [iterations] (0: never)
  int validate_episodes = 64;  // per level
  std::string validate_levels = "5,7";
  std::int64_t validate_seed = 1000003;
  int validate_nice = 5;  // the validation process' priority below the actors'

  void describe(config::Fields& f);
};

// A training run: stop criteria (the learner applies them) and `navrl train`'s processes.
struct TrainConfig {
  int actors = 0;              // actor processes; 0 = one per free core
  std::string cpus;            // "0,1,..." cores for learner then actors; "" = auto
  double max_minutes = 15.0;   // wall-clock budget (0: none)
  int until_level = -1;        // stop once this level passes its threshold twice (two windows)
  double until_success = 0.0;  // stop once the promote metric over the window reaches it
  int max_iterations = 0;      // 0: no limit
  bool restart_actors = true;  // restart a crashed actor
  int pretrain_frames = 8000;  // dataset size when no VAE is given
  int pretrain_epochs = 6;

  void describe(config::Fields& f);
};

// The model-based baseline `navrl eval --planner ceres` (actors/ceres_planner.h): a
// receding-horizon trajectory optimised with Ceres every RL step from the depth image and
// the state, its first command flown like a policy action.
struct PlannerConfig {
  int horizon_steps = 10;     // commands optimised, one per 0.2 s RL step
  double clearance_m = 0.9;   // body centre to obstacle: hinge below this [m]
  double w_goal = 1.0;        // goal distance (soft-L1, ~linear far away)
  double w_clearance = 6.0;   // hinge on clearance
  double w_smooth = 0.5;      // command changes between steps
  double w_terminal = 2.0;    // goal distance at the horizon's end
  int memory_frames = 10;     // depth frames whose points are kept (in the goal frame)
  double grid_cell_m = 0.1;   // 2-D distance field resolution [m]
  double grid_size_m = 16.0;  // ... side, centred on the drone [m]
  double band_m = 0.5;        // points within this height of the drone are obstacles [m]
  int max_iterations = 15;    // Ceres iterations per start
  int starts = 3;             // warm start + turning arcs; the lowest cost wins
  double tau_u_s = 0.3;       // the planner's model of the velocity response [s]
  double tau_w_s = 0.3;
  double tau_r_s = 0.1;

  void describe(config::Fields& f);
};

struct Config {
  RunConfig run;
  DdsConfig dds;
  SimConfig sim;
  VaeConfig vae;
  PpoConfig ppo;
  PolicyConfig policy;
  ActorConfig actor;
  LearnerConfig learner;
  TrainConfig train;
  PlannerConfig planner;

  void describe(config::Fields& f);
  // Cross-field and format checks the per-field limits cannot express; throws ConfigError.
  void validate() const;
};

// Where the configuration comes from, in the order it is applied.
struct ConfigSources {
  std::string preset;                  // --preset fast|thesis ("" = run.preset, default fast)
  std::vector<std::string> files;      // --config FILE.yaml (repeatable)
  std::vector<std::string> overrides;  // --set a.b.c=value (repeatable)
  std::string dds_profile;             // --dds-profile (wins over files and --set)
};

// sim.level_obstacle_height as 8 values (levels 0-7), each "asset" or "ceiling"; nullopt if
// the text is not one such value or 8 comma-separated ones.
std::optional<std::vector<std::string>> parse_level_obstacle_heights(const std::string& text);
// "5,7" -> {5, 7}: comma-separated curriculum levels 0-7, each once; nullopt otherwise.
std::optional<std::vector<int>> parse_levels(const std::string& text);

// Embedded defaults, the preset, FASTRTPS_DEFAULT_PROFILES_FILE, files, overrides;
// validated.
Config load_config(const ConfigSources& sources);
std::string to_yaml(Config config);
// The compiled-in text of a preset ("fast", "thesis"); throws ConfigError for other names.
const std::string& preset_yaml(const std::string& name);
// Writes the effective config next to a run's outputs (creates the directory).
void save_config(const Config& config, const std::string& path);

}  // namespace navrl

#include "config/config.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "config/config_io.h"
#include "sim/first_order.h"

namespace navrl {

void RunConfig::describe(config::Fields& f) {
  f.add("preset", preset, config::one_of({"fast", "thesis"}),
        "preset applied over the defaults: fast or thesis (also --preset)");
  f.add("run_id", run_id, config::any(), "prefix of every DDS topic; [A-Za-z0-9_-], 1-64 chars");
  f.add("seed", seed, config::range(0, 9.0e15), "root seed of every RNG");
  f.add("run_dir", run_dir, config::any(), "directory for the run's outputs");
}

void DdsConfig::describe(config::Fields& f) {
  f.add("domain_id", domain_id, config::range(0, 232), "DDS domain id");
  f.add("profile", profile, config::one_of_or_path({"local", "multihost", "builtin"}),
        "transport profile: local, multihost, builtin or an XML file");
  f.add("participant_profile", participant_profile, config::any(),
        "participant profile name in the XML (empty: the file's default)");
  f.add("discovery", discovery, config::any(),
        "host:port of a fast-discovery-server (empty: multicast discovery)");
  f.add("security", security, config::any(),
        "DDS Security: a directory made by navrl security init (empty: off)");
  f.add("security_identity", security_identity, config::any(),
        "identity in dds.security to use (empty: the process' role: learner, actor_<id> or "
        "actor, recorder, monitor)");
  f.add("weights_max_bytes", weights_max_bytes, config::range(1024, 2147483647.0),
        "largest weights blob accepted [bytes]");
  f.add("experience_writer_depth", experience_writer_depth, config::range(1, 4096),
        "unacknowledged experience chunks per actor before write blocks");
  f.add("experience_reader_depth", experience_reader_depth, config::range(1, 65536),
        "experience chunks buffered by the learner");
  f.add("depth_writer_depth", depth_writer_depth, config::range(1, 1024),
        "depth frames kept by an actor's writer");
  f.add("depth_reader_depth", depth_reader_depth, config::range(1, 65536),
        "depth frames buffered by the learner");
  f.add("write_block_timeout_ms", write_block_timeout_ms, config::range(1, 600000),
        "longest a blocked write waits [ms]");
  f.add("heartbeat_period_ms", heartbeat_period_ms, config::range(10, 60000),
        "reliable writers' heartbeat period [ms]");
}

void SimConfig::describe(config::Fields& f) {
  using config::range;
  f.add("dynamics", dynamics, config::one_of({"rigid_body", "kinematic", "first_order"}),
        "rigid_body (ODE + controller), kinematic (thesis velocity override) or first_order "
        "(per-axis gain, time constant, dead time, saturation: sim/first_order.h)");
  f.add("first_order_params", first_order_params, config::any(),
        "first_order: a params.yaml written by navrl sysid; empty: the built-in fit of the "
        "rigid_body mode");
  f.add("u_max_mps", u_max_mps, range(0.1, 10),
        "forward velocity at action 1 [m/s] (1: the thesis' clipped actions, §6.2.1/§6.3.2)");
  f.add("w_max_mps", w_max_mps, range(0.1, 5), "vertical velocity at action 1 [m/s]");
  f.add("r_max_radps", r_max_radps, range(0.1, 5), "yaw rate at action 1 [rad/s]");
  f.add("body_length_m", body_length_m, range(0.05, 3),
        "collision box of the airframe along x_B, rotors included [m]");
  f.add("body_width_m", body_width_m, range(0.05, 3), "collision box along y_B [m]");
  f.add("body_height_m", body_height_m, range(0.02, 1), "collision box along z_B [m]");
  f.add("collision_margin_m", collision_margin_m, range(0, 2),
        "seen obstacle points this close to the collision box's surface end the episode as a "
        "collision (thesis d_collision) [m]");
  f.add("out_of_bounds_penalty", out_of_bounds_penalty, range(-100, 0),
        "reward of the step that leaves the height bounds or the enclosure, like a collision's "
        "K_collision (0: none, as in the thesis, where leaving z in [0, 3] cost nothing but the "
        "rewards that would have followed)");
  f.add("physics_dt_s", physics_dt_s, range(0.001, 0.01), "physics and control period [s]");
  f.add("substeps", substeps, range(1, 200), "physics steps per RL step");
  f.add("camera_width", camera_width, range(16, 1920), "depth image width [px]");
  f.add("camera_height", camera_height, range(9, 1080), "depth image height [px]");
  f.add("camera_hfov_rad", camera_hfov_rad, range(0.2, 3.0), "horizontal field of view [rad]");
  f.add("camera_min_range_m", camera_min_range_m, range(0.0, 5), "nearer reads 0 [m]");
  // uint16 millimetres (DepthFrame, datasets) hold at most 65.535 m.
  f.add("camera_max_range_m", camera_max_range_m, range(1, 65), "no return reads 1 [m]");
  f.add("camera_x_m", camera_x_m, range(-1, 1), "camera x in the body frame [m]");
  f.add("camera_z_m", camera_z_m, range(-1, 1), "camera z in the body frame [m]");
  f.add("camera_pitch_rad", camera_pitch_rad, range(-1.5, 1.5), "camera pitch, + down [rad]");
  f.add("normalize_position", normalize_position, "scale p_GB_B by X/16 (DESIGN.md §4)");
  f.add("state_action_noise_std", state_action_noise_std, range(0, 1),
        "multiplicative N(1, std) noise on states and actions");
  f.add("depth_noise_std", depth_noise_std, range(0, 1),
        "gaussian depth noise: additive N(0, std) on normalised depth (thesis 7.2.3: 0.05)");
  f.add("depth_noise", depth_noise, config::one_of({"none", "gaussian", "stereo"}),
        "depth sensor model (sim/depth_sensor.h): none, gaussian (depth_noise_std) or stereo "
        "(stereo_*); the observation only, reward and VAE targets use the clean image");
  f.add("stereo_edge_jump", stereo_edge_jump, range(0.01, 10),
        "stereo: relative depth step between neighbours that makes an occlusion edge");
  f.add("stereo_edge_dropout", stereo_edge_dropout, range(0, 1),
        "stereo: probability the far side of an occlusion edge reads no return");
  f.add("stereo_range_k", stereo_range_k, range(0, 1),
        "stereo: range error sigma_z = k z^2 [1/m] (RealSense D435: < 2 % at 2 m = 0.01)");
  f.add("stereo_inverse_depth_step", stereo_inverse_depth_step, range(0, 1),
        "stereo: disparity quantisation as a quantum of 1/z [1/m] (0: none)");
  f.add("stereo_speckle", stereo_speckle, range(0, 1),
        "stereo: probability per pixel of a false match, uniform between min range and depth");
  f.add("stereo_dropout", stereo_dropout, range(0, 1),
        "stereo: probability per pixel of no return");
  f.add("stereo_holes", stereo_holes, range(0, 1000),
        "stereo: mean number (Poisson) of no-return discs per frame");
  f.add("stereo_hole_radius", stereo_hole_radius, range(0, 1),
        "stereo: radius of a no-return disc [fraction of the image width]");
  f.add("stereo_no_return", stereo_no_return, range(0, 1),
        "stereo: normalised reading of a pixel without depth (1: far, as IP-Basic expects; 0: "
        "a raw driver's zeros)");
  f.add("depth_latency_steps", depth_latency_steps, range(0, 50),
        "the observed depth is the frame of this many RL steps (0.2 s each) ago");
  f.add("level", level, range(0, 7), "curriculum level");
  f.add("layout", layout, config::any(),
        "fixed layout name (easy, medium, hard, hard-swapped, large) or YAML file");
  f.add("envs_dir", envs_dir, config::any(), "directory of the named layouts");
  f.add("layout_jitter_m", layout_jitter_m, range(0, 10),
        "fixed layouts: spawn and goal y (and z within the spawn heights) drawn per episode "
        "within +-this of the file's [m]");
  f.add("mirror_world", mirror_world,
        "fly the mirror image (y -> -y) of every world, level or layout, start jitter "
        "included: the same episodes as without, reflected (eval study 'mirrored')");
  f.add("spawn_z_min_m", spawn_z_min_m, range(0.2, 2.8), "lowest spawn/goal height [m]");
  f.add("spawn_z_max_m", spawn_z_max_m, range(0.2, 2.8), "highest spawn/goal height [m]");
  f.add("obstacle_height", obstacle_height, config::one_of({"auto", "asset", "ceiling"}),
        "asset (thesis-like heights), ceiling (every obstacle reaches the enclosure top) or "
        "auto (the layout file's obstacle_height; level_obstacle_height for levels)");
  f.add("obstacle_cap_m", obstacle_cap_m, range(0, 10),
        "ceiling-height obstacles continue this far above the height bound (a box over each "
        "one's footprint), as the walls do, so the camera never sees open space above an "
        "obstacle it may not fly over (0: they end at the bound) [m]");
  f.add("obstacle_cap_fraction", obstacle_cap_fraction, range(0, 1),
        "the share of episodes whose world has the obstacle caps, drawn per episode (the "
        "rest have none); navrl eval flies every episode of a study with the same cap");
  f.add("wall_fraction", wall_fraction, range(0, 1),
        "the share of curriculum worlds of levels 3-7 with a wall of fences across the "
        "enclosure and one opening (a 1.4-2.6 m gap or a U-arch door), drawn per world; "
        "navrl eval flies the command line's, whatever the policy trained with");
  f.add("wall_opening_to_side_m", wall_opening_to_side_m, range(0, 2),
        "the least distance from a wall's opening to the side walls (0: a door or gap may "
        "lie against one); navrl eval flies the command line's [m]");
  f.add("wall_opening_off_line_m", wall_opening_off_line_m, range(0, 8),
        "the least distance from a wall's opening to where the straight spawn-goal line "
        "crosses the wall, so that much wall blocks the line (0: anywhere; where the width "
        "leaves no room, the opening goes to the end farther from the line); navrl eval flies "
        "the command line's [m]");
  f.add("level_obstacle_height", level_obstacle_height, config::any(),
        "obstacle height of curriculum levels 0-7 under auto: asset or ceiling, one value "
        "for all or 8 comma-separated");
  f.add("world_check_resolution_m", world_check_resolution_m, range(0, 0.5),
        "grid size of the 3-D solvability check each generated world must pass, else it is "
        "regenerated (0: no check) [m]");
}

void VaeConfig::describe(config::Fields& f) {
  using config::range;
  f.add("reconstruction", reconstruction, config::one_of({"mse", "bce"}),
        "pixel loss: mse or bce (thesis table 8.1)");
  f.add("depth_weighted", depth_weighted, "weight pixels by K_depth (thesis eq. 5.11)");
  f.add("edge", edge, "add the edge loss (Canny mask, MAE x k_edge)");
  f.add("alpha_depth", alpha_depth, range(0, 1000), "alpha of K_depth");
  f.add("k_edge", k_edge, range(0, 1e6), "weight of the edge loss");
  f.add("kl_weight", kl_weight, range(0, 100), "weight of the KL term");
  f.add("lr", lr, range(1e-7, 1), "Adam learning rate");
  f.add("batch_size", batch_size, range(1, 4096), "images per step");
  f.add("epochs", epochs, range(1, 100000), "passes over the training split");
  f.add("test_fraction", test_fraction, range(0.0, 0.9), "share of frames held out for test");
  f.add("max_memory_mb", max_memory_mb, range(16, 1048576),
        "largest dataset loaded into memory [MiB]");
  f.add("threads", threads, range(0, 1024), "libtorch threads for vae-train (0: all cores)");
  f.add("denoise", denoise,
        "train a denoising VAE: inputs through the sim.depth_noise model, targets IP-Basic of "
        "the clean image (thesis ch. 10)");
  f.add("precision", precision, config::one_of({"auto", "fp32", "bf16"}),
        "training-step arithmetic: bf16 mixed precision (AVX512-BF16 CPUs), fp32, or auto (bf16 "
        "where the CPU has it)");
}

void PpoConfig::describe(config::Fields& f) {
  using config::range;
  f.add("mode", mode, config::one_of({"sync", "async"}),
        "sync (reproducible, actors wait for each update) or async (actors never wait)");
  f.add("max_policy_lag", max_policy_lag, range(0, 1000),
        "async: chunks older than this many policy versions are dropped");
  f.add("horizon", horizon, range(1, 1024), "T, steps per experience chunk");
  f.add("steps_per_iteration", steps_per_iteration, range(1, 1 << 24),
        "transitions per PPO update (whole chunks)");
  f.add("minibatch", minibatch, range(1, 1 << 24), "transitions per gradient step");
  f.add("mini_epochs", mini_epochs, range(1, 1000), "passes over each iteration's batch");
  f.add("gamma", gamma, range(0, 1), "discount factor");
  f.add("lambda", lambda, range(0, 1), "GAE lambda");
  f.add("clip", clip, range(0, 10), "PPO ratio clip (and value clip)");
  f.add("critic_coef", critic_coef, range(0, 1000), "weight of the value loss");
  f.add("clip_value", clip_value, "clip the value update like the ratio");
  f.add("entropy_coef", entropy_coef, range(0, 10), "weight of the entropy bonus");
  f.add("bounds_coef", bounds_coef, range(0, 10), "weight of the action-mean bounds loss");
  f.add("bounds_soft", bounds_soft, range(0, 100), "|mu| above this is penalised");
  f.add("grad_norm", grad_norm, range(0, 1e6), "gradient norm clip (0: none)");
  f.add("lr", lr, range(1e-8, 1), "initial Adam learning rate");
  f.add("lr_schedule", lr_schedule, config::one_of({"adaptive", "fixed"}),
        "adaptive (KL-based, rl_games) or fixed");
  f.add("kl_threshold", kl_threshold, range(1e-6, 10), "target KL of the adaptive schedule");
  f.add("lr_min", lr_min, range(1e-10, 1), "adaptive schedule's lower bound");
  f.add("lr_max", lr_max, range(1e-10, 1), "adaptive schedule's upper bound");
  f.add("normalize_advantage", normalize_advantage, "standardise advantages per iteration");
  f.add("normalize_value", normalize_value, "running mean/std normalisation of values");
  f.add("obs_clip", obs_clip, range(0.1, 1000), "normalised states clipped to +-this");
  f.add("obs_raw_clip", obs_raw_clip, range(0.1, 1e6),
        "raw states clipped to +-this before normalisation (thesis §6.3.2, Isaac Gym's "
        "clipObservations)");
  f.add("minibatch_order", minibatch_order, config::one_of({"contiguous", "shuffled"}),
        "contiguous: the same consecutive minibatches every mini-epoch (rl_games); shuffled: "
        "a new permutation each mini-epoch");
  f.add("kl_reference", kl_reference, config::one_of({"previous_pass", "behaviour"}),
        "KL of the adaptive lr: against the policy of the previous pass over each minibatch "
        "(rl_games refreshes the stored mu/sigma) or against the behaviour policy");
  f.add("initial_log_std", initial_log_std, range(-5, 2), "initial policy log sigma");
  f.add("ema_decay", ema_decay, range(0, 0.99999),
        "validation and best.ckpt fly a moving average of the weights, w_avg <- d w_avg + "
        "(1 - d) w per update (0: off, the trained weights)");
  f.add("rnn_lr_scale", rnn_lr_scale, range(0, 1),
        "GRU policies: the GRU cell and the first layer's state columns learn at this times "
        "lr (0: frozen)");
  f.add("mirror_coef", mirror_coef, range(0, 100),
        "weight of the mirror-symmetry loss: the policy's mean on the y -> -y mirror image of "
        "each step (depth flipped left-right) against the mirrored mean (0: off; on, actors "
        "encode every image twice and run a GRU policy on the mirror images too)");
}

void PolicyConfig::describe(config::Fields& f) {
  f.add("recurrent", recurrent, config::one_of({"none", "gru"}),
        "none: the thesis' MLP; gru: a GRU on the normalised observation whose state feeds the "
        "MLP beside the observation, trained by recurrent PPO over ppo.horizon-step sequences");
  f.add("rnn_units", rnn_units, config::range(1, 1024), "GRU hidden size (policy.recurrent: gru)");
  f.add("symmetric", symmetric,
        "the symmetrised policy: the mean of the network's action on the observation and, "
        "mirrored back, on its y -> -y mirror image (depth flipped left-right), and of its two "
        "values, so a mirrored world is flown as the mirrored flight. Actors act with it, PPO "
        "trains it, eval and validation fly it (twice the encoder and policy work; chunks "
        "carry the mirror images as with ppo.mirror_coef, which it excludes)");
}

void ActorConfig::describe(config::Fields& f) {
  using config::range;
  f.add("num_envs", num_envs, range(1, 4096), "B, envs per actor process");
  f.add("depth_every", depth_every, range(0, 1 << 20),
        "one depth frame per this many env steps (0: none)");
  f.add("heartbeat_ms", heartbeat_ms, range(50, 60000), "status heartbeat period [ms]");
  f.add("stochastic", stochastic, "sample actions (false: act with the policy mean)");
  f.add("wait_log_s", wait_log_s, range(0.1, 3600), "period of 'waiting' messages [s]");
  f.add("reconnect_after_s", reconnect_after_s, range(0, 3600),
        "learner unreachable this long (writes failing, or no weights while waiting): "
        "recreate the DDS participant; the learner followed silent this long: follow the next "
        "one heard (a restarted learner; 0: never) [s]");
  f.add("wait_readers", wait_readers, range(1, 64),
        "before its first chunk, wait (up to 10 s) until this many experience readers have "
        "matched: 1 = the learner; 2 when a recorder must see every chunk (navrl train --record "
        "sets it)");
  f.add("encoder_precision", encoder_precision, config::one_of({"auto", "fp32", "bf16"}),
        "the fast encoder's arithmetic: fp32, or bf16 inputs and weights with fp32 sums "
        "(AVX512-BF16 CPUs; bf16 elsewhere is an error); auto = bf16 where the CPU has it");
}

void LearnerConfig::describe(config::Fields& f) {
  using config::range;
  f.add("vae", vae, config::any(),
        "VAE weights file (vae_model.blob or vae_checkpoint.bin); empty: the committed "
        "reference of the preset");
  f.add("init_from", init_from, config::any(),
        "start from this policy file or checkpoint (its policy with Adam, normalisers and lr, "
        "the VAE it was trained with, its level and counters; the depth reservoir starts "
        "empty); empty: from scratch");
  f.add("init_sigma_min", init_sigma_min, range(0, 2),
        "with init_from: raise each action's policy sigma to at least this (re-opens "
        "exploration; 0: keep the file's)");
  f.add("episode_window", episode_window, range(1, 1000000), "episodes in the outcome rates");
  f.add("promote_metric", promote_metric, config::one_of({"goal_reached", "timeout"}),
        "success measure for promotion: goal_reached (timeout within 1 m) or timeout");
  f.add("promote_threshold", promote_threshold, range(0, 1), "promotion success rate");
  f.add("promote_window", promote_window, range(1, 1000000),
        "episodes at the current level the promotion rate is measured over");
  f.add("demote_threshold", demote_threshold, range(0, 1),
        "go back a level when the promotion metric over a full window at the level falls "
        "below this (0: never demote)");
  f.add("review_fraction", review_fraction, range(0, 1),
        "fraction of episodes the actors draw from a random level below the current one "
        "(mixed-level sampling; 0: all at the current level)");
  f.add("max_level", max_level, range(0, 7), "highest curriculum level");
  f.add("vae_every", vae_every, range(0, 1000000),
        "fine-tune the VAE every this many iterations (0: never)");
  f.add("vae_steps", vae_steps, range(1, 100000), "Adam steps per fine-tuning round");
  f.add("vae_batch", vae_batch, range(1, 4096), "images per fine-tuning step");
  f.add("vae_lr", vae_lr, range(1e-9, 1), "fine-tuning learning rate");
  f.add("vae_anchor", vae_anchor, range(0, 1e9), "weight of the latent anchor term");
  f.add("reservoir_frames", reservoir_frames, range(1, 1 << 22),
        "depth frames kept for fine-tuning (reservoir sample)");
  f.add("checkpoint_every", checkpoint_every, range(0, 1000000),
        "iterations between checkpoints (0: at the end only)");
  f.add("actor_timeout_s", actor_timeout_s, range(0.1, 3600),
        "an actor silent this long counts as dead [s]");
  f.add("wait_log_s", wait_log_s, range(0.1, 3600), "period of 'waiting' messages [s]");
  f.add("sync_timeout_s", sync_timeout_s, range(0.1, 3600),
        "sync: update without a missing actor's chunk after this [s]");
  f.add("threads", threads, range(1, 1024), "libtorch intra-op threads");
  f.add("validate_every", validate_every, range(0, 1 << 24),
        "validate the policy every this many iterations (0: never; a run that ends on its "
        "budget or level waits for the round still running) [iterations]");
  f.add("validate_episodes", validate_episodes, range(1, 100000), "validation episodes per level");
  f.add("validate_levels", validate_levels, config::any(),
        "comma-separated curriculum levels of the validation worlds, e.g. 5,7");
  f.add("validate_seed", validate_seed, range(0, 9.0e15),
        "seed of the validation worlds (keep it apart from run.seed and from test seeds)");
  f.add("validate_nice", validate_nice, range(0, 19),
        "priority of the validation process below the actors' (nice)");
}

void TrainConfig::describe(config::Fields& f) {
  using config::range;
  f.add("actors", actors, range(0, 1024), "actor processes (0: one per free core)");
  f.add("cpus", cpus, config::any(), "cores 'a,b,...': learner first, then actors; empty: auto");
  f.add("max_minutes", max_minutes, range(0, 1e7), "wall-clock budget [min] (0: none)");
  f.add("until_level", until_level, range(-1, 7),
        "stop once this level passes its promotion threshold, confirmed over a second window (-1: "
        "never)");
  f.add("until_success", until_success, range(0, 1),
        "stop once the promotion rate at the current level reaches this (0: never)");
  f.add("max_iterations", max_iterations, range(0, 1e9), "PPO iterations (0: no limit)");
  f.add("restart_actors", restart_actors, "navrl train restarts a crashed actor");
  f.add("pretrain_frames", pretrain_frames, range(64, 1e8),
        "depth frames for VAE pretraining when no VAE exists");
  f.add("pretrain_epochs", pretrain_epochs, range(1, 100000), "VAE pretraining epochs");
}

void Config::describe(config::Fields& f) {
  f.section("run", run);
  f.section("dds", dds);
  f.section("sim", sim);
  f.section("vae", vae);
  f.section("ppo", ppo);
  f.section("policy", policy);
  f.section("actor", actor);
  f.section("learner", learner);
  f.section("train", train);
  f.section("planner", planner);
}

void PlannerConfig::describe(config::Fields& f) {
  using config::range;
  f.add("horizon_steps", horizon_steps, range(1, 50), "commands optimised (0.2 s each)");
  f.add("clearance_m", clearance_m, range(0.1, 5), "hinge below this body-obstacle distance [m]");
  f.add("w_goal", w_goal, range(0, 1e3), "weight of the goal distance per step");
  f.add("w_clearance", w_clearance, range(0, 1e4), "weight of the clearance hinge");
  f.add("w_smooth", w_smooth, range(0, 1e3), "weight of command changes");
  f.add("w_terminal", w_terminal, range(0, 1e3), "weight of the goal distance at the end");
  f.add("memory_frames", memory_frames, range(1, 200), "depth frames whose points are kept");
  f.add("grid_cell_m", grid_cell_m, range(0.02, 1), "distance field cell [m]");
  f.add("grid_size_m", grid_size_m, range(2, 100), "distance field side [m]");
  f.add("band_m", band_m, range(0.05, 5), "points this near the drone's height are obstacles [m]");
  f.add("max_iterations", max_iterations, range(1, 1000), "Ceres iterations per start");
  f.add("starts", starts, range(1, 8), "initial guesses (warm start, then turning arcs)");
  f.add("tau_u_s", tau_u_s, range(0.01, 5), "planner model: forward velocity time constant [s]");
  f.add("tau_w_s", tau_w_s, range(0.01, 5), "planner model: vertical velocity time constant [s]");
  f.add("tau_r_s", tau_r_s, range(0.01, 5), "planner model: yaw rate time constant [s]");
}

namespace {
bool valid_run_id(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

bool valid_host_port(const std::string& s) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size()) return false;
  const std::string port = s.substr(colon + 1);
  if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5) return false;
  const int p = std::stoi(port);
  return p >= 1 && p <= 65535;
}
}  // namespace

std::optional<std::vector<int>> parse_levels(const std::string& text) {
  std::vector<int> levels;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    item.erase(0, item.find_first_not_of(' '));
    item.erase(item.find_last_not_of(' ') + 1);
    if (item.size() != 1 || item[0] < '0' || item[0] > '7') return std::nullopt;
    const int level = item[0] - '0';
    if (std::find(levels.begin(), levels.end(), level) != levels.end()) return std::nullopt;
    levels.push_back(level);
  }
  if (levels.empty()) return std::nullopt;
  return levels;
}

std::optional<std::vector<std::string>> parse_level_obstacle_heights(const std::string& text) {
  std::vector<std::string> values;
  for (std::size_t at = 0; at <= text.size();) {
    const std::size_t comma = std::min(text.find(',', at), text.size());
    std::string item = text.substr(at, comma - at);
    item.erase(0, item.find_first_not_of(' '));
    item.erase(item.find_last_not_of(' ') + 1);
    if (item != "asset" && item != "ceiling") return std::nullopt;
    values.push_back(item);
    at = comma + 1;
  }
  if (values.size() == 1) values.resize(8, values.front());
  if (values.size() != 8) return std::nullopt;
  return values;
}

void Config::validate() const {
  using config::ConfigError;
  if (!valid_run_id(run.run_id)) {
    throw ConfigError("config error: key 'run.run_id': value '" + run.run_id +
                      "' is not allowed; expected 1-64 characters of [A-Za-z0-9_-]");
  }
  if (run.run_dir.empty()) {
    throw ConfigError(
        "config error: key 'run.run_dir': value '' is not allowed; expected a "
        "directory path");
  }
  if (!dds.discovery.empty() && !valid_host_port(dds.discovery)) {
    throw ConfigError("config error: key 'dds.discovery': value '" + dds.discovery +
                      "' is not allowed; expected host:port with port in [1, 65535]");
  }
  const bool named =
      dds.profile == "local" || dds.profile == "multihost" || dds.profile == "builtin";
  if (!named && !std::filesystem::is_regular_file(dds.profile)) {
    throw ConfigError("config error: key 'dds.profile': file '" + dds.profile +
                      "' does not exist; expected local, multihost, builtin or an existing "
                      "Fast DDS XML profiles file");
  }
  if (sim.spawn_z_min_m > sim.spawn_z_max_m) {
    throw ConfigError("config error: key 'sim.spawn_z_min_m': value '" +
                      std::to_string(sim.spawn_z_min_m) + "' is out of range; expected <= " +
                      "sim.spawn_z_max_m (" + std::to_string(sim.spawn_z_max_m) + ")");
  }
  if (!dds.security.empty() &&
      !std::filesystem::is_regular_file(std::filesystem::path(dds.security) / "ca_cert.pem")) {
    throw ConfigError("config error: key 'dds.security': value '" + dds.security +
                      "' is not a directory made by `navrl security init` (no ca_cert.pem)");
  }
  if (!dds.security.empty() && !dds.discovery.empty()) {
    // Measured: secured participants never match through Fast DDS 2.9's discovery server
    // (EDP "Security manager returns an error"); the secure discovery server arrived in
    // Fast DDS 2.10 (eProsima/Fast-DDS#3181).
    throw ConfigError("config error: key 'dds.security' with dds.discovery '" + dds.discovery +
                      "': Fast DDS 2.9 cannot authenticate through a discovery server; use "
                      "multicast discovery (no dds.discovery) or a profile with initial peers");
  }
  if (!sim.first_order_params.empty()) {
    try {
      sim::read_first_order_params(sim.first_order_params);
    } catch (const std::exception& e) {
      throw ConfigError("config error: key 'sim.first_order_params': value '" +
                        sim.first_order_params + "' cannot be used: " + e.what());
    }
  }
  if (!parse_levels(learner.validate_levels)) {
    throw ConfigError("config error: key 'learner.validate_levels': value '" +
                      learner.validate_levels +
                      "' is not allowed; expected comma-separated levels 0-7, each once");
  }
  if (!parse_level_obstacle_heights(sim.level_obstacle_height)) {
    throw ConfigError("config error: key 'sim.level_obstacle_height': value '" +
                      sim.level_obstacle_height +
                      "' is not allowed; expected asset or ceiling, once or 8 times "
                      "comma-separated (levels 0-7)");
  }
  if (vae.denoise && sim.depth_noise == "none") {
    throw ConfigError(
        "config error: key 'vae.denoise': value 'true' needs a noise model; "
        "expected sim.depth_noise=gaussian or stereo (its inputs are noised with "
        "it)");
  }
  if (sim.depth_noise_std > 0 && sim.depth_noise != "gaussian") {
    throw ConfigError("config error: key 'sim.depth_noise_std': value '" +
                      std::to_string(sim.depth_noise_std) +
                      "' has no effect with sim.depth_noise '" + sim.depth_noise +
                      "'; expected sim.depth_noise=gaussian, or 0");
  }
  if (sim.world_check_resolution_m > 0 && sim.world_check_resolution_m < 0.05) {
    throw ConfigError("config error: key 'sim.world_check_resolution_m': value '" +
                      std::to_string(sim.world_check_resolution_m) +
                      "' is out of range; expected 0 (off) or a number in [0.05, 0.5]");
  }
  if (sim.camera_min_range_m >= sim.camera_max_range_m) {
    throw ConfigError("config error: key 'sim.camera_min_range_m': value '" +
                      std::to_string(sim.camera_min_range_m) +
                      "' is out of range; expected < sim.camera_max_range_m");
  }
  if (ppo.lr_min > ppo.lr_max) {
    throw ConfigError("config error: key 'ppo.lr_min': value '" + std::to_string(ppo.lr_min) +
                      "' is out of range; expected <= ppo.lr_max (" + std::to_string(ppo.lr_max) +
                      ")");
  }
  if (!train.cpus.empty()) {
    for (std::size_t at = 0; at <= train.cpus.size();) {
      const std::size_t comma = std::min(train.cpus.find(',', at), train.cpus.size());
      const std::string item = train.cpus.substr(at, comma - at);
      if (item.empty() || item.size() > 4 ||
          item.find_first_not_of("0123456789") != std::string::npos) {
        throw ConfigError("config error: key 'train.cpus': value '" + train.cpus +
                          "' is not allowed; expected core numbers like '0,1,2'");
      }
      at = comma + 1;
    }
  }
  if (dds.experience_reader_depth < dds.experience_writer_depth) {
    throw ConfigError("config error: key 'dds.experience_reader_depth': value '" +
                      std::to_string(dds.experience_reader_depth) +
                      "' is out of range; expected >= dds.experience_writer_depth (" +
                      std::to_string(dds.experience_writer_depth) + ")");
  }
}

namespace generated {
extern const std::string kPresetFastYaml;
extern const std::string kPresetThesisYaml;
}  // namespace generated

const std::string& preset_yaml(const std::string& name) {
  if (name == "fast") return generated::kPresetFastYaml;
  if (name == "thesis") return generated::kPresetThesisYaml;
  throw config::ConfigError("config error: preset '" + name +
                            "' is not allowed; expected one of fast, thesis");
}

namespace {
// Defaults, then the preset's YAML, then the user's sources (which may name another preset).
Config load_with_preset(const ConfigSources& sources, const std::string& preset) {
  Config cfg;
  config::Fields fields;
  cfg.describe(fields);
  config::apply_yaml_text(preset_yaml(preset), "preset '" + preset + "'", fields);
  cfg.run.preset = preset;
  // Fast DDS' own variable names a profiles file for every participant of the process.
  if (const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE"); env && *env) {
    cfg.dds.profile = env;
  }
  for (const std::string& file : sources.files) config::apply_yaml_file(file, fields);
  for (const std::string& o : sources.overrides) config::apply_override(o, fields);
  if (!sources.preset.empty()) config::apply_override("run.preset=" + sources.preset, fields);
  if (!sources.dds_profile.empty()) {
    config::apply_override("dds.profile=" + sources.dds_profile, fields);
  }
  return cfg;
}
}  // namespace

Config load_config(const ConfigSources& sources) {
  Config cfg = load_with_preset(sources, sources.preset.empty() ? "fast" : sources.preset);
  // A file or --set named another preset: start over from that preset's values, so
  // "run.preset: thesis" in a file means the same as --preset thesis.
  if (cfg.run.preset != (sources.preset.empty() ? "fast" : sources.preset)) {
    cfg = load_with_preset(sources, cfg.run.preset);
  }
  cfg.validate();
  return cfg;
}

std::string to_yaml(Config config) {
  config::Fields fields;
  config.describe(fields);
  return config::to_yaml(fields);
}

void save_config(const Config& config, const std::string& path) {
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p);
  out << "# effective navrl configuration\n" << to_yaml(config);
  out.close();
  if (!out) throw std::runtime_error("cannot write config to '" + path + "'");
}

}  // namespace navrl

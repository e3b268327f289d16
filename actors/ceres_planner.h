#pragma once
// A model-based baseline for the learned policy (`navrl eval --planner ceres`): a
// receding-horizon local planner that sees what the policy sees (the state and the depth
// image) and flies through the same controller, camera and episode rules.
//
// Every RL step (0.2 s), per env:
//   1. The depth image is back-projected (every few pixels) into the goal frame G (axes of W,
//      origin at the goal: the state gives the drone's position relative to the goal). The
//      points of the last `planner.memory_frames` images are kept: a short-term local map,
//      as classical local planners keep one (the policy has no memory).
//   2. Points within `planner.band_m` of the drone's height are projected onto a 2-D grid
//      around the drone, and OpenCV's distance transform turns it into a distance field,
//      read with Ceres' bicubic interpolator so that it is differentiable.
//   3. Ceres optimises `planner.horizon_steps` commands (u, w, r), bounded by the action
//      limits (u not below -u_max / 2: backwards it flies blind), through a unicycle model with
//      first-order velocity lags (planner.tau_*): goal distance per step and at the end (soft-L1,
//      so it pulls about equally from far and near), a hinge on the distance field below
//      `planner.clearance_m`, and command changes. Starts: the previous solution shifted by one
//      step, then arcs turning left and right; the lowest final cost wins, and its first command is
//      flown.
// Unknown space (outside the view and the memory) counts as free, as for any local planner.

#include <memory>

#include "actors/env.h"
#include "actors/evaluator.h"
#include "config/config.h"

namespace navrl::actors {

std::unique_ptr<EvalController> make_ceres_planner(const EnvParams& env,
                                                   const PlannerConfig& config);

}  // namespace navrl::actors

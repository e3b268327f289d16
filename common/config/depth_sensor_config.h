#pragma once
// sim.depth_noise and its keys as the parameters of sim/depth_sensor.h (actors' envs, and the
// learner when it noises VAE inputs).

#include "config/config.h"
#include "sim/depth_sensor.h"

namespace navrl {

// Assumes a validated config (sim.depth_noise is one of the known models).
sim::DepthSensorParams depth_sensor_params(const SimConfig& sim);

}  // namespace navrl

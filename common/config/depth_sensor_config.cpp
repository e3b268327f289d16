#include "config/depth_sensor_config.h"

namespace navrl {

sim::DepthSensorParams depth_sensor_params(const SimConfig& s) {
  sim::DepthSensorParams p;
  p.model = sim::depth_noise_model_from_name(s.depth_noise);
  p.gaussian_std = s.depth_noise_std;
  p.stereo.edge_jump = s.stereo_edge_jump;
  p.stereo.edge_dropout = s.stereo_edge_dropout;
  p.stereo.range_k = s.stereo_range_k;
  p.stereo.inverse_depth_step = s.stereo_inverse_depth_step;
  p.stereo.speckle = s.stereo_speckle;
  p.stereo.dropout = s.stereo_dropout;
  p.stereo.holes = s.stereo_holes;
  p.stereo.hole_radius = s.stereo_hole_radius;
  p.stereo.no_return = static_cast<float>(s.stereo_no_return);
  p.latency_steps = s.depth_latency_steps;
  return p;
}

}  // namespace navrl

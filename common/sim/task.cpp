#include "sim/task.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <immintrin.h>

namespace navrl::sim {
namespace {

// Clip to [-1, 1]; NaN (a broken network output, STYLE.md §4) becomes the neutral command 0.
double clip_unit(float a) {
  if (std::isnan(a)) return 0.0;
  return std::clamp(static_cast<double>(a), -1.0, 1.0);
}

}  // namespace

std::array<float, kStateDim> build_state_observation(const BodyState& s,
                                                     const Eigen::Vector3d& p_WG,
                                                     double position_scale) {
  // Normalising guards against integrator drift; for a unit quaternion it only rounds.
  Eigen::Quaterniond q_WB = s.q_WB.normalized();
  // q and -q are the same rotation; fixing w >= 0 keeps the observation single-valued.
  if (q_WB.w() < 0) q_WB.coeffs() = -q_WB.coeffs();
  const Eigen::Matrix3d R_BW = q_WB.toRotationMatrix().transpose();

  // Thesis eq. 4.2/4.3: position and velocity relative to the goal, expressed in B. G is
  // parallel to W and stationary, so v_GB = v_WB and only the offset p_WB - p_WG changes.
  const Eigen::Vector3d p_GB_B = R_BW * (s.p_WB - p_WG) / position_scale;
  const Eigen::Vector3d v_GB_B = R_BW * s.v_WB_W;

  std::array<float, kStateDim> obs{};
  for (int i = 0; i < 3; ++i) {
    obs[0 + i] = static_cast<float>(p_GB_B[i]);
    obs[3 + i] = static_cast<float>(v_GB_B[i]);
    obs[10 + i] = static_cast<float>(s.w_WB_B[i]);
  }
  obs[6] = static_cast<float>(q_WB.w());
  obs[7] = static_cast<float>(q_WB.x());
  obs[8] = static_cast<float>(q_WB.y());
  obs[9] = static_cast<float>(q_WB.z());
  return obs;
}

bool is_collision(bool contact, double clearance_m, const RewardParams& params) {
  return contact || clearance_m <= params.d_collision_m;  // eq. 5.7
}

RewardTerms compute_reward(const BodyState& s, const Eigen::Vector3d& p_WG, double d_obst_m,
                           double clearance_m, bool contact, const RewardParams& params) {
  const Eigen::Matrix3d R_WB = s.q_WB.normalized().toRotationMatrix();
  const Eigen::Vector3d v_B = R_WB.transpose() * s.v_WB_W;  // u, v, w of thesis eq. 4.3
  const double u = v_B.x();                                 // forward [m/s]
  const double w = v_B.z();                                 // vertical [m/s]
  const double r = s.w_WB_B.z();                            // yaw rate [rad/s]
  // World-z component of the body z axis, R_WB e_z (DESIGN.md §5 replacement of eq. 5.3).
  const double up_z = R_WB(2, 2);

  RewardTerms t;
  t.r_pos = params.k_pos / (1.0 + (s.p_WB - p_WG).norm());                    // eq. 5.1
  t.r_vel = params.k_vel / (1.0 + v_B.norm());                                // eq. 5.2
  t.r_up = params.k_up / (1.0 + (1.0 - up_z) * (1.0 - up_z));                 // eq. 5.3'
  t.r_spin = params.k_spin / (1.0 + r * r);                                   // eq. 5.4
  const double u_back = std::min(u, 0.0);                                     // eq. 5.5
  t.p_vel = params.alpha_vert * w * w + params.alpha_back * u_back * u_back;  // eq. 5.5
  const double intrusion_m = std::max(0.0, params.d_eps_m - d_obst_m);        // eq. 5.6
  t.p_depth = params.mu_dist * intrusion_m * intrusion_m;                     // eq. 5.6
  t.p_collision = is_collision(contact, clearance_m, params) ? params.k_collision : 0.0;
  // Eq. 5.8: the stay-still / upright / no-spin terms matter only near the goal, so they are
  // weighted by R_pos.
  t.total = t.r_pos + t.r_pos * (t.r_vel + t.r_up + t.r_spin) + t.p_vel + t.p_depth + t.p_collision;
  return t;
}

double CameraModel::focal_px() const { return 0.5 * width / std::tan(0.5 * hfov_rad); }

Eigen::Vector3d CameraModel::ray_C(int row, int col) const {
  // Pixel centres sit half a pixel in; columns run from +y_C (left), rows from +z_C (top).
  const double u = col + 0.5;
  const double v = row + 0.5;
  return Eigen::Vector3d(focal_px(), 0.5 * width - u, 0.5 * height - v).normalized();
}

namespace {

// The two per-pixel passes below run over every pixel of every env step (129,600 at 480x270),
// so each has an AVX-512 row loop beside the portable one, taken where the CPU has AVX-512F
// (the project builds for plain x86-64; the functions are compiled for AVX-512 by attribute).
// Both give bit-identical results: the same double operations per pixel, and minima do not
// depend on order. The vector code only uses multiplies, adds, compares and minima on separate
// values, so no multiply-add can be contracted into an FMA with a different rounding.
#define NAVRL_AVX512 __attribute__((target("avx512f")))

bool use_avx512(PixelLoop loop) {
  static const bool has = __builtin_cpu_supports("avx512f");
  return loop == PixelLoop::kFastest && has;
}

// min over one row's pixels with a return (0 < d < 1) of d^2 (f2_dy2 + dx2[col]); *below is
// set when a pixel reads <= 0 (nearer than min range). NaN and d >= 1 carry no return.
double row_min_sq(const float* line, int width, const double* dx2, double f2_dy2, bool* below) {
  double best = std::numeric_limits<double>::infinity();
  for (int col = 0; col < width; ++col) {
    const float d = line[col];
    if (!(d < 1.0f)) continue;  // no return (1.0; noise may push it above); NaN: no data
    if (d <= 0.0f) {            // nearer than the sensor's min range (or noise below it)
      *below = true;
      continue;
    }
    const double dd = static_cast<double>(d);
    best = std::min(best, dd * dd * (f2_dy2 + dx2[col]));
  }
  return best;
}

// The same, 16 pixels per step (two halves of 8 doubles), the row's tail under a mask.
NAVRL_AVX512 double row_min_sq_avx512(const float* line, int width, const double* dx2,
                                      double f2_dy2, bool* below) {
  const __m512 one = _mm512_set1_ps(1.0f), zero = _mm512_setzero_ps();
  const __m512d base = _mm512_set1_pd(f2_dy2);
  __m512d best = _mm512_set1_pd(std::numeric_limits<double>::infinity());
  __mmask16 any_below = 0;
  for (int col = 0; col < width; col += 16) {
    const __mmask16 in_row =
        width - col >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << (width - col)) - 1);
    const __m512 d = _mm512_maskz_loadu_ps(in_row, line + col);
    // Ordered compares are false for NaN, as the portable loop's tests are.
    const __mmask16 lt1 = _mm512_mask_cmp_ps_mask(in_row, d, one, _CMP_LT_OQ);
    any_below |= _mm512_mask_cmp_ps_mask(lt1, d, zero, _CMP_LE_OQ);
    const __mmask16 valid = _mm512_mask_cmp_ps_mask(lt1, d, zero, _CMP_GT_OQ);
    // The zero-masked forms because GCC 12 warns -Wmaybe-uninitialized inside the plain ones
    // (GCC bug 105593); same instructions.
    const __m256 halves[2] = {
        _mm256_castpd_ps(_mm512_maskz_extractf64x4_pd(0xFF, _mm512_castps_pd(d), 0)),
        _mm256_castpd_ps(_mm512_maskz_extractf64x4_pd(0xFF, _mm512_castps_pd(d), 1))};
    for (int half = 0; half < 2; ++half) {
      const __mmask8 m = static_cast<__mmask8>(valid >> (8 * half));
      if (m == 0) continue;
      const __m512d dd = _mm512_maskz_cvtps_pd(0xFF, halves[half]);
      const __m512d w = _mm512_add_pd(base, _mm512_maskz_loadu_pd(m, dx2 + col + 8 * half));
      best = _mm512_mask_min_pd(best, m, best, _mm512_mul_pd(_mm512_mul_pd(dd, dd), w));
    }
  }
  if (any_below) *below = true;
  alignas(64) double lanes[8];
  _mm512_store_pd(lanes, best);
  return *std::min_element(lanes, lanes + 8);
}

// dx^2 per column, dx = cx - (col + 0.5): one table per thread, reused across calls.
const double* column_dx2(const CameraModel& cam) {
  thread_local std::vector<double> dx2;
  dx2.resize(static_cast<std::size_t>(cam.width));
  const double cx = 0.5 * cam.width;
  for (int col = 0; col < cam.width; ++col) {
    const double dx = cx - (col + 0.5);
    dx2[col] = dx * dx;
  }
  return dx2.data();
}

// Indices of the pixels of [col, col + 16) of a row that read below `limit` (ordered: NaN
// never), as a bit mask; pixels past `width` never.
NAVRL_AVX512 unsigned below_mask_avx512(const float* line, int col, int width, float limit) {
  const __mmask16 in_row =
      width - col >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << (width - col)) - 1);
  const __m512 d = _mm512_maskz_loadu_ps(in_row, line + col);
  return _mm512_mask_cmp_ps_mask(in_row, d, _mm512_set1_ps(limit), _CMP_LT_OQ);
}

// The pixel (index into n) with the smallest return 0 < d < 1, the lowest index among equal
// ones; -1 when no pixel has a return. *touching is set when a pixel reads <= 0.
int nearest_return(const float* depth, int n, bool* touching) {
  int best_i = -1;
  float best = 1.0f;
  for (int i = 0; i < n; ++i) {
    const float d = depth[i];
    if (!(d < 1.0f)) continue;
    if (d <= 0.0f) {
      *touching = true;
    } else if (d < best) {
      best = d;
      best_i = i;
    }
  }
  return best_i;
}

// The same, 16 pixels per step: each lane keeps its smallest value and where it was.
NAVRL_AVX512 int nearest_return_avx512(const float* depth, int n, bool* touching) {
  const __m512 one = _mm512_set1_ps(1.0f), zero = _mm512_setzero_ps();
  __m512 best = one;
  __m512i best_i = _mm512_set1_epi32(-1);
  __m512i idx = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  __mmask16 any_touching = 0;
  for (int i = 0; i < n; i += 16) {
    const __mmask16 in = n - i >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << (n - i)) - 1);
    const __m512 d = _mm512_maskz_loadu_ps(in, depth + i);
    const __mmask16 lt1 = _mm512_mask_cmp_ps_mask(in, d, one, _CMP_LT_OQ);
    any_touching |= _mm512_mask_cmp_ps_mask(lt1, d, zero, _CMP_LE_OQ);
    const __mmask16 valid = _mm512_mask_cmp_ps_mask(lt1, d, zero, _CMP_GT_OQ);
    // Strictly smaller only, so each lane keeps its first index among equal values.
    const __mmask16 better = _mm512_mask_cmp_ps_mask(valid, d, best, _CMP_LT_OQ);
    best = _mm512_mask_mov_ps(best, better, d);
    best_i = _mm512_mask_mov_epi32(best_i, better, idx);
    idx = _mm512_add_epi32(idx, _mm512_set1_epi32(16));
  }
  if (any_touching) *touching = true;
  alignas(64) float v[16];
  alignas(64) std::int32_t at[16];
  _mm512_store_ps(v, best);
  _mm512_store_si512(at, best_i);
  int best_lane = -1;
  for (int l = 0; l < 16; ++l) {
    if (at[l] < 0) continue;
    if (best_lane < 0 || v[l] < v[best_lane] || (v[l] == v[best_lane] && at[l] < at[best_lane])) {
      best_lane = l;
    }
  }
  return best_lane < 0 ? -1 : at[best_lane];
}

}  // namespace

double min_obstacle_distance(const float* depth, const CameraModel& cam, PixelLoop loop) {
  // A pixel of normalised value d back-projects to the point (z/f) (f, dx, dy) with
  // z = d max_range, whose norm is z sqrt(f^2 + dx^2 + dy^2) / f (thesis §5.1.1: the minimum
  // norm over the point cloud). Minimising d^2 (f^2 + dx^2 + dy^2) instead and scaling once
  // at the end saves a square root per pixel.
  const double f = cam.focal_px();
  const double f2 = f * f;
  const double cy = 0.5 * cam.height;
  const double* dx2 = column_dx2(cam);
  const bool avx512 = use_avx512(loop);
  constexpr double kNoReturn = std::numeric_limits<double>::infinity();
  double best_sq = kNoReturn;  // min of d^2 (f^2 + dx^2 + dy^2) over pixels with a return
  bool below_min_range = false;
  for (int row = 0; row < cam.height; ++row) {
    const double dy = cy - (row + 0.5);
    const double f2_dy2 = f2 + dy * dy;
    const float* line = depth + static_cast<std::ptrdiff_t>(row) * cam.width;
    best_sq =
        std::min(best_sq, avx512 ? row_min_sq_avx512(line, cam.width, dx2, f2_dy2, &below_min_range)
                                 : row_min_sq(line, cam.width, dx2, f2_dy2, &below_min_range));
  }
  double best_m = cam.max_range_m;  // nothing seen
  if (best_sq < kNoReturn) best_m = cam.max_range_m * std::sqrt(best_sq) / f;
  if (below_min_range) best_m = std::min(best_m, cam.min_range_m);
  return best_m;
}

double min_body_clearance(const float* depth, const CameraModel& cam, const Eigen::Vector3d& p_BC,
                          const Eigen::Matrix3d& R_BC, const CollisionBody& body, PixelLoop loop) {
  // A pixel of normalised value d back-projects to p_C = z (1, dx/f, dy/f) with z = d max_range
  // (z-depth along x_C), i.e. p_B = p_BC + R_BC p_C. Its distance to the box is at least its
  // range from the camera minus the camera's farthest distance to the box, `reach` (triangle
  // inequality), and the range is at least z: pixels with z >= best + reach cannot improve the
  // minimum. That test runs on the raw float (d >= d_skip), so the far pixels, almost all of
  // them, cost one comparison (with AVX-512, one per 16 pixels). The bound starts from the
  // pixel of the smallest z, measured first: starting from max range instead made every pixel
  // nearer than max range + reach a candidate until a near one came up (the floor, in the
  // lower rows), 14 % of a 480x270 actor's time.
  const Eigen::Vector3d h = body.half_extents_m();
  const double reach_m = (p_BC.cwiseAbs() + h).norm();  // camera to the farthest box corner
  const double f = cam.focal_px();
  const double cx = 0.5 * cam.width;
  const double cy = 0.5 * cam.height;
  const bool avx512 = use_avx512(loop);
  double best_m = cam.max_range_m;  // nothing seen
  // Rounded up a little so that float rounding never skips a pixel that could win.
  auto skip_above = [&](double best) {
    return static_cast<float>((best + reach_m) / cam.max_range_m * (1.0 + 1e-6));
  };
  float d_skip = std::min(1.0f, skip_above(best_m));
  // One pixel (with AVX-512, one that passed an older, larger d_skip); false for a pixel
  // nearer than the sensor's min range, which is treated as touching: clearance 0.
  auto visit = [&](const float* line, double dy_f, int col) {
    const float d = line[col];
    if (!(d < d_skip)) return true;  // too far to matter, no return (1.0), or NaN (no data)
    if (d <= 0.0f) return false;
    const double z = static_cast<double>(d) * cam.max_range_m;
    const Eigen::Vector3d p_C(z, z * (cx - (col + 0.5)) / f, z * dy_f);
    const double c = body.distance_m(p_BC + R_BC * p_C);
    if (c < best_m) {
      best_m = c;
      d_skip = std::min(d_skip, skip_above(best_m));
    }
    return true;
  };
  auto dy_f_of = [&](int row) { return (cy - (row + 0.5)) / f; };
  bool touching = false;
  const int n = cam.width * cam.height;
  const int nearest =
      avx512 ? nearest_return_avx512(depth, n, &touching) : nearest_return(depth, n, &touching);
  if (touching) return 0.0;
  if (nearest < 0) return best_m;  // no returns
  const int nearest_row = nearest / cam.width;
  visit(depth + static_cast<std::ptrdiff_t>(nearest_row) * cam.width, dy_f_of(nearest_row),
        nearest % cam.width);
  for (int row = 0; row < cam.height; ++row) {
    const double dy_f = dy_f_of(row);
    const float* line = depth + static_cast<std::ptrdiff_t>(row) * cam.width;
    if (avx512) {
      for (int col = 0; col < cam.width; col += 16) {
        // The candidates, lowest column first, as the portable loop visits them.
        for (unsigned m = below_mask_avx512(line, col, cam.width, d_skip); m != 0; m &= m - 1) {
          if (!visit(line, dy_f, col + __builtin_ctz(m))) return 0.0;
        }
      }
    } else {
      for (int col = 0; col < cam.width; ++col) {
        if (!visit(line, dy_f, col)) return 0.0;
      }
    }
  }
  return best_m;
}

bool out_of_bounds(const Eigen::Vector3d& p_WB, const Bounds& b) {
  // Written as "not inside" so that a non-finite position (a diverged simulation) ends the
  // episode instead of running on.
  const bool inside = std::abs(p_WB.x()) <= b.x_half_m && std::abs(p_WB.y()) <= b.y_half_m &&
                      p_WB.z() >= b.z_min_m && p_WB.z() <= b.z_max_m;
  return !inside;
}

EpisodeEnd check_episode_end(bool collision, bool out_of_bounds, int step, int max_steps) {
  EpisodeEnd e;
  if (collision) {
    e.outcome = Outcome::kCollision;
    e.terminated = true;
  } else if (out_of_bounds) {
    e.outcome = Outcome::kOutOfBounds;
    e.terminated = true;
  } else if (step >= max_steps) {
    // The state is not terminal, only the episode budget ran out: the learner bootstraps.
    e.outcome = Outcome::kTimeout;
    e.truncated = true;
  }
  return e;
}

void add_end_penalty(const EpisodeEnd& end, const RewardParams& params, RewardTerms* terms) {
  if (end.outcome != Outcome::kOutOfBounds) return;
  terms->p_bounds = params.k_out_of_bounds;
  terms->total += terms->p_bounds;
}

VelocityCommand scale_action(const float* action3, const ActionScale& scale) {
  VelocityCommand c;
  c.u_mps = clip_unit(action3[0]) * scale.u_max_mps;
  c.w_mps = clip_unit(action3[1]) * scale.w_max_mps;
  c.r_radps = clip_unit(action3[2]) * scale.r_max_radps;
  return c;
}

}  // namespace navrl::sim

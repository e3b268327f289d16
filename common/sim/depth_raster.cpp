#include "sim/depth_raster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace navrl::sim {
namespace {

// floor/ceil of x clamped to [lo, hi] before the conversion (x may be far outside int range).
int clamp_to(double x, int lo, int hi) {
  if (!(x > lo)) return lo;
  if (!(x < hi)) return hi;
  return static_cast<int>(x);
}

// The whole pass is compiled for the widest vectors the CPU has (GCC picks the clone when
// the program loads): the pixel loops vectorise 16 wide, and floor/ceil become one
// instruction instead of the baseline x86-64 sequence.
#define NAVRL_RASTER_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))

// One row of one triangle: where every edge function e_k(u) = a[k] + b[k] u is >= 0 at the
// pixel centre u = col + 0.5, keep the nearer of the image and the plane's inverse depth
// wa + wb u.
struct RowSpan {
  float a[3], b[3], wa, wb;
};

inline void fill_span(const RowSpan& s, int c0, int c1, float* line) {
  for (int col = c0; col <= c1; ++col) {
    const float u = static_cast<float>(col) + 0.5f;
    const float w = s.wa + s.wb * u;
    const bool inside = (s.a[0] + s.b[0] * u >= 0.0f) & (s.a[1] + s.b[1] * u >= 0.0f) &
                        (s.a[2] + s.b[2] * u >= 0.0f) & (w > line[col]);
    line[col] = inside ? w : line[col];
  }
}

// Inverse depth to the ray cast's output: 1 where nothing beat w_none, 0 nearer than the min
// range, else z / max_range.
inline void to_normalised_depth(float* img, std::size_t n, float w_none, float min_range,
                                float max_range) {
  const float inv_max_range = 1.0f / max_range;
  for (std::size_t i = 0; i < n; ++i) {
    const float w = img[i];
    const float z = 1.0f / w;
    const float d = z < min_range ? 0.0f : std::min(z * inv_max_range, 1.0f);
    img[i] = w > w_none ? d : 1.0f;
  }
}

NAVRL_RASTER_CLONES void rasterize(const TriangleMesh& mesh_W, const CameraModel& model,
                                   const Eigen::Vector3d& p_WC, const Eigen::Quaterniond& q_WC,
                                   float* out) {
  const int width = model.width;
  const int height = model.height;
  const double f = model.focal_px();
  const double cx = 0.5 * width;
  const double cy = 0.5 * height;
  const float max_range = static_cast<float>(model.max_range_m);
  const float min_range = static_cast<float>(model.min_range_m);

  // The image holds inverse z-depth 1/x until the last pass; "nothing within range" is the
  // inverse max range, which a surface must beat to count.
  const float w_none = 1.0f / max_range;
  std::fill(out, out + static_cast<std::size_t>(width) * height, w_none);

  const Eigen::Matrix3d R_CW = q_WC.toRotationMatrix().transpose();
  thread_local std::vector<Eigen::Vector3d> p_C;
  p_C.resize(mesh_W.vertices.size());
  for (std::size_t i = 0; i < p_C.size(); ++i) {
    p_C[i] = R_CW * (mesh_W.vertices[i].cast<double>() - p_WC);
  }

  // Near plane of the bounding boxes only (the coverage test needs none): the part of a
  // triangle nearer than this to the camera plane is left out of its box. It would read 0
  // (nearer than the min range) and is on screen only if the surface touches the lens.
  const double x_near = 1e-3 * model.min_range_m;
  const double x_far = model.max_range_m;
  // Side planes of the view frustum through the outer pixel edges (|y| = tan_u x, |z| =
  // tan_v x), one pixel wider for the box rounding below.
  const double tan_u = (cx + 1.0) / f;
  const double tan_v = (cy + 1.0) / f;

  for (const Eigen::Vector3i& tri : mesh_W.triangles) {
    const Eigen::Vector3d& a = p_C[static_cast<std::size_t>(tri[0])];
    const Eigen::Vector3d& b = p_C[static_cast<std::size_t>(tri[1])];
    const Eigen::Vector3d& c = p_C[static_cast<std::size_t>(tri[2])];
    const double x_max = std::max({a.x(), b.x(), c.x()});
    const double x_min = std::min({a.x(), b.x(), c.x()});
    if (x_max <= x_near || x_min >= x_far) continue;  // behind the camera, or beyond range
    // Screen box of the part inside the view volume: the triangle clipped (Sutherland-Hodgman)
    // by the near plane and the four side planes, then projected. Only the box depends on
    // the clipping (a loose box costs time, not accuracy: the test below decides).
    Eigen::Vector3d poly[2][8];
    int count = 3;
    poly[0][0] = a;
    poly[0][1] = b;
    poly[0][2] = c;
    int cur = 0;
    for (int plane = 0; plane < 5 && count > 0; ++plane) {
      auto dist = [&](const Eigen::Vector3d& p) {  // >= 0 inside
        switch (plane) {
          case 0:
            return p.x() - x_near;
          case 1:
            return tan_u * p.x() - p.y();
          case 2:
            return tan_u * p.x() + p.y();
          case 3:
            return tan_v * p.x() - p.z();
          default:
            return tan_v * p.x() + p.z();
        }
      };
      int next = 0;
      for (int k = 0; k < count; ++k) {
        const Eigen::Vector3d& p = poly[cur][k];
        const Eigen::Vector3d& q = poly[cur][(k + 1) % count];
        const double dp = dist(p), dq = dist(q);
        if (dp >= 0.0) poly[1 - cur][next++] = p;
        if ((dp >= 0.0) != (dq >= 0.0)) poly[1 - cur][next++] = p + dp / (dp - dq) * (q - p);
      }
      count = next;
      cur = 1 - cur;
    }
    if (count == 0) continue;  // out of view
    double u_lo = std::numeric_limits<double>::infinity(), u_hi = -u_lo;
    double v_lo = u_lo, v_hi = -u_lo;
    for (int k = 0; k < count; ++k) {
      const Eigen::Vector3d& p = poly[cur][k];
      const double u = cx - f * p.y() / p.x();
      const double w = cy - f * p.z() / p.x();
      u_lo = std::min(u_lo, u);
      u_hi = std::max(u_hi, u);
      v_lo = std::min(v_lo, w);
      v_hi = std::max(v_hi, w);
    }
    // Pixel centres (col + 0.5, row + 0.5) inside the box, one more on each side for
    // rounding (the exact test below decides).
    const int col_lo = clamp_to(std::floor(u_lo - 0.5), 0, width - 1);
    const int col_hi = clamp_to(std::ceil(u_hi - 0.5), 0, width - 1);
    const int row_lo = clamp_to(std::floor(v_lo - 0.5), 0, height - 1);
    const int row_hi = clamp_to(std::ceil(v_hi - 0.5), 0, height - 1);

    // det = a.(b x c) = 6 x the volume of (camera, a, b, c); 0 when the plane holds the
    // camera, where the triangle is seen edge-on and covers no pixel centre.
    const double det = a.dot(b.cross(c));
    if (det == 0.0) continue;
    const double sign = det > 0.0 ? 1.0 : -1.0;
    const Eigen::Vector3d q[3] = {sign * b.cross(c), sign * c.cross(a), sign * a.cross(b)};
    const double inv_f_det = 1.0 / (f * std::abs(det));

    // e_k(u, v) = A0[k] - q_k.z v + B[k] u: along a row, e_k >= 0 holds on a half-line of u
    // that starts or ends at -A/B.
    double A0[3], B[3], inv_B[3];
    for (int k = 0; k < 3; ++k) {
      A0[k] = q[k].x() * f + q[k].y() * cx + q[k].z() * cy;
      B[k] = -q[k].y();
      inv_B[k] = B[k] != 0.0 ? 1.0 / B[k] : 0.0;
    }
    for (int row = row_lo; row <= row_hi; ++row) {
      const double vc = row + 0.5;
      double A[3];
      double span_lo = -std::numeric_limits<double>::infinity();
      double span_hi = std::numeric_limits<double>::infinity();
      bool empty = false;
      for (int k = 0; k < 3; ++k) {
        A[k] = A0[k] - q[k].z() * vc;
        if (B[k] > 0.0) {
          span_lo = std::max(span_lo, -A[k] * inv_B[k]);
        } else if (B[k] < 0.0) {
          span_hi = std::min(span_hi, -A[k] * inv_B[k]);
        } else if (A[k] < 0.0) {
          empty = true;
        }
      }
      if (empty || span_lo > span_hi + 1.0) continue;
      const int c0 = clamp_to(std::floor(span_lo - 0.5), col_lo, col_hi);
      const int c1 = clamp_to(std::ceil(span_hi - 0.5), col_lo, col_hi);

      RowSpan span;
      for (int k = 0; k < 3; ++k) {
        span.a[k] = static_cast<float>(A[k]);
        span.b[k] = static_cast<float>(B[k]);
      }
      span.wa = static_cast<float>((A[0] + A[1] + A[2]) * inv_f_det);
      span.wb = static_cast<float>((B[0] + B[1] + B[2]) * inv_f_det);
      fill_span(span, c0, c1, out + static_cast<std::size_t>(row) * width);
    }
  }

  to_normalised_depth(out, static_cast<std::size_t>(width) * height, w_none, min_range, max_range);
}

}  // namespace

void rasterize_depth(const TriangleMesh& mesh_W, const CameraModel& model,
                     const Eigen::Vector3d& p_WC, const Eigen::Quaterniond& q_WC, float* out) {
  rasterize(mesh_W, model, p_WC, q_WC, out);
}

}  // namespace navrl::sim

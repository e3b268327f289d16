#include "sim/depth_raster.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <tuple>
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

// Pixels are tested in blocks of kBlock columns, whole blocks only: the loop then has no
// scalar remainder, which for the short spans of most triangle rows cost more than the
// vector part. Rows are padded to a multiple of kBlock columns (the padding is discarded).
constexpr int kBlock = 16;

// One row of one triangle: where every edge function e_k(u) = a[k] + b[k] u is >= 0 at the
// pixel centre u = col + 0.5, keep the nearer of the image and the plane's inverse depth
// wa + wb u. The test is exact for any pixel, so testing whole blocks around the span
// [c0, c1] changes no pixel outside the triangle.
struct RowSpan {
  float a[3], b[3], wa, wb;
};

inline void fill_span(const RowSpan& s, int c0, int c1, float* line) {
  for (int block = c0 / kBlock; block <= c1 / kBlock; ++block) {
    float* px = line + block * kBlock;
    const int col0 = block * kBlock;
    for (int j = 0; j < kBlock; ++j) {
      const float u = static_cast<float>(col0 + j) + 0.5f;
      const float w = s.wa + s.wb * u;
      const bool inside = (s.a[0] + s.b[0] * u >= 0.0f) & (s.a[1] + s.b[1] * u >= 0.0f) &
                          (s.a[2] + s.b[2] * u >= 0.0f) & (w > px[j]);
      px[j] = inside ? w : px[j];
    }
  }
}

// Inverse depth (rows of `stride` floats) to the ray cast's output (rows of `width`): 1 where
// nothing beat w_none, 0 nearer than the min range, else z / max_range.
inline void to_normalised_depth(const float* img, int stride, int width, int height, float w_none,
                                float min_range, float max_range, float* out) {
  const float inv_max_range = 1.0f / max_range;
  for (int row = 0; row < height; ++row) {
    const float* in = img + static_cast<std::size_t>(row) * stride;
    float* line = out + static_cast<std::size_t>(row) * width;
    for (int col = 0; col < width; ++col) {
      const float w = in[col];
      const float z = 1.0f / w;
      const float d = z < min_range ? 0.0f : std::min(z * inv_max_range, 1.0f);
      line[col] = w > w_none ? d : 1.0f;
    }
  }
}

// The camera's image geometry and view volume, for draw_triangle.
struct View {
  int width, height, stride;  // stride: floats per image row (a whole number of blocks)
  double f, cx, cy;           // focal length and principal point [px]
  // Near plane of the bounding boxes only (the coverage test needs none): the part of a
  // triangle nearer than this to the camera plane is left out of its box. It would read 0
  // (nearer than the min range) and is on screen only if the surface touches the lens.
  double x_near, x_far;
  // Side planes of the view frustum through the outer pixel edges (|y| = tan_u x, |z| =
  // tan_v x), one pixel wider for the box rounding below.
  double tan_u, tan_v;
};

// True when p_W lies in `box` or within a millimetre of it (float rounding of the vertices):
// the camera may then be inside the part, and its back faces must be drawn.
inline bool near_or_inside(const Eigen::AlignedBox3f& box, const Eigen::Vector3d& p_W) {
  constexpr double kMargin = 1e-3;  // [m]
  for (int k = 0; k < 3; ++k) {
    if (p_W[k] < box.min()[k] - kMargin || p_W[k] > box.max()[k] + kMargin) return false;
  }
  return true;
}

// False when the whole box lies outside one plane of the view volume (nearer than x_near,
// beyond x_far, or outside a side plane |y| = tan_u x, |z| = tan_v x).
inline bool part_in_view(const Eigen::AlignedBox3f& box, const Eigen::Vector3d& p_WC,
                         const Eigen::Matrix3d& R_CW, const View& v) {
  int outside[6] = {0, 0, 0, 0, 0, 0};
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p_W(corner & 1 ? box.max().x() : box.min().x(),
                              corner & 2 ? box.max().y() : box.min().y(),
                              corner & 4 ? box.max().z() : box.min().z());
    const Eigen::Vector3d p = R_CW * (p_W - p_WC);
    outside[0] += p.x() <= v.x_near;
    outside[1] += p.x() >= v.x_far;
    outside[2] += v.tan_u * p.x() - p.y() < 0.0;
    outside[3] += v.tan_u * p.x() + p.y() < 0.0;
    outside[4] += v.tan_v * p.x() - p.z() < 0.0;
    outside[5] += v.tan_v * p.x() + p.z() < 0.0;
  }
  return std::none_of(outside, outside + 6, [](int n) { return n == 8; });
}

// Draws the triangle (a, b, c) (camera frame) into the inverse-depth image `img`; with
// `cull`, only if its outward face is towards the camera. Inlined into each clone of
// rasterize() so that fill_span is compiled for the clone's vectors.
__attribute__((always_inline)) inline void draw_triangle(const Eigen::Vector3d& a,
                                                         const Eigen::Vector3d& b,
                                                         const Eigen::Vector3d& c, bool cull,
                                                         const View& v, float* img) {
  // det = a.(b x c) = 6 x the volume of (camera, a, b, c): negative when the camera sees
  // the outward (counter-clockwise) face, 0 when the plane holds the camera, where the
  // triangle is seen edge-on and covers no pixel centre.
  const double det = a.dot(b.cross(c));
  if (det == 0.0 || (cull && det > 0.0)) return;
  const double x_max = std::max({a.x(), b.x(), c.x()});
  const double x_min = std::min({a.x(), b.x(), c.x()});
  if (x_max <= v.x_near || x_min >= v.x_far) return;  // behind the camera, or beyond range
  // Screen box of what lies inside the view volume: the triangle clipped (Sutherland-Hodgman)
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
          return p.x() - v.x_near;
        case 1:
          return v.tan_u * p.x() - p.y();
        case 2:
          return v.tan_u * p.x() + p.y();
        case 3:
          return v.tan_v * p.x() - p.z();
        default:
          return v.tan_v * p.x() + p.z();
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
  if (count == 0) return;  // out of view
  double u_lo = std::numeric_limits<double>::infinity(), u_hi = -u_lo;
  double v_lo = u_lo, v_hi = -u_lo;
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector3d& p = poly[cur][k];
    const double u = v.cx - v.f * p.y() / p.x();
    const double w = v.cy - v.f * p.z() / p.x();
    u_lo = std::min(u_lo, u);
    u_hi = std::max(u_hi, u);
    v_lo = std::min(v_lo, w);
    v_hi = std::max(v_hi, w);
  }
  // Pixel centres (col + 0.5, row + 0.5) inside the box, one more on each side for
  // rounding (the exact test below decides).
  const int col_lo = clamp_to(std::floor(u_lo - 0.5), 0, v.width - 1);
  const int col_hi = clamp_to(std::ceil(u_hi - 0.5), 0, v.width - 1);
  const int row_lo = clamp_to(std::floor(v_lo - 0.5), 0, v.height - 1);
  const int row_hi = clamp_to(std::ceil(v_hi - 0.5), 0, v.height - 1);

  const double sign = det > 0.0 ? 1.0 : -1.0;
  const Eigen::Vector3d q[3] = {sign * b.cross(c), sign * c.cross(a), sign * a.cross(b)};
  const double inv_f_det = 1.0 / (v.f * std::abs(det));

  // e_k(u, v) = A0[k] - q_k.z v + B[k] u: along a row, e_k >= 0 holds on a half-line of u
  // that starts or ends at -A/B.
  double A0[3], B[3], inv_B[3];
  for (int k = 0; k < 3; ++k) {
    A0[k] = q[k].x() * v.f + q[k].y() * v.cx + q[k].z() * v.cy;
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
    fill_span(span, c0, c1, img + static_cast<std::size_t>(row) * v.stride);
  }
}

NAVRL_RASTER_CLONES void rasterize(const RasterMesh& mesh_W, const CameraModel& model,
                                   const Eigen::Vector3d& p_WC, const Eigen::Quaterniond& q_WC,
                                   float* out) {
  const int width = model.width;
  const int height = model.height;
  const double f = model.focal_px();
  const float max_range = static_cast<float>(model.max_range_m);
  const float min_range = static_cast<float>(model.min_range_m);

  // The image holds inverse z-depth 1/x until the last pass; "nothing within range" is the
  // inverse max range, which a surface must beat to count.
  const float w_none = 1.0f / max_range;
  // Rendered in place when the width is a whole number of blocks (128 and 480 are).
  const int stride = (width + kBlock - 1) / kBlock * kBlock;
  thread_local std::vector<float> padded;
  float* img = out;
  if (stride != width) {
    padded.resize(static_cast<std::size_t>(stride) * height);
    img = padded.data();
  }
  std::fill(img, img + static_cast<std::size_t>(stride) * height, w_none);

  const Eigen::Matrix3d R_CW = q_WC.toRotationMatrix().transpose();
  thread_local std::vector<Eigen::Vector3d> p_C;
  p_C.resize(mesh_W.vertices.size());
  for (std::size_t i = 0; i < p_C.size(); ++i) {
    p_C[i] = R_CW * (mesh_W.vertices[i].cast<double>() - p_WC);
  }

  View view;
  view.width = width;
  view.height = height;
  view.stride = stride;
  view.f = f;
  view.cx = 0.5 * width;
  view.cy = 0.5 * height;
  view.x_near = 1e-3 * model.min_range_m;
  view.x_far = model.max_range_m;
  view.tan_u = (view.cx + 1.0) / f;
  view.tan_v = (view.cy + 1.0) / f;

  for (const RasterMesh::Part& part : mesh_W.parts) {
    if (!part_in_view(part.box, p_WC, R_CW, view)) continue;
    // Back faces of a closed part are hidden behind its front faces unless the camera may be
    // inside it.
    const bool cull = part.closed && !near_or_inside(part.box, p_WC);
    for (std::size_t t = part.first; t < part.first + part.count; ++t) {
      const Eigen::Vector3i& tri = mesh_W.triangles[t];
      draw_triangle(p_C[static_cast<std::size_t>(tri[0])], p_C[static_cast<std::size_t>(tri[1])],
                    p_C[static_cast<std::size_t>(tri[2])], cull, view, img);
    }
  }

  to_normalised_depth(img, stride, width, height, w_none, min_range, max_range, out);
}

// Union-find over welded vertex ids.
int find_root(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    int& p = parent[static_cast<std::size_t>(i)];
    p = parent[static_cast<std::size_t>(p)];
    i = p;
  }
  return i;
}

// A part is a closed outward surface when every (welded) edge belongs to exactly two of its
// triangles, which run it in opposite directions, no triangle repeats a vertex, and its
// volume (divergence theorem, about the box centre) is positive. `edges` is scratch space.
bool is_closed_outward(const RasterMesh& mesh, const RasterMesh::Part& part,
                       const std::vector<int>& weld, std::vector<std::uint64_t>& edges) {
  // Each directed edge i -> j as (min, max, direction bit); sorted, a closed surface shows
  // every (min, max) exactly twice, once in each direction.
  edges.clear();
  const Eigen::Vector3d centre = part.box.center().cast<double>();
  double six_volume = 0.0;
  for (std::size_t t = part.first; t < part.first + part.count; ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    int w[3];
    for (int k = 0; k < 3; ++k) w[k] = weld[static_cast<std::size_t>(tri[k])];
    if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0]) return false;
    for (int k = 0; k < 3; ++k) {
      const int i = w[k], j = w[(k + 1) % 3];
      const auto lo = static_cast<std::uint64_t>(std::min(i, j));
      const auto hi = static_cast<std::uint64_t>(std::max(i, j));
      edges.push_back(lo << 33 | hi << 1 | (i < j ? 0u : 1u));
    }
    auto v = [&](int k) {
      return Eigen::Vector3d(mesh.vertices[static_cast<std::size_t>(tri[k])].cast<double>() -
                             centre);
    };
    six_volume += v(0).dot(v(1).cross(v(2)));
  }
  std::sort(edges.begin(), edges.end());
  for (std::size_t k = 0; k < edges.size(); k += 2) {
    const bool pair = k + 1 < edges.size() && (edges[k] | 1u) == edges[k + 1] &&
                      (edges[k] & 1u) == 0u &&
                      (k + 2 >= edges.size() || edges[k + 2] >> 1 != edges[k] >> 1);
    if (!pair) return false;
  }
  return six_volume > 0.0;
}

}  // namespace

RasterMesh prepare_raster_mesh(const TriangleMesh& mesh_W) {
  RasterMesh out;
  out.vertices = mesh_W.vertices;
  const std::size_t nv = mesh_W.vertices.size();
  // Weld vertices by exact position (an asset may repeat a corner per face): sorted by
  // position, each run of equal positions maps to its first vertex.
  std::vector<int> weld(nv);
  {
    std::vector<int> order(nv);
    std::iota(order.begin(), order.end(), 0);
    auto key = [&](int i) {
      const Eigen::Vector3f& p = mesh_W.vertices[static_cast<std::size_t>(i)];
      return std::make_tuple(p.x(), p.y(), p.z());
    };
    std::sort(order.begin(), order.end(), [&](int i, int j) { return key(i) < key(j); });
    for (std::size_t k = 0; k < nv; ++k) {
      const bool same = k > 0 && key(order[k]) == key(order[k - 1]);
      weld[static_cast<std::size_t>(order[k])] =
          same ? weld[static_cast<std::size_t>(order[k - 1])] : order[k];
    }
  }
  // Connected parts: triangles sharing a vertex index. (Not a welded position: solids that
  // only touch, such as a chair's legs and seat, stay separate closed parts.)
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  for (const Eigen::Vector3i& tri : mesh_W.triangles) {
    const int r0 = find_root(parent, tri[0]);
    for (int k = 1; k < 3; ++k) {
      const int r = find_root(parent, tri[k]);
      if (r != r0) parent[static_cast<std::size_t>(r)] = r0;
    }
  }
  // Triangles grouped by part (a stable counting sort), parts in the order their first
  // triangle appears.
  const std::size_t nt = mesh_W.triangles.size();
  std::vector<int> part_of_root(nv, -1);
  std::vector<int> part_of(nt);
  std::vector<std::size_t> sizes;
  for (std::size_t t = 0; t < nt; ++t) {
    int& part = part_of_root[static_cast<std::size_t>(find_root(parent, mesh_W.triangles[t][0]))];
    if (part < 0) {
      part = static_cast<int>(sizes.size());
      sizes.push_back(0);
    }
    part_of[t] = part;
    ++sizes[static_cast<std::size_t>(part)];
  }
  out.parts.resize(sizes.size());
  for (std::size_t p = 0, first = 0; p < sizes.size(); first += sizes[p], ++p) {
    out.parts[p].first = first;
  }
  out.triangles.resize(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    RasterMesh::Part& part = out.parts[static_cast<std::size_t>(part_of[t])];
    const Eigen::Vector3i& tri = mesh_W.triangles[t];
    out.triangles[part.first + part.count++] = tri;
    for (int k = 0; k < 3; ++k) part.box.extend(mesh_W.vertices[static_cast<std::size_t>(tri[k])]);
  }
  std::vector<std::uint64_t> edges;
  for (RasterMesh::Part& part : out.parts) part.closed = is_closed_outward(out, part, weld, edges);
  return out;
}

void rasterize_depth(const RasterMesh& mesh_W, const CameraModel& model,
                     const Eigen::Vector3d& p_WC, const Eigen::Quaterniond& q_WC, float* out) {
  rasterize(mesh_W, model, p_WC, q_WC, out);
}

void rasterize_depth(const TriangleMesh& mesh_W, const CameraModel& model,
                     const Eigen::Vector3d& p_WC, const Eigen::Quaterniond& q_WC, float* out) {
  rasterize(prepare_raster_mesh(mesh_W), model, p_WC, q_WC, out);
}

}  // namespace navrl::sim

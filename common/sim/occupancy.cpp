#include "sim/occupancy.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace navrl::sim {
namespace {

// A triangle clipped by a horizontal slab is a convex polygon of at most 5 vertices; only its
// projection onto the ground matters for the cylinder metric.
struct SlabPolygon {
  std::array<Eigen::Vector2d, 5> xy;
  int n = 0;
};

// Sutherland-Hodgman against z >= z0 and z <= z1 (the slab is closed, so a triangle touching
// a face keeps that point).
SlabPolygon clip_to_slab(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& c, double z0, double z1) {
  std::array<Eigen::Vector3d, 5> in{a, b, c}, out{};
  int n_in = 3;
  auto clip = [&](double level, double sign) {  // keep sign * (z - level) >= 0
    int n_out = 0;
    for (int i = 0; i < n_in; ++i) {
      const Eigen::Vector3d& p = in[i];
      const Eigen::Vector3d& q = in[(i + 1) % n_in];
      const double dp = sign * (p.z() - level), dq = sign * (q.z() - level);
      if (dp >= 0) out[n_out++] = p;
      if ((dp >= 0) != (dq >= 0)) out[n_out++] = p + (q - p) * (dp / (dp - dq));
    }
    n_in = n_out;
    in = out;
  };
  clip(z0, 1.0);
  if (n_in > 0) clip(z1, -1.0);
  SlabPolygon poly;
  poly.n = n_in;
  for (int i = 0; i < n_in; ++i) poly.xy[i] = in[i].head<2>();
  return poly;
}

double cross2(const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
  return u.x() * v.y() - u.y() * v.x();
}

double segment_distance_sq(const Eigen::Vector2d& q, const Eigen::Vector2d& a,
                           const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (q - (a + t * ab)).squaredNorm();
}

// Squared distance from q to the convex polygon (0 inside). A vertical triangle projects to
// a segment (zero area): then only the edges count.
double polygon_distance_sq(const SlabPolygon& p, const Eigen::Vector2d& q) {
  if (p.n == 1) return (q - p.xy[0]).squaredNorm();
  double area2 = 0;
  for (int i = 0; i < p.n; ++i) area2 += cross2(p.xy[i], p.xy[(i + 1) % p.n]);
  if (std::abs(area2) > 1e-14) {
    const double orient = area2 > 0 ? 1.0 : -1.0;
    bool inside = true;
    for (int i = 0; i < p.n && inside; ++i) {
      inside = orient * cross2(p.xy[(i + 1) % p.n] - p.xy[i], q - p.xy[i]) >= 0;
    }
    if (inside) return 0.0;
  }
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < p.n; ++i) {
    best = std::min(best, segment_distance_sq(q, p.xy[i], p.xy[(i + 1) % p.n]));
  }
  return best;
}

Eigen::Vector3d vertex(const TriangleMesh& m, int i) {
  return m.vertices[static_cast<std::size_t>(i)].cast<double>();
}

}  // namespace

OccupancyGrid::OccupancyGrid(const WorldLayout& layout, const TriangleMesh& obstacles_W,
                             const CollisionBody& body, double res_m)
    : res_m_(res_m) {
  if (!(res_m > 0) || !std::isfinite(res_m)) {
    throw std::invalid_argument("OccupancyGrid: resolution must be > 0, got " +
                                std::to_string(res_m));
  }
  origin_W_ = Eigen::Vector3d(-0.5 * layout.size_x_m, -0.5 * layout.size_y_m, 0.0);
  // A cell whose far side pokes out of the enclosure is blocked by the wall rule anyway.
  nx_ = std::max(1, static_cast<int>(std::ceil(layout.size_x_m / res_m - 1e-9)));
  ny_ = std::max(1, static_cast<int>(std::ceil(layout.size_y_m / res_m - 1e-9)));
  // One layer more than the height needs: its centres lie above the height bound, so it is
  // all blocked, like the outermost columns (within res/2 of a wall) and the bottom layer
  // (within res/2 of the ground). A free cell therefore never has a neighbour outside the
  // grid, which the search relies on.
  nz_ = std::max(1, static_cast<int>(std::ceil(layout.height_m / res_m - 1e-9))) + 1;
  blocked_.assign(static_cast<std::size_t>(nx_) * ny_ * nz_, 0);
  // The conservative inflation of the header comment.
  const double inflate_h_m = body.horizontal_circumradius_m() + res_m / std::sqrt(2.0);
  const double inflate_z_m = 0.5 * body.height_m + 0.5 * res_m;
  block_walls(layout, inflate_h_m, inflate_z_m);
  for (const Eigen::Vector3i& t : obstacles_W.triangles) {
    block_triangle(vertex(obstacles_W, t[0]), vertex(obstacles_W, t[1]), vertex(obstacles_W, t[2]),
                   inflate_h_m, inflate_z_m);
  }
}

Eigen::Vector3i OccupancyGrid::cell(int index) const {
  return Eigen::Vector3i(index % nx_, (index / nx_) % ny_, index / (nx_ * ny_));
}

Eigen::Vector3d OccupancyGrid::centre(int index) const {
  return origin_W_ + (cell(index).cast<double>().array() + 0.5).matrix() * res_m_;
}

std::optional<int> OccupancyGrid::cell_of(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d u = (p - origin_W_) / res_m_;
  if (!u.allFinite()) return std::nullopt;
  const int ix = static_cast<int>(std::floor(u.x()));
  const int iy = static_cast<int>(std::floor(u.y()));
  const int iz = static_cast<int>(std::floor(u.z()));
  if (ix < 0 || iy < 0 || iz < 0 || ix >= nx_ || iy >= ny_ || iz >= nz_) return std::nullopt;
  return index(ix, iy, iz);
}

std::size_t OccupancyGrid::blocked_count() const {
  return static_cast<std::size_t>(std::count(blocked_.begin(), blocked_.end(), 1));
}

void OccupancyGrid::block_walls(const WorldLayout& layout, double inflate_h_m, double inflate_z_m) {
  const double hx = 0.5 * layout.size_x_m, hy = 0.5 * layout.size_y_m;
  for (int iz = 0; iz < nz_; ++iz) {
    const double z = origin_W_.z() + (iz + 0.5) * res_m_;
    // Ground below the body, or the centre above the height bound (out of bounds).
    const bool layer_blocked = z < inflate_z_m || z > layout.height_m;
    for (int iy = 0; iy < ny_; ++iy) {
      const double y = origin_W_.y() + (iy + 0.5) * res_m_;
      const bool row_blocked = layer_blocked || hy - std::abs(y) < inflate_h_m;
      for (int ix = 0; ix < nx_; ++ix) {
        const double x = origin_W_.x() + (ix + 0.5) * res_m_;
        if (row_blocked || hx - std::abs(x) < inflate_h_m) blocked_[index(ix, iy, iz)] = 1;
      }
    }
  }
}

void OccupancyGrid::block_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                   const Eigen::Vector3d& c, double inflate_h_m,
                                   double inflate_z_m) {
  const double zmin = std::min({a.z(), b.z(), c.z()}), zmax = std::max({a.z(), b.z(), c.z()});
  // Layers whose slab [z_k - inflate_z, z_k + inflate_z] meets the triangle's z range.
  auto first = [&](double lo, double origin) {
    return static_cast<int>(std::ceil((lo - origin) / res_m_ - 0.5));
  };
  auto last = [&](double hi, double origin) {
    return static_cast<int>(std::floor((hi - origin) / res_m_ - 0.5));
  };
  const int iz0 = std::max(0, first(zmin - inflate_z_m, origin_W_.z()));
  const int iz1 = std::min(nz_ - 1, last(zmax + inflate_z_m, origin_W_.z()));
  const double r2 = inflate_h_m * inflate_h_m;
  for (int iz = iz0; iz <= iz1; ++iz) {
    const double zc = origin_W_.z() + (iz + 0.5) * res_m_;
    const SlabPolygon poly = clip_to_slab(a, b, c, zc - inflate_z_m, zc + inflate_z_m);
    if (poly.n == 0) continue;
    Eigen::Vector2d lo = poly.xy[0], hi = poly.xy[0];
    for (int i = 1; i < poly.n; ++i) {
      lo = lo.cwiseMin(poly.xy[i]);
      hi = hi.cwiseMax(poly.xy[i]);
    }
    const int ix0 = std::max(0, first(lo.x() - inflate_h_m, origin_W_.x()));
    const int ix1 = std::min(nx_ - 1, last(hi.x() + inflate_h_m, origin_W_.x()));
    const int iy0 = std::max(0, first(lo.y() - inflate_h_m, origin_W_.y()));
    const int iy1 = std::min(ny_ - 1, last(hi.y() + inflate_h_m, origin_W_.y()));
    for (int iy = iy0; iy <= iy1; ++iy) {
      const double yc = origin_W_.y() + (iy + 0.5) * res_m_;
      std::uint8_t* row = &blocked_[static_cast<std::size_t>(index(0, iy, iz))];
      for (int ix = ix0; ix <= ix1; ++ix) {
        if (row[ix]) continue;
        const Eigen::Vector2d q(origin_W_.x() + (ix + 0.5) * res_m_, yc);
        if (polygon_distance_sq(poly, q) <= r2) row[ix] = 1;
      }
    }
  }
}

bool OccupancyGrid::segment_free(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  const std::optional<int> start = cell_of(a), end = cell_of(b);
  if (!start || !end) return false;
  Eigen::Vector3i c = cell(*start);
  const Eigen::Vector3i goal = cell(*end);
  const Eigen::Vector3d d = b - a;
  Eigen::Vector3i step;
  Eigen::Vector3d t_max, t_delta;  // in units of the segment parameter t in [0, 1]
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    step[k] = d[k] > 0 ? 1 : (d[k] < 0 ? -1 : 0);
    if (step[k] == 0) {
      t_max[k] = t_delta[k] = kInf;
      continue;
    }
    const double boundary = origin_W_[k] + (c[k] + (step[k] > 0 ? 1 : 0)) * res_m_;
    t_max[k] = (boundary - a[k]) / d[k];
    t_delta[k] = res_m_ / std::abs(d[k]);
  }
  const int n = nx_;
  const Eigen::Vector3i dims(nx_, ny_, nz_);
  while (true) {
    if (blocked_[static_cast<std::size_t>((c.z() * ny_ + c.y()) * n + c.x())]) return false;
    if (c == goal) return true;
    int k = 0;
    if (t_max[1] < t_max[k]) k = 1;
    if (t_max[2] < t_max[k]) k = 2;
    if (t_max[k] > 1.0) return true;  // rounding: b lies in the current cell
    c[k] += step[k];
    if (c[k] < 0 || c[k] >= dims[k]) return false;
    t_max[k] += t_delta[k];
  }
}

bool column_path_exists(const WorldLayout& layout, const TriangleMesh& obstacles_W,
                        const CollisionBody& body, double res_m) {
  if (!(res_m > 0)) throw std::invalid_argument("column_path_exists: resolution must be > 0");
  const double h = 0.5 * body.height_m;
  for (const Eigen::Vector3d& p : {layout.p_WB_spawn, layout.p_WG}) {
    if (p.z() < h || p.z() > layout.height_m) return false;
  }
  const double x0 = -0.5 * layout.size_x_m, y0 = -0.5 * layout.size_y_m;
  const int nx = std::max(1, static_cast<int>(std::ceil(layout.size_x_m / res_m - 1e-9)));
  const int ny = std::max(1, static_cast<int>(std::ceil(layout.size_y_m / res_m - 1e-9)));
  const double inflate = body.horizontal_circumradius_m() + res_m / std::sqrt(2.0);
  const double r2 = inflate * inflate;
  std::vector<std::uint8_t> blocked(static_cast<std::size_t>(nx) * ny, 0);
  for (int iy = 0; iy < ny; ++iy) {
    const double y = y0 + (iy + 0.5) * res_m;
    for (int ix = 0; ix < nx; ++ix) {
      const double x = x0 + (ix + 0.5) * res_m;
      if (-x0 - std::abs(x) < inflate || -y0 - std::abs(y) < inflate) blocked[iy * nx + ix] = 1;
    }
  }
  for (const Eigen::Vector3i& t : obstacles_W.triangles) {
    SlabPolygon poly;
    poly.n = 3;
    for (int k = 0; k < 3; ++k) poly.xy[k] = vertex(obstacles_W, t[k]).head<2>();
    const Eigen::Vector2d lo = poly.xy[0].cwiseMin(poly.xy[1]).cwiseMin(poly.xy[2]);
    const Eigen::Vector2d hi = poly.xy[0].cwiseMax(poly.xy[1]).cwiseMax(poly.xy[2]);
    const int ix0 = std::max(0, static_cast<int>(std::ceil((lo.x() - inflate - x0) / res_m - 0.5)));
    const int ix1 =
        std::min(nx - 1, static_cast<int>(std::floor((hi.x() + inflate - x0) / res_m - 0.5)));
    const int iy0 = std::max(0, static_cast<int>(std::ceil((lo.y() - inflate - y0) / res_m - 0.5)));
    const int iy1 =
        std::min(ny - 1, static_cast<int>(std::floor((hi.y() + inflate - y0) / res_m - 0.5)));
    for (int iy = iy0; iy <= iy1; ++iy) {
      for (int ix = ix0; ix <= ix1; ++ix) {
        std::uint8_t& cell = blocked[static_cast<std::size_t>(iy) * nx + ix];
        if (!cell &&
            polygon_distance_sq(poly, {x0 + (ix + 0.5) * res_m, y0 + (iy + 0.5) * res_m}) <= r2) {
          cell = 1;
        }
      }
    }
  }
  auto column = [&](const Eigen::Vector3d& p) {
    const int ix = static_cast<int>(std::floor((p.x() - x0) / res_m));
    const int iy = static_cast<int>(std::floor((p.y() - y0) / res_m));
    return (ix < 0 || iy < 0 || ix >= nx || iy >= ny) ? -1 : iy * nx + ix;
  };
  // The spawn lies in its column's square, within res/sqrt(2) of the centre line: the
  // inflation covers the step from it onto the path (and likewise for the goal).
  const int start = column(layout.p_WB_spawn), goal = column(layout.p_WG);
  if (start < 0 || goal < 0 || blocked[start] || blocked[goal]) return false;
  // Breadth-first over the 8-neighbourhood; the outermost columns are all blocked by the
  // walls, so neighbours of a free column stay inside the grid.
  std::vector<int> queue{start};
  blocked[start] = 2;  // 2: reached
  const int offsets[8] = {1, -1, nx, -nx, nx + 1, nx - 1, -nx + 1, -nx - 1};
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const int c = queue[head];
    if (c == goal) return true;
    for (int o : offsets) {
      if (blocked[static_cast<std::size_t>(c + o)] == 0) {
        blocked[static_cast<std::size_t>(c + o)] = 2;
        queue.push_back(c + o);
      }
    }
  }
  return false;
}

TriangleMesh crop(const TriangleMesh& mesh_W, const Eigen::AlignedBox3d& box) {
  TriangleMesh out;
  for (const Eigen::Vector3i& t : mesh_W.triangles) {
    const Eigen::Vector3d a = vertex(mesh_W, t[0]), b = vertex(mesh_W, t[1]),
                          c = vertex(mesh_W, t[2]);
    const Eigen::AlignedBox3d tb(a.cwiseMin(b).cwiseMin(c), a.cwiseMax(b).cwiseMax(c));
    if (!tb.intersects(box)) continue;
    const int base = static_cast<int>(out.vertices.size());
    for (int k = 0; k < 3; ++k)
      out.vertices.push_back(mesh_W.vertices[static_cast<std::size_t>(t[k])]);
    out.triangles.emplace_back(base, base + 1, base + 2);
  }
  return out;
}

bool cylinder_touches(const TriangleMesh& mesh_W, const Eigen::Vector3d& p, double radius_m,
                      double half_height_m) {
  const double r2 = radius_m * radius_m;
  const Eigen::Vector3d lo = p - Eigen::Vector3d(radius_m, radius_m, half_height_m);
  const Eigen::Vector3d hi = p + Eigen::Vector3d(radius_m, radius_m, half_height_m);
  for (const Eigen::Vector3i& t : mesh_W.triangles) {
    const Eigen::Vector3d a = vertex(mesh_W, t[0]), b = vertex(mesh_W, t[1]),
                          c = vertex(mesh_W, t[2]);
    if ((a.cwiseMax(b).cwiseMax(c).array() < lo.array()).any() ||
        (a.cwiseMin(b).cwiseMin(c).array() > hi.array()).any()) {
      continue;
    }
    const SlabPolygon poly = clip_to_slab(a, b, c, lo.z(), hi.z());
    if (poly.n > 0 && polygon_distance_sq(poly, p.head<2>()) <= r2) return true;
  }
  return false;
}

bool inside_solid(const TriangleMesh& mesh_W, const Eigen::Vector3d& p) {
  // A tiny irrational nudge keeps the ray off shared edges and vertices, where a crossing
  // would count twice or not at all.
  const Eigen::Vector2d q = p.head<2>() + Eigen::Vector2d(1.41421356e-7, 1.73205081e-7);
  int winding = 0;
  for (const Eigen::Vector3i& t : mesh_W.triangles) {
    const Eigen::Vector3d a = vertex(mesh_W, t[0]), b = vertex(mesh_W, t[1]),
                          c = vertex(mesh_W, t[2]);
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.z() == 0) continue;  // vertical: the ray grazes it
    // Barycentric coordinates of q in the projected triangle.
    const Eigen::Vector2d a2 = a.head<2>(), b2 = b.head<2>(), c2 = c.head<2>();
    const double area = cross2(b2 - a2, c2 - a2);
    const double u = cross2(b2 - q, c2 - q) / area;
    const double v = cross2(c2 - q, a2 - q) / area;
    const double w = 1.0 - u - v;
    if (u < 0 || v < 0 || w < 0) continue;
    if (u * a.z() + v * b.z() + w * c.z() <= p.z()) continue;  // below p: not on the ray
    // Going up through a face whose normal points up leaves a solid; down, enters one.
    winding += n.z() > 0 ? 1 : -1;
  }
  return winding > 0;
}

}  // namespace navrl::sim

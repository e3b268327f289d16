#pragma once
// Where the drone's centre may be: a 3-D occupancy grid over the enclosure built from the
// same obstacle triangles ODE collides with and Embree renders (sim/scene.h), for the
// solvability search (sim/solvability.h).
//
// The body is replaced by the vertical cylinder that contains its box at any yaw (radius
// r = CollisionBody::horizontal_circumradius_m, half-height h = height / 2; tilt is ignored,
// the controller keeps it below 0.6 rad and flights near obstacles are slow). A cell is
// blocked when some obstacle surface point o is near its centre c in the cylinder metric:
//     |c_xy - o_xy| <= r + res / sqrt(2)   and   |c_z - o_z| <= h + res / 2,
// or when the walls (|x| <= X/2, |y| <= Y/2), the ground (z >= 0) or the height bound are
// nearer than that (so every cell on the grid's boundary is blocked). The extra res/sqrt(2)
// horizontally and res/2 vertically make the grid conservative: every point of a segment between
// two free cell centres that are neighbours (26-neighbourhood), or that a line of sight joins
// through free cells, lies within (res/sqrt(2), res/2) of a free centre, so the cylinder around it
// touches nothing. A path of free cells is therefore a proof that the body can fly from one end to
// the other at any yaw. Obstacles are closed solids; the surface test is enough once the path
// starts outside them (inside_solid).

#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <vector>

#include "sim/collision_body.h"
#include "sim/layout.h"
#include "sim/mesh.h"

namespace navrl::sim {

class OccupancyGrid {
 public:
  // Cells of res_m (> 0) over x in [-X/2, X/2], y in [-Y/2, Y/2], z in [0, height];
  // obstacles_W: the layout's obstacle mesh in W (build_obstacle_mesh), walls and ground come
  // from the layout's bounds. Throws std::invalid_argument for res_m <= 0.
  OccupancyGrid(const WorldLayout& layout, const TriangleMesh& obstacles_W,
                const CollisionBody& body, double res_m);

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int nz() const { return nz_; }
  double resolution_m() const { return res_m_; }
  std::size_t size() const { return blocked_.size(); }
  int index(int ix, int iy, int iz) const { return (iz * ny_ + iy) * nx_ + ix; }
  Eigen::Vector3i cell(int index) const;
  Eigen::Vector3d centre(int index) const;
  // The cell containing p, or nullopt outside the grid.
  std::optional<int> cell_of(const Eigen::Vector3d& p) const;
  bool blocked(int index) const { return blocked_[static_cast<std::size_t>(index)] != 0; }
  std::size_t blocked_count() const;

  // True if every cell the segment a-b passes through is free (3-D DDA, Amanatides & Woo):
  // then the body can fly the segment (see the header comment).
  bool segment_free(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;

 private:
  void block_walls(const WorldLayout& layout, double inflate_h_m, double inflate_z_m);
  void block_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                      double inflate_h_m, double inflate_z_m);

  int nx_ = 0, ny_ = 0, nz_ = 0;
  double res_m_ = 0.1;
  Eigen::Vector3d origin_W_ = Eigen::Vector3d::Zero();  // min corner of cell (0, 0, 0)
  std::vector<std::uint8_t> blocked_;                   // [nz][ny][nx]
};

// The cheap 2-D sibling of OccupancyGrid, for checking every generated world at reset: true
// if an 8-connected path of free columns joins the spawn's column to the goal's, where a
// column (a res_m square, all heights) is free when no obstacle point at any height and no
// wall lies within r + res/sqrt(2) of its centre line. Along such a path the body can fly at
// any altitude, e.g. the straight blend of spawn and goal heights, so true is a proof (given
// spawn and goal heights inside [h, height]); false proves nothing: the way may lead over or
// under something, or through an opening (check in 3-D then).
bool column_path_exists(const WorldLayout& layout, const TriangleMesh& obstacles_W,
                        const CollisionBody& body, double res_m);

// The triangles of mesh_W whose bounding boxes meet `box` (a cheap cull before many exact
// queries in one region).
TriangleMesh crop(const TriangleMesh& mesh_W, const Eigen::AlignedBox3d& box);

// Exact (grid-free) queries against a triangle mesh in W.
//
// True if some point of the mesh lies within the vertical cylinder of `radius_m` and
// `half_height_m` centred at p.
bool cylinder_touches(const TriangleMesh& mesh_W, const Eigen::Vector3d& p, double radius_m,
                      double half_height_m);
// True if p lies inside the union of the mesh's closed, outward-oriented parts (signed count
// of the crossings of a vertical ray from p upwards, which handles overlapping parts).
bool inside_solid(const TriangleMesh& mesh_W, const Eigen::Vector3d& p);

}  // namespace navrl::sim

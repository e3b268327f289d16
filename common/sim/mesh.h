#pragma once
// Triangle meshes of obstacles: the six procedural assets of thesis figure 6.2 and meshes
// from OBJ files. One mesh serves rendering (Embree) and collision (ODE trimesh).

#include <cstdint>
#include <string>
#include <vector>

#include "sim/frames.h"

namespace navrl::sim {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;   // [m], in the mesh's own frame
  std::vector<Eigen::Vector3i> triangles;  // indices into vertices, counter-clockwise seen
                                           // from outside (outward normals)
  void append(const TriangleMesh& other);
  // The mesh transformed by p' = R p + t (used to place an obstacle into W).
  TriangleMesh transformed(const Eigen::Matrix3f& R, const Eigen::Vector3f& t) const;
  Eigen::AlignedBox3f bounds() const;
};

enum class AssetType : std::uint8_t { kFence, kPineTree, kUArch, kChair, kStone, kPyramid, kMesh };

// "fence", "pine_tree", "u_arch", "chair", "stone", "pyramid", "mesh"; and back (throws
// std::invalid_argument naming the allowed names).
const char* asset_name(AssetType type);
AssetType asset_from_name(const std::string& name);

// The procedural asset in frame O (footprint centred at the origin, base on z = 0, z up),
// at nominal size times `scale` per axis. Nominal sizes are documented in mesh.cpp.
TriangleMesh make_asset_mesh(AssetType type,
                             const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

// Reads the vertices and faces of a Wavefront OBJ file (polygons are fan-triangulated).
// Throws std::runtime_error naming the file and line on malformed input.
TriangleMesh load_obj(const std::string& path);

// Axis-aligned box [min, max] as 12 triangles (walls, tests).
TriangleMesh make_box(const Eigen::Vector3f& min, const Eigen::Vector3f& max);
// Closed vertical cylinder / cone approximations (`segments` around).
TriangleMesh make_cylinder(float radius_m, float z0_m, float z1_m, int segments);
TriangleMesh make_cone(float radius_m, float z0_m, float z1_m, int segments);

// The point of triangle (a, b, c) nearest to p (Ericson, Real-Time Collision Detection
// §5.1.5: by the Voronoi region of p).
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c);
// The point of the mesh's surface nearest to p, over every triangle; p's distance to it is
// +infinity (and the point p) for a mesh without triangles.
struct ClosestPoint {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  double distance_m = 0;
};
ClosestPoint closest_point_on_mesh(const TriangleMesh& mesh, const Eigen::Vector3d& p);

}  // namespace navrl::sim

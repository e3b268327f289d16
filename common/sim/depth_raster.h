#pragma once
// Depth by rasterisation: the image of sim/depth_camera.h's ray cast (pinhole CameraModel,
// z-depth along x_C normalised by the max range, 1.0 = no return, 0.0 = nearer than the min
// range), computed triangle by triangle instead of ray by ray.
//
// A pixel sees a triangle (a, b, c) (camera-frame vertices) exactly when its centre ray r
// is a non-negative combination of a, b and c: the three edge functions r.(b x c),
// r.(c x a), r.(a x b) all carry the sign of det = a.(b x c). With r = (f, W/2 - u, H/2 - v)
// each edge function is affine in the pixel coordinates (u, v), and so is the inverse depth
// 1/x = (sum of the edge functions) / (f det). That is the ray-triangle test the ray cast
// makes, evaluated per row over a span instead of per ray through a BVH: no near-plane
// clipping (a triangle behind the camera fails the test), watertight along shared edges
// (both triangles pass an edge function of 0).
//
// Both faces are drawn, except where skipping the back faces cannot change the image: a
// RasterMesh splits the mesh into its connected parts (vertices welded by position), and a
// part whose every edge is shared by exactly two triangles running it in opposite
// directions, with a positive volume, is a closed surface with outward normals (every
// built-in asset and wall is). Seen from outside its bounding box, any ray that reaches one
// of its back faces has entered through a nearer front face, so its back faces are skipped;
// with the camera inside the box, all faces are drawn. (Assumed: closed parts do not
// intersect themselves.) It agrees with the ray cast
// pixel by pixel up to float rounding (tests/common/sim/depth_camera_test.cpp, and the
// `render` table of `navrl bench sim`), and needs no acceleration structure, so a world
// reset costs no BVH build.

#include <cstddef>
#include <vector>

#include "sim/mesh.h"
#include "sim/task.h"

namespace navrl::sim {

// A mesh prepared for rasterisation (once per world): its triangles grouped by connected
// part, each part with its bounding box and whether its back faces may be skipped.
struct RasterMesh {
  struct Part {
    std::size_t first = 0, count = 0;  // triangles[first, first + count)
    Eigen::AlignedBox3f box;
    bool closed = false;  // a closed, outward-oriented surface
  };
  std::vector<Eigen::Vector3f> vertices;   // as in the TriangleMesh
  std::vector<Eigen::Vector3i> triangles;  // the TriangleMesh's, reordered by part
  std::vector<Part> parts;
};

RasterMesh prepare_raster_mesh(const TriangleMesh& mesh_W);

// Renders `mesh_W` (vertices in W) from the camera pose (p_WC, q_WC) into
// out[height * width], row-major, row 0 at the top.
void rasterize_depth(const RasterMesh& mesh_W, const CameraModel& model,
                     const Eigen::Vector3d& p_WC, const Eigen::Quaterniond& q_WC, float* out);
// The same for a mesh prepared on the call (one-off images, tests).
void rasterize_depth(const TriangleMesh& mesh_W, const CameraModel& model,
                     const Eigen::Vector3d& p_WC, const Eigen::Quaterniond& q_WC, float* out);

}  // namespace navrl::sim

#pragma once
// Forward depth camera (DESIGN.md §3-§4): pinhole model of sim/task.h's CameraModel,
// mounted on the body by T_BC, output z-depth along x_C normalised by the max range:
// 1.0 = no return within range, 0.0 = nearer than the min range. Images are row-major
// height x width floats, row 0 at the top.
//
// Two renderers make the same image: the rasteriser of sim/depth_raster.h (the default:
// ~10x faster at 480x270, no BVH build per world) and the reference, one Embree ray per
// pixel. They agree pixel by pixel but for ties on silhouette edges (~1e-7 of the pixels;
// tests/common/sim/depth_camera_test.cpp, `navrl bench sim`).
//
// EmbreeDevice is shared by a process (Embree is thread-safe); a DepthScene holds one
// world's static mesh (and builds its Embree BVH the first time a ray cast needs it); a
// DepthCamera holds the camera model and the precomputed ray directions.

#include <memory>
#include <mutex>
#include <vector>

#include "sim/depth_raster.h"
#include "sim/mesh.h"
#include "sim/task.h"

namespace navrl::sim {

class EmbreeDevice {
 public:
  EmbreeDevice();
  ~EmbreeDevice();
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;
  void* handle() const { return device_; }  // RTCDevice
  // Widest ray packet this Embree build supports natively (16, 8, 4 or 1).
  int packet_width() const { return packet_width_; }

 private:
  void* device_;
  int packet_width_ = 1;
};

class DepthScene {
 public:
  explicit DepthScene(const EmbreeDevice& device);
  ~DepthScene();
  DepthScene(const DepthScene&) = delete;
  DepthScene& operator=(const DepthScene&) = delete;
  // Replaces the geometry with `mesh_W`.
  void set_mesh(const TriangleMesh& mesh_W);
  const TriangleMesh& mesh() const { return mesh_; }
  // The mesh prepared for the rasteriser (parts, boxes, which back faces may be skipped).
  const RasterMesh& raster_mesh() const { return raster_; }
  // The committed RTCScene of the mesh, built on the first call after set_mesh (throws
  // std::runtime_error if Embree fails to build it).
  void* handle() const;

 private:
  const EmbreeDevice& device_;
  TriangleMesh mesh_;
  RasterMesh raster_;
  mutable std::mutex build_mutex_;
  mutable void* scene_ = nullptr;  // RTCScene of mesh_, or nullptr until handle() builds it
};

enum class DepthRenderer { kRaster, kRayCast };

// Pose of the camera frame C in the body frame B.
struct CameraMount {
  Eigen::Vector3d p_BC = Eigen::Vector3d(0.10, 0.0, 0.03);  // [m]
  double pitch_rad = 0.0;                                   // positive tilts the optical axis down
  Eigen::Quaterniond q_BC() const;
};

class DepthCamera {
 public:
  DepthCamera(const EmbreeDevice& device, const CameraModel& model, const CameraMount& mount,
              DepthRenderer renderer = DepthRenderer::kRaster);
  const CameraModel& model() const { return model_; }
  DepthRenderer renderer() const { return renderer_; }
  const CameraMount& mount() const { return mount_; }
  // Renders from body pose (p_WB, q_WB) into out[height * width].
  void render(const DepthScene& scene, const Eigen::Vector3d& p_WB, const Eigen::Quaterniond& q_WB,
              float* out) const;
  // Renders from a camera pose given directly in W.
  void render_from(const DepthScene& scene, const Eigen::Vector3d& p_WC,
                   const Eigen::Quaterniond& q_WC, float* out) const;

 private:
  const EmbreeDevice& device_;
  CameraModel model_;
  CameraMount mount_;
  DepthRenderer renderer_;
  std::vector<Eigen::Vector3f> rays_C_;  // unit directions, row-major (the ray cast's)
  void ray_cast(const DepthScene& scene, const Eigen::Vector3d& p_WC,
                const Eigen::Quaterniond& q_WC, float* out) const;
};

}  // namespace navrl::sim

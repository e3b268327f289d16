#pragma once
// Forward depth camera rendered with Embree (DESIGN.md §3-§4): pinhole model of
// sim/task.h's CameraModel, mounted on the body by T_BC, output z-depth along x_C
// normalised by the max range: 1.0 = no return within range, 0.0 = nearer than the min
// range. Images are row-major height x width floats, row 0 at the top.
//
// EmbreeDevice is shared by a process (Embree is thread-safe); a DepthScene holds one
// world's static mesh; a DepthCamera holds the precomputed ray directions.

#include <memory>
#include <vector>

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
  // Replaces the geometry with `mesh_W` and commits the scene.
  void set_mesh(const TriangleMesh& mesh_W);
  void* handle() const { return scene_; }  // RTCScene

 private:
  const EmbreeDevice& device_;
  void* scene_ = nullptr;
};

// Pose of the camera frame C in the body frame B.
struct CameraMount {
  Eigen::Vector3d p_BC = Eigen::Vector3d(0.10, 0.0, 0.03);  // [m]
  double pitch_rad = 0.0;                                   // positive tilts the optical axis down
  Eigen::Quaterniond q_BC() const;
};

class DepthCamera {
 public:
  DepthCamera(const EmbreeDevice& device, const CameraModel& model, const CameraMount& mount);
  const CameraModel& model() const { return model_; }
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
  std::vector<Eigen::Vector3f> rays_C_;  // unit directions, row-major
};

}  // namespace navrl::sim

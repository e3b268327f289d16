#include "sim/depth_camera.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "sim/depth_raster.h"

namespace navrl::sim {
namespace {

void error_callback(void*, RTCError code, const char* text) {
  // Called from inside Embree's C API, so no exception may cross it: report and go on.
  std::fprintf(stderr, "navrl: Embree error %d: %s\n", static_cast<int>(code), text ? text : "");
}

RTCDevice dev(const EmbreeDevice& d) { return static_cast<RTCDevice>(d.handle()); }

}  // namespace

EmbreeDevice::EmbreeDevice() {
  // One thread per process: actors are pinned to one core each (DESIGN.md §1).
  RTCDevice d = rtcNewDevice("threads=1,set_affinity=0");
  if (!d) throw std::runtime_error("Embree: cannot create a device (rtcNewDevice failed)");
  rtcSetDeviceErrorFunction(d, error_callback, nullptr);
  device_ = d;
  if (rtcGetDeviceProperty(d, RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED)) packet_width_ = 8;
}

EmbreeDevice::~EmbreeDevice() { rtcReleaseDevice(static_cast<RTCDevice>(device_)); }

DepthScene::DepthScene(const EmbreeDevice& device) : device_(device) {}

DepthScene::~DepthScene() {
  if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
}

void DepthScene::set_mesh(const TriangleMesh& mesh_W) {
  const std::lock_guard<std::mutex> lock(build_mutex_);
  mesh_ = mesh_W;
  raster_ = prepare_raster_mesh(mesh_W);
  if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
  scene_ = nullptr;
}

void* DepthScene::handle() const {
  const std::lock_guard<std::mutex> lock(build_mutex_);
  if (scene_) return scene_;
  RTCScene scene = rtcNewScene(dev(device_));
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);  // static per episode: trace fast
  if (!mesh_.triangles.empty()) {
    RTCGeometry geom = rtcNewGeometry(dev(device_), RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree may read 16 bytes at the last vertex: allocate one float3 extra.
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                          RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                          mesh_.vertices.size() + 1));
    for (std::size_t i = 0; i < mesh_.vertices.size(); ++i) {
      v[3 * i + 0] = mesh_.vertices[i].x();
      v[3 * i + 1] = mesh_.vertices[i].y();
      v[3 * i + 2] = mesh_.vertices[i].z();
    }
    auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0,
                                                             RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                             mesh_.triangles.size()));
    for (std::size_t i = 0; i < mesh_.triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k) t[3 * i + k] = static_cast<unsigned>(mesh_.triangles[i][k]);
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(scene);
  // Errors only reach the callback (which may not throw); a failed build would render an
  // empty world, so check and fail here instead.
  if (const RTCError e = rtcGetDeviceError(dev(device_)); e != RTC_ERROR_NONE) {
    rtcReleaseScene(scene);
    throw std::runtime_error("Embree: building the depth scene failed (error " +
                             std::to_string(static_cast<int>(e)) + ")");
  }
  scene_ = scene;
  return scene_;
}

Eigen::Quaterniond CameraMount::q_BC() const {
  // Pitch down = rotation about +y_B by +pitch (x forward tilts toward -z).
  return Eigen::Quaterniond(Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()));
}

DepthCamera::DepthCamera(const EmbreeDevice& device, const CameraModel& model,
                         const CameraMount& mount, DepthRenderer renderer)
    : device_(device), model_(model), mount_(mount), renderer_(renderer) {
  rays_C_.resize(static_cast<std::size_t>(model.width) * model.height);
  for (int r = 0; r < model.height; ++r) {
    for (int c = 0; c < model.width; ++c) {
      rays_C_[static_cast<std::size_t>(r) * model.width + c] = model.ray_C(r, c).cast<float>();
    }
  }
}

void DepthCamera::render(const DepthScene& scene, const Eigen::Vector3d& p_WB,
                         const Eigen::Quaterniond& q_WB, float* out) const {
  const Eigen::Quaterniond q_WC = q_WB * mount_.q_BC();
  render_from(scene, p_WB + q_WB * mount_.p_BC, q_WC, out);
}

void DepthCamera::render_from(const DepthScene& scene, const Eigen::Vector3d& p_WC,
                              const Eigen::Quaterniond& q_WC, float* out) const {
  if (renderer_ == DepthRenderer::kRaster) {
    rasterize_depth(scene.raster_mesh(), model_, p_WC, q_WC, out);
  } else {
    ray_cast(scene, p_WC, q_WC, out);
  }
}

void DepthCamera::ray_cast(const DepthScene& scene, const Eigen::Vector3d& p_WC,
                           const Eigen::Quaterniond& q_WC, float* out) const {
  auto* rtc_scene = static_cast<RTCScene>(scene.handle());
  const Eigen::Matrix3f R = q_WC.toRotationMatrix().cast<float>();
  const Eigen::Vector3f o = p_WC.cast<float>();
  const float max_range = static_cast<float>(model_.max_range_m);
  const float min_range = static_cast<float>(model_.min_range_m);
  const std::size_t n = rays_C_.size();
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // neighbouring pixels: coherent rays

  // z-depth = t * ray_C.x (t along the unit ray); a hit beyond max range counts as none, so
  // the ray stops at the max-range plane: tfar = max_range / ray_C.x.
  auto depth_of = [&](std::size_t i, float t_hit) {
    if (!(t_hit < std::numeric_limits<float>::infinity())) return 1.0f;
    const float z = t_hit * rays_C_[i].x();
    if (z < min_range) return 0.0f;
    return std::min(z / max_range, 1.0f);
  };

  std::size_t i = 0;
  if (device_.packet_width() >= 8) {
    alignas(32) int valid[8];
    alignas(32) RTCRayHit8 rh;
    for (; i + 8 <= n; i += 8) {
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3f d = R * rays_C_[i + k];
        valid[k] = -1;
        rh.ray.org_x[k] = o.x();
        rh.ray.org_y[k] = o.y();
        rh.ray.org_z[k] = o.z();
        rh.ray.dir_x[k] = d.x();
        rh.ray.dir_y[k] = d.y();
        rh.ray.dir_z[k] = d.z();
        rh.ray.tnear[k] = 0.0f;
        rh.ray.tfar[k] = max_range / rays_C_[i + k].x();
        rh.ray.mask[k] = 0xFFFFFFFF;
        rh.ray.flags[k] = 0;
        rh.ray.time[k] = 0.0f;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect8(valid, rtc_scene, &context, &rh);
      for (int k = 0; k < 8; ++k) {
        const bool hit = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
        out[i + k] = depth_of(i + k, hit ? rh.ray.tfar[k] : std::numeric_limits<float>::infinity());
      }
    }
  }
  for (; i < n; ++i) {
    const Eigen::Vector3f d = R * rays_C_[i];
    RTCRayHit rh;
    rh.ray.org_x = o.x();
    rh.ray.org_y = o.y();
    rh.ray.org_z = o.z();
    rh.ray.dir_x = d.x();
    rh.ray.dir_y = d.y();
    rh.ray.dir_z = d.z();
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = max_range / rays_C_[i].x();
    rh.ray.mask = 0xFFFFFFFF;
    rh.ray.flags = 0;
    rh.ray.time = 0.0f;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rtc_scene, &context, &rh);
    const bool hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    out[i] = depth_of(i, hit ? rh.ray.tfar : std::numeric_limits<float>::infinity());
  }
}

}  // namespace navrl::sim

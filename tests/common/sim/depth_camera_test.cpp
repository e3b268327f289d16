// Embree depth camera against analytic ranges (plane, box, cylinder), FOV and mounting.
#include "sim/depth_camera.h"

#include <gtest/gtest.h>

#include <cmath>

namespace navrl::sim {
namespace {

constexpr double kTol = 0.01;  // 1 cm, the bound

class DepthCameraTest : public ::testing::Test {
 protected:
  CameraModel model(int w = 128, int h = 72) {
    CameraModel m;
    m.width = w;
    m.height = h;
    return m;
  }
  // Renders `mesh` from a camera at the origin looking along +x_W.
  std::vector<float> render(const TriangleMesh& mesh, const CameraModel& m,
                            const CameraMount& mount = CameraMount{},
                            const Eigen::Vector3d& p_WB = Eigen::Vector3d::Zero()) {
    DepthScene scene(device_);
    scene.set_mesh(mesh);
    DepthCamera cam(device_, m, mount);
    std::vector<float> out(static_cast<std::size_t>(m.width) * m.height);
    cam.render(scene, p_WB, Eigen::Quaterniond::Identity(), out.data());
    return out;
  }
  // z-depth [m] of pixel (r, c).
  static double z_at(const std::vector<float>& img, const CameraModel& m, int r, int c) {
    return img[static_cast<std::size_t>(r) * m.width + c] * m.max_range_m;
  }
  EmbreeDevice device_;
  CameraMount origin_mount_{Eigen::Vector3d::Zero(), 0.0};
};

TEST_F(DepthCameraTest, PlaneAtKnownDistanceHasConstantZDepth) {
  // A wall whose near face is x = 5 m: z-depth is 5 m at every pixel, centre and edges.
  const CameraModel m = model(480, 270);
  const auto img = render(make_box({5, -50, -50}, {5.2f, 50, 50}), m, origin_mount_);
  for (auto [r, c] : {std::pair{135, 240}, {0, 0}, {0, 479}, {269, 0}, {269, 479}, {135, 0}}) {
    EXPECT_NEAR(z_at(img, m, r, c), 5.0, kTol) << r << "," << c;
  }
}

TEST_F(DepthCameraTest, BoxFrontFaceAtCentre) {
  const CameraModel m = model();
  const auto img = render(make_box({3, -0.5f, -0.5f}, {4, 0.5f, 0.5f}), m, origin_mount_);
  EXPECT_NEAR(z_at(img, m, 36, 64), 3.0, kTol);
  EXPECT_NEAR(z_at(img, m, 35, 63), 3.0, kTol);
  // Far from the box the rays see nothing: 1.0.
  EXPECT_FLOAT_EQ(img[0], 1.0f);
}

TEST_F(DepthCameraTest, CylinderMatchesRayCircleIntersection) {
  // Vertical cylinder of radius 0.5 m at (4, 0.3): for pixel (r, c) with ray direction d,
  // solve |o + t d - c|_xy = R, z-depth = t d.x. Facets (128) deviate < 0.2 mm.
  const CameraModel m = model();
  TriangleMesh cyl = make_cylinder(0.5f, -5, 5, 128);
  cyl = cyl.transformed(Eigen::Matrix3f::Identity(), Eigen::Vector3f(4, 0.3f, 0));
  const auto img = render(cyl, m, origin_mount_);
  int checked = 0;
  for (int c = 0; c < m.width; c += 3) {
    const int r = 36;
    const Eigen::Vector3d d = m.ray_C(r, c);
    const Eigen::Vector2d dxy = d.head<2>(), cxy(4, 0.3);
    const double a = dxy.squaredNorm(), b = -2 * dxy.dot(cxy), cc = cxy.squaredNorm() - 0.25;
    const double disc = b * b - 4 * a * cc;
    if (disc < 0.05) continue;  // misses, or grazing (faceting matters there)
    const double t = (-b - std::sqrt(disc)) / (2 * a);
    EXPECT_NEAR(z_at(img, m, r, c), t * d.x(), kTol) << "column " << c;
    ++checked;
  }
  EXPECT_GT(checked, 5);
}

TEST_F(DepthCameraTest, LeftOfTheImageIsLeftOfTheBody) {
  // A box at +y (left of a drone looking along +x) appears in the left columns.
  const CameraModel m = model();
  const auto img = render(make_box({3, 0.5f, -0.3f}, {3.5f, 1.5f, 0.3f}), m, origin_mount_);
  EXPECT_LT(img[36 * m.width + 40], 1.0f);        // y/x = (64 - 40.5)/f = 0.34: y = 1.0 at x = 3
  EXPECT_FLOAT_EQ(img[36 * m.width + 88], 1.0f);  // the mirror ray, y = -1.0
}

TEST_F(DepthCameraTest, FieldOfViewEdgesAreHalfHfov) {
  // A thin wall at x = 2 extending to y = 2 tan(0.75) - 0.01 is just inside the left FOV edge
  // and one column of it shows; the outermost column centre is at atan((w/2-0.5)/f).
  const CameraModel m = model();
  const double edge_angle = std::atan((m.width / 2.0 - 0.5) / m.focal_px());
  // f = (w/2) / tan(hfov/2), so tan(edge) = (1 - 1/w) tan(hfov/2).
  EXPECT_NEAR(std::tan(edge_angle), (1.0 - 1.0 / m.width) * std::tan(0.75), 1e-9);
  const float y_edge = static_cast<float>(2.0 * std::tan(edge_angle));
  const auto img =
      render(make_box({2, y_edge - 0.05f, -1}, {2.1f, y_edge + 0.05f, 1}), m, origin_mount_);
  EXPECT_NEAR(z_at(img, m, 36, 0), 2.0, kTol);
  EXPECT_FLOAT_EQ(img[36 * m.width + 5], 1.0f);  // passes the box's far corner
}

TEST_F(DepthCameraTest, RangeLimitsReadZeroAndOne) {
  const CameraModel m = model();
  // Nearer than 0.2 m reads 0; beyond 10 m reads 1.
  EXPECT_FLOAT_EQ(render(make_box({0.1f, -5, -5}, {0.15f, 5, 5}), m, origin_mount_)[36 * 128 + 64],
                  0.0f);
  EXPECT_FLOAT_EQ(
      render(make_box({10.5f, -50, -50}, {11, 50, 50}), m, origin_mount_)[36 * 128 + 64], 1.0f);
}

TEST_F(DepthCameraTest, PitchedMountSeesTheGroundAtTheExpectedRange) {
  // Camera 1.5 m above the ground, pitched down 0.3 rad: the optical axis meets the ground
  // at range 1.5 / sin(0.3) = 5.076 m, and along the axis z-depth equals range.
  const CameraModel m = model(129, 73);  // odd size: a pixel on the axis
  CameraMount mount{Eigen::Vector3d::Zero(), 0.3};
  const auto img =
      render(make_box({-50, -50, -1}, {50, 50, 0}), m, mount, Eigen::Vector3d(0, 0, 1.5));
  EXPECT_NEAR(z_at(img, m, 36, 64), 1.5 / std::sin(0.3), kTol);
}

}  // namespace
}  // namespace navrl::sim

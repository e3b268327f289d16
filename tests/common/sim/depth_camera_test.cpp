// The depth camera against analytic ranges (plane, box, cylinder), FOV and mounting, for
// both renderers; and the rasteriser against the Embree ray cast pixel by pixel in random
// worlds of every curriculum level.
#include "sim/depth_camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sim/depth_raster.h"
#include "sim/layout.h"
#include "sim/scene.h"

namespace navrl::sim {
namespace {

constexpr double kTol = 0.01;  // 1 cm, the bound

class DepthCameraTest : public ::testing::TestWithParam<DepthRenderer> {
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
    DepthCamera cam(device_, m, mount, GetParam());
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

TEST_P(DepthCameraTest, PlaneAtKnownDistanceHasConstantZDepth) {
  // A wall whose near face is x = 5 m: z-depth is 5 m at every pixel, centre and edges.
  const CameraModel m = model(480, 270);
  const auto img = render(make_box({5, -50, -50}, {5.2f, 50, 50}), m, origin_mount_);
  for (auto [r, c] : {std::pair{135, 240}, {0, 0}, {0, 479}, {269, 0}, {269, 479}, {135, 0}}) {
    EXPECT_NEAR(z_at(img, m, r, c), 5.0, kTol) << r << "," << c;
  }
}

TEST_P(DepthCameraTest, BoxFrontFaceAtCentre) {
  const CameraModel m = model();
  const auto img = render(make_box({3, -0.5f, -0.5f}, {4, 0.5f, 0.5f}), m, origin_mount_);
  EXPECT_NEAR(z_at(img, m, 36, 64), 3.0, kTol);
  EXPECT_NEAR(z_at(img, m, 35, 63), 3.0, kTol);
  // Far from the box the rays see nothing: 1.0.
  EXPECT_FLOAT_EQ(img[0], 1.0f);
}

TEST_P(DepthCameraTest, CylinderMatchesRayCircleIntersection) {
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

TEST_P(DepthCameraTest, LeftOfTheImageIsLeftOfTheBody) {
  // A box at +y (left of a drone looking along +x) appears in the left columns.
  const CameraModel m = model();
  const auto img = render(make_box({3, 0.5f, -0.3f}, {3.5f, 1.5f, 0.3f}), m, origin_mount_);
  EXPECT_LT(img[36 * m.width + 40], 1.0f);        // y/x = (64 - 40.5)/f = 0.34: y = 1.0 at x = 3
  EXPECT_FLOAT_EQ(img[36 * m.width + 88], 1.0f);  // the mirror ray, y = -1.0
}

TEST_P(DepthCameraTest, FieldOfViewEdgesAreHalfHfov) {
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

TEST_P(DepthCameraTest, RangeLimitsReadZeroAndOne) {
  const CameraModel m = model();
  // Nearer than 0.2 m reads 0; beyond 10 m reads 1.
  EXPECT_FLOAT_EQ(render(make_box({0.1f, -5, -5}, {0.15f, 5, 5}), m, origin_mount_)[36 * 128 + 64],
                  0.0f);
  EXPECT_FLOAT_EQ(
      render(make_box({10.5f, -50, -50}, {11, 50, 50}), m, origin_mount_)[36 * 128 + 64], 1.0f);
}

TEST_P(DepthCameraTest, PitchedMountSeesTheGroundAtTheExpectedRange) {
  // Camera 1.5 m above the ground, pitched down 0.3 rad: the optical axis meets the ground
  // at range 1.5 / sin(0.3) = 5.076 m, and along the axis z-depth equals range.
  const CameraModel m = model(129, 73);  // odd size: a pixel on the axis
  CameraMount mount{Eigen::Vector3d::Zero(), 0.3};
  const auto img =
      render(make_box({-50, -50, -1}, {50, 50, 0}), m, mount, Eigen::Vector3d(0, 0, 1.5));
  EXPECT_NEAR(z_at(img, m, 36, 64), 1.5 / std::sin(0.3), kTol);
}

TEST_P(DepthCameraTest, NothingBehindTheCameraShows) {
  // A wall 3 m behind and one crossing the camera plane beside it: neither is in view.
  const CameraModel m = model();
  TriangleMesh mesh = make_box({-3.2f, -50, -50}, {-3, 50, 50});
  mesh.append(make_box({-5, 20, -5}, {5, 20.2f, 5}));  // y = 20 at x <= 5: outside the FOV
  for (float d : render(mesh, m, origin_mount_)) ASSERT_FLOAT_EQ(d, 1.0f);
}

// The rasteriser skips the back faces of closed parts only with the camera outside their box:
// from inside a closed box its inner (back) faces are what the camera sees.
TEST_P(DepthCameraTest, InsideAClosedBoxItsWallsShow) {
  const CameraModel m = model();
  const auto img = render(make_box({-2.0f, -3.0f, -1.0f}, {2.0f, 3.0f, 1.0f}), m, origin_mount_);
  EXPECT_NEAR(z_at(img, m, m.height / 2, m.width / 2), 2.0, kTol);
  for (float d : img) ASSERT_LT(d, 1.0f);  // a wall in every direction
}

// A box with inward normals (a room seen from inside) is not a closed outward part: all of
// its faces are drawn, from inside and from outside.
TEST_P(DepthCameraTest, InsideOutBoxShowsFromBothSides) {
  const CameraModel m = model();
  TriangleMesh box = make_box({-2.0f, -3.0f, -1.0f}, {2.0f, 3.0f, 1.0f});
  for (Eigen::Vector3i& t : box.triangles) std::swap(t[1], t[2]);
  EXPECT_NEAR(z_at(render(box, m, origin_mount_), m, m.height / 2, m.width / 2), 2.0, kTol);
  const auto outside = render(box, m, origin_mount_, Eigen::Vector3d(-6.0, 0.0, 0.0));
  EXPECT_NEAR(z_at(outside, m, m.height / 2, m.width / 2), 4.0, kTol);  // the near face
}

TEST_P(DepthCameraTest, ObstacleCapsFillTheOpenSpaceAboveCeilingHeightObstacles) {
  // A ceiling-height fence 4 m ahead of a camera at 2.5 m: without caps the rays passing over
  // its 3 m top see nothing (1.0); with a 1 m cap those between 3 and 4 m at the fence hit
  // the cap at the fence's depth, and the image below the bound is the same.
  WorldLayout w;  // 16 x 8 x 3 m: the far wall at x = 8 m is 12 m away, beyond the range
  w.obstacle_height = ObstacleHeight::kCeiling;
  ObstacleSpec fence;
  fence.type = AssetType::kFence;
  fence.p_WO = Eigen::Vector3d(0, 0, 0);
  w.obstacles = {fence};
  const CameraModel m = model();
  const Eigen::Vector3d p_WB(-4.0, 0.0, 2.5);
  const auto open = render(build_scene_mesh(w, 0.0), m, origin_mount_, p_WB);
  const auto capped = render(build_scene_mesh(w, 1.0), m, origin_mount_, p_WB);
  const double f = m.focal_px();
  int filled = 0;
  for (int r = 0; r < m.height; ++r) {
    // Height of the centre column's ray where it crosses the fence plane (x = -0.04).
    const double up = (m.height / 2.0 - (r + 0.5)) / f;
    const double z_at_fence = p_WB.z() + up * (4.0 - 0.04);
    const float a = open[static_cast<std::size_t>(r) * m.width + m.width / 2];
    const float b = capped[static_cast<std::size_t>(r) * m.width + m.width / 2];
    if (z_at_fence < 2.98 || z_at_fence > 4.02) {
      EXPECT_FLOAT_EQ(a, b) << "row " << r << " at " << z_at_fence << " m";
    } else if (z_at_fence > 3.02 && z_at_fence < 3.98) {
      EXPECT_FLOAT_EQ(a, 1.0f) << "row " << r;
      EXPECT_NEAR(b * m.max_range_m, 4.0 - 0.04, kTol) << "row " << r;
      ++filled;
    }
  }
  EXPECT_GE(filled, 10);
}

INSTANTIATE_TEST_SUITE_P(Renderers, DepthCameraTest,
                         ::testing::Values(DepthRenderer::kRaster, DepthRenderer::kRayCast),
                         [](const ::testing::TestParamInfo<DepthRenderer>& info) {
                           return info.param == DepthRenderer::kRaster ? "Raster" : "RayCast";
                         });

// Renders random poses in random worlds of every level with both renderers. Pixels may differ
// only where a pixel centre ray grazes a silhouette edge (one renderer sees the surface, the
// other what is behind it: the same value as a neighbouring pixel's) or sits on the min-range
// threshold; a wrong depth anywhere else fails.
void expect_raster_matches_ray_cast(int width, int height, int poses_per_world) {
  CameraModel m;
  m.width = width;
  m.height = height;
  const EmbreeDevice device;
  const DepthCamera ray(device, m, CameraMount{}, DepthRenderer::kRayCast);
  const DepthCamera raster(device, m, CameraMount{}, DepthRenderer::kRaster);
  std::mt19937_64 rng(11);
  const std::size_t n = static_cast<std::size_t>(width) * height;
  std::vector<float> a(n), b(n);
  std::size_t pixels = 0, differ = 0;
  double sum_abs = 0;
  for (int level = 0; level <= 7; ++level) {
    for (int world = 0; world < 2; ++world) {
      const WorldLayout layout = generate_level(level, rng);
      DepthScene scene(device);
      scene.set_mesh(build_scene_mesh(layout));
      std::uniform_real_distribution<double> ux(-layout.size_x_m / 2, layout.size_x_m / 2);
      std::uniform_real_distribution<double> uy(-layout.size_y_m / 2, layout.size_y_m / 2);
      std::uniform_real_distribution<double> uz(0.3, 2.7), yaw(-M_PI, M_PI), tilt(-0.3, 0.3);
      for (int k = 0; k < poses_per_world; ++k) {
        const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
        const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ()) *
                                     Eigen::AngleAxisd(tilt(rng), Eigen::Vector3d::UnitY()) *
                                     Eigen::AngleAxisd(tilt(rng), Eigen::Vector3d::UnitX());
        ray.render(scene, p, q, a.data());
        raster.render(scene, p, q, b.data());
        for (std::size_t i = 0; i < n; ++i) {
          const double d = std::abs(a[i] - b[i]);
          ++pixels;
          sum_abs += d;
          if (d <= 1e-4) continue;
          ++differ;
          const int r = static_cast<int>(i) / width, c = static_cast<int>(i) % width;
          const double min_range = m.min_range_m / m.max_range_m;
          bool explained = std::max(a[i], b[i]) <= min_range + 1e-4;  // at the min range
          for (int dr = -1; dr <= 1 && !explained; ++dr) {
            for (int dc = -1; dc <= 1 && !explained; ++dc) {
              const int rr = r + dr, cc = c + dc;
              if (rr < 0 || rr >= height || cc < 0 || cc >= width) continue;
              const std::size_t j = static_cast<std::size_t>(rr) * width + cc;
              explained = std::abs(b[i] - a[j]) < 2e-3;  // what a neighbour's ray saw
            }
          }
          EXPECT_TRUE(explained) << "level " << level << " pixel (" << r << ", " << c
                                 << "): ray cast " << a[i] << ", raster " << b[i];
        }
      }
    }
  }
  // Measured: 1.5e-7 of the pixels at 480x270 differ by more than 1e-4.
  EXPECT_LT(static_cast<double>(differ) / static_cast<double>(pixels), 1e-5);
  EXPECT_LT(sum_abs / static_cast<double>(pixels), 1e-6);
}

TEST(DepthRaster, MatchesTheRayCastPixelByPixelAtTheFastPresetSize) {
  expect_raster_matches_ray_cast(128, 72, 20);
}

TEST(DepthRaster, MatchesTheRayCastPixelByPixelAtTheThesisSize) {
  expect_raster_matches_ray_cast(480, 270, 5);
}

// Every built-in asset, and the walls and floor of a world, split into closed outward parts,
// so that the rasteriser may skip their back faces.
TEST(DepthRaster, BuiltInAssetsAndWallsAreClosedParts) {
  for (AssetType type : {AssetType::kFence, AssetType::kPineTree, AssetType::kUArch,
                         AssetType::kChair, AssetType::kStone, AssetType::kPyramid}) {
    const RasterMesh r = prepare_raster_mesh(make_asset_mesh(type));
    ASSERT_FALSE(r.parts.empty()) << asset_name(type);
    for (const RasterMesh::Part& part : r.parts) EXPECT_TRUE(part.closed) << asset_name(type);
  }
  std::mt19937_64 rng(3);
  const TriangleMesh world = build_scene_mesh(generate_level(7, rng));
  const RasterMesh r = prepare_raster_mesh(world);
  std::size_t triangles = 0;
  for (const RasterMesh::Part& part : r.parts) {
    EXPECT_TRUE(part.closed);
    triangles += part.count;
  }
  EXPECT_EQ(triangles, world.triangles.size());
  EXPECT_EQ(r.triangles.size(), world.triangles.size());
}

// Open or inside-out surfaces are drawn with both faces: a box missing a triangle, a box with
// inward normals, two triangles back to back.
TEST(DepthRaster, OpenOrInsideOutPartsAreNotClosed) {
  const TriangleMesh box = make_box({0.0f, 0.0f, 0.0f}, {1.0f, 2.0f, 3.0f});
  ASSERT_TRUE(prepare_raster_mesh(box).parts.at(0).closed);
  TriangleMesh open = box;
  open.triangles.pop_back();
  EXPECT_FALSE(prepare_raster_mesh(open).parts.at(0).closed);
  TriangleMesh inside_out = box;
  for (Eigen::Vector3i& t : inside_out.triangles) std::swap(t[1], t[2]);
  EXPECT_FALSE(prepare_raster_mesh(inside_out).parts.at(0).closed);
  TriangleMesh sheet;
  sheet.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 1}};
  EXPECT_FALSE(prepare_raster_mesh(sheet).parts.at(0).closed);
}

TEST(DepthRaster, EmptyMeshReadsNoReturnEverywhere) {
  CameraModel m;
  std::vector<float> out(static_cast<std::size_t>(m.width) * m.height, 0.5f);
  rasterize_depth(TriangleMesh{}, m, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(),
                  out.data());
  for (float d : out) ASSERT_FLOAT_EQ(d, 1.0f);
}

}  // namespace
}  // namespace navrl::sim

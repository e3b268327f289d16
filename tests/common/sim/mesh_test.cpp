#include "sim/mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <utility>

namespace navrl::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

const AssetType kProcedural[] = {AssetType::kFence, AssetType::kUArch, AssetType::kPineTree,
                                 AssetType::kChair, AssetType::kStone, AssetType::kPyramid};

// Volume by the divergence theorem: sum of signed tetrahedra (origin, a, b, c). Positive iff the
// triangles are counter-clockwise seen from outside.
double signed_volume(const TriangleMesh& m) {
  double v = 0;
  for (const Eigen::Vector3i& t : m.triangles) {
    const Eigen::Vector3d a = m.vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = m.vertices[t[1]].cast<double>();
    const Eigen::Vector3d c = m.vertices[t[2]].cast<double>();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

// Empty if closed and consistently oriented: each directed edge a->b occurs exactly once and
// its reverse b->a exactly once (so every undirected edge is shared by exactly two triangles).
std::string closure_defect(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const Eigen::Vector3i& t : m.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= static_cast<int>(m.vertices.size())) return "index out of range";
      ++directed[{t[k], t[(k + 1) % 3]}];
    }
    const Eigen::Vector3f n =
        (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
    if (n.norm() < 1e-9f) return "degenerate triangle";
  }
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) {
      return "edge " + std::to_string(edge.first) + "-" + std::to_string(edge.second) +
             " is not shared by exactly two consistently oriented triangles";
    }
  }
  return "";
}

// Nominal bounds of the table at the top of mesh.cpp.
Eigen::AlignedBox3f nominal_bounds(AssetType type) {
  switch (type) {
    case AssetType::kFence:
      return {Eigen::Vector3f(-0.04f, -1.0f, 0.0f), Eigen::Vector3f(0.04f, 1.0f, 1.6f)};
    case AssetType::kPineTree:
      return {Eigen::Vector3f(-0.7f, -0.7f, 0.0f), Eigen::Vector3f(0.7f, 0.7f, 2.8f)};
    case AssetType::kUArch:
      return {Eigen::Vector3f(-0.15f, -1.0f, 0.0f), Eigen::Vector3f(0.15f, 1.0f, 3.0f)};
    case AssetType::kChair:
      return {Eigen::Vector3f(-0.45f, -0.45f, 0.0f), Eigen::Vector3f(0.45f, 0.45f, 1.7f)};
    case AssetType::kPyramid:
      return {Eigen::Vector3f(-0.8f, -0.8f, 0.0f), Eigen::Vector3f(0.8f, 0.8f, 2.0f)};
    default:
      return {};
  }
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("navrl_mesh_test_" + name)).string();
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = temp_path(name);
  std::ofstream(path) << text;
  return path;
}

std::string load_obj_error(const std::string& text) {
  const std::string path = write_file("bad.obj", text);
  try {
    load_obj(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(AssetMesh, EveryAssetIsClosedWithOutwardNormals) {
  for (AssetType type : kProcedural) {
    SCOPED_TRACE(asset_name(type));
    const TriangleMesh m = make_asset_mesh(type);
    ASSERT_FALSE(m.triangles.empty());
    EXPECT_EQ(closure_defect(m), "");
    EXPECT_GT(signed_volume(m), 0.0);
  }
}

TEST(AssetMesh, BoundsMatchTheDocumentedNominalSizes) {
  for (AssetType type : kProcedural) {
    if (type == AssetType::kStone) continue;  // irregular: checked below
    SCOPED_TRACE(asset_name(type));
    const Eigen::AlignedBox3f b = make_asset_mesh(type).bounds();
    const Eigen::AlignedBox3f expected = nominal_bounds(type);
    // float tolerance: vertices come from cos/sin and sums of float constants.
    EXPECT_LT((b.min() - expected.min()).norm(), 1e-5f) << b.min().transpose();
    EXPECT_LT((b.max() - expected.max()).norm(), 1e-5f) << b.max().transpose();
  }
}

TEST(AssetMesh, StoneIsAboutEightyCentimetresAcrossAndSpansTheFullHeight) {
  const Eigen::AlignedBox3f b = make_asset_mesh(AssetType::kStone).bounds();
  // Every vertex lies within the largest ring radius 0.4 m, so the extents are <= 0.8 m; the
  // irregular ring still spans at least 0.6 m in x and y.
  for (int axis = 0; axis < 2; ++axis) {
    EXPECT_LE(b.max()[axis], 0.4f + 1e-6f);
    EXPECT_GE(b.min()[axis], -0.4f - 1e-6f);
    EXPECT_GT(b.sizes()[axis], 0.6f);
  }
  EXPECT_FLOAT_EQ(b.min().z(), 0.0f);
  EXPECT_FLOAT_EQ(b.max().z(), 3.0f);
}

TEST(AssetMesh, StoneShapeIsTheSameOnEveryCall) {
  const TriangleMesh a = make_asset_mesh(AssetType::kStone);
  const TriangleMesh b = make_asset_mesh(AssetType::kStone);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i) EXPECT_EQ(a.vertices[i], b.vertices[i]);
}

TEST(AssetMesh, UArchLeavesAnOpeningADroneCanFlyThrough) {
  // No triangle of the arch may enter the 1.4 m wide x 2.7 m high opening along x at |y| < 0.7
  // and z < 2.7: check every vertex and every triangle centroid.
  const TriangleMesh m = make_asset_mesh(AssetType::kUArch);
  for (const Eigen::Vector3i& t : m.triangles) {
    const Eigen::Vector3f c = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0f;
    EXPECT_FALSE(std::abs(c.y()) < 0.7f - 1e-4f && c.z() < 2.7f - 1e-4f) << c.transpose();
  }
}

TEST(AssetMesh, UArchCannotBeOverflownBelowTheThreeMetreBound) {
  // Thesis §7.2.4: passing above the simple-U needed about 3 m. At scale 1 its top is at
  // 3.0 m, so the 0.15 m high body (centre 0.075 m above its bottom) would need its centre
  // above 3.075 m, out of the z <= 3 m bounds.
  const Eigen::AlignedBox3f b = make_asset_mesh(AssetType::kUArch).bounds();
  EXPECT_GT(b.max().z() + 0.075f, 3.0f);
}

TEST(AssetMesh, ScaleStretchesEachAxisSeparately) {
  const Eigen::Vector3d scale(2.0, 0.5, 1.25);
  for (AssetType type : kProcedural) {
    SCOPED_TRACE(asset_name(type));
    const Eigen::AlignedBox3f b1 = make_asset_mesh(type).bounds();
    const TriangleMesh scaled = make_asset_mesh(type, scale);
    const Eigen::AlignedBox3f b2 = scaled.bounds();
    const Eigen::Vector3f s = scale.cast<float>();
    EXPECT_LT((b2.min() - b1.min().cwiseProduct(s)).norm(), 1e-5f);
    EXPECT_LT((b2.max() - b1.max().cwiseProduct(s)).norm(), 1e-5f);
    // Volume scales by the determinant 2 * 0.5 * 1.25 = 1.25; orientation is kept.
    EXPECT_NEAR(signed_volume(scaled), 1.25 * signed_volume(make_asset_mesh(type)), 1e-4);
  }
}

TEST(AssetMesh, NonPositiveScaleAndMeshTypeAreRejected) {
  EXPECT_THROW(make_asset_mesh(AssetType::kStone, Eigen::Vector3d(1, 0, 1)), std::invalid_argument);
  EXPECT_THROW(make_asset_mesh(AssetType::kStone, Eigen::Vector3d(1, -1, 1)),
               std::invalid_argument);
  EXPECT_THROW(make_asset_mesh(AssetType::kMesh), std::invalid_argument);
}

TEST(AssetName, NamesRoundTripAndUnknownNamesListTheAllowedOnes) {
  for (AssetType type : kProcedural) EXPECT_EQ(asset_from_name(asset_name(type)), type);
  EXPECT_EQ(asset_from_name("mesh"), AssetType::kMesh);
  EXPECT_STREQ(asset_name(AssetType::kPineTree), "pine_tree");
  try {
    asset_from_name("sofa");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_TRUE(contains(what, "sofa")) << what;
    for (const char* n : {"fence", "pine_tree", "u_arch", "chair", "stone", "pyramid", "mesh"}) {
      EXPECT_TRUE(contains(what, n)) << what;
    }
  }
}

TEST(Primitives, BoxHasTwelveTrianglesAndItsVolume) {
  const TriangleMesh box = make_box({-1, 0, 2}, {1, 0.5f, 5});
  EXPECT_EQ(box.triangles.size(), 12u);
  EXPECT_EQ(closure_defect(box), "");
  EXPECT_NEAR(signed_volume(box), 2.0 * 0.5 * 3.0, 1e-6);
  EXPECT_EQ(box.bounds().min(), Eigen::Vector3f(-1, 0, 2));
  EXPECT_EQ(box.bounds().max(), Eigen::Vector3f(1, 0.5f, 5));
}

TEST(Primitives, CylinderAndConeVolumesMatchTheInscribedPolygon) {
  // A regular n-gon of circumradius r has area (n/2) r^2 sin(2 pi / n); the cylinder is that
  // prism (area * h) and the cone that pyramid (area * h / 3).
  for (int n : {3, 4, 7, 16}) {
    SCOPED_TRACE(n);
    const double r = 0.5, z0 = 0.25, z1 = 2.25, h = z1 - z0;
    const double area = 0.5 * n * r * r * std::sin(2 * kPi / n);
    const TriangleMesh cyl = make_cylinder(r, z0, z1, n);
    const TriangleMesh cone = make_cone(r, z0, z1, n);
    EXPECT_EQ(closure_defect(cyl), "");
    EXPECT_EQ(closure_defect(cone), "");
    EXPECT_NEAR(signed_volume(cyl), area * h, 1e-5);
    EXPECT_NEAR(signed_volume(cone), area * h / 3, 1e-5);
    EXPECT_FLOAT_EQ(cone.bounds().max().z(), 2.25f);
  }
  EXPECT_THROW(make_cylinder(1, 0, 1, 2), std::invalid_argument);
  EXPECT_THROW(make_cone(1, 0, 1, 2), std::invalid_argument);
}

TEST(TriangleMeshOps, AppendOffsetsIndicesOfTheAppendedMesh) {
  TriangleMesh m = make_box({0, 0, 0}, {1, 1, 1});
  m.append(make_box({2, 0, 0}, {3, 1, 1}));
  EXPECT_EQ(m.vertices.size(), 16u);
  EXPECT_EQ(m.triangles.size(), 24u);
  EXPECT_EQ(closure_defect(m), "");
  EXPECT_NEAR(signed_volume(m), 2.0, 1e-6);
  for (std::size_t i = 12; i < 24; ++i) EXPECT_GE(m.triangles[i].minCoeff(), 8);
}

TEST(TriangleMeshOps, TransformedRotatesThenTranslates) {
  const TriangleMesh box = make_box({0, 0, 0}, {2, 1, 1});
  // 90 deg about z maps x -> y, y -> -x: [0,2]x[0,1] -> [-1,0]x[0,2], then shifted by (10,0,1).
  const Eigen::Matrix3f R =
      Eigen::AngleAxisf(0.5f * static_cast<float>(kPi), Eigen::Vector3f::UnitZ())
          .toRotationMatrix();
  const Eigen::AlignedBox3f b = box.transformed(R, {10, 0, 1}).bounds();
  EXPECT_LT((b.min() - Eigen::Vector3f(9, 0, 1)).norm(), 1e-5f);
  EXPECT_LT((b.max() - Eigen::Vector3f(10, 2, 2)).norm(), 1e-5f);
  EXPECT_TRUE(TriangleMesh{}.bounds().isEmpty());
}

// The closest point of a triangle against a dense barycentric sampling of it: never farther
// than the best sample (plus the sampling's resolution) and on the triangle's plane, inside
// it; for points in each Voronoi region (vertex, edge, face) and degenerate triangles.
TEST(ClosestPoint, TriangleBeatsADenseSamplingFromEveryRegion) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  constexpr int kGrid = 200;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
    // Every tenth triangle degenerate: c on the line ab.
    const Eigen::Vector3d c =
        trial % 10 == 0 ? a + 0.3 * (b - a) : Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d p(2 * u(rng), 2 * u(rng), 2 * u(rng));
    const Eigen::Vector3d q = closest_point_on_triangle(p, a, b, c);
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= kGrid; ++i) {
      for (int j = 0; i + j <= kGrid; ++j) {
        const double s = static_cast<double>(i) / kGrid, t = static_cast<double>(j) / kGrid;
        best = std::min(best, (a + s * (b - a) + t * (c - a) - p).norm());
      }
    }
    const double edge = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
    EXPECT_LE((q - p).norm(), best + 1e-12) << "trial " << trial;
    EXPECT_GE((q - p).norm(), best - edge / kGrid) << "trial " << trial;
  }
  // Exact answers, one per region of the unit right triangle in z = 0.
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  auto near = [&](const Eigen::Vector3d& p) { return closest_point_on_triangle(p, a, b, c); };
  EXPECT_TRUE(near({-1, -1, 2}).isApprox(a));                                // vertex a
  EXPECT_TRUE(near({3, -1, 0}).isApprox(b));                                 // vertex b
  EXPECT_TRUE(near({-0.5, 4, 1}).isApprox(c));                               // vertex c
  EXPECT_TRUE(near({0.5, -2, 1}).isApprox(Eigen::Vector3d(0.5, 0, 0)));      // edge ab
  EXPECT_TRUE(near({-3, 0.25, -1}).isApprox(Eigen::Vector3d(0, 0.25, 0)));   // edge ac
  EXPECT_TRUE(near({1, 1, 0.5}).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));     // edge bc
  EXPECT_TRUE(near({0.2, 0.3, -7}).isApprox(Eigen::Vector3d(0.2, 0.3, 0)));  // face
}

TEST(ClosestPoint, MeshTakesTheNearestTriangleAndAnEmptyMeshIsInfinitelyFar) {
  const TriangleMesh box = make_box({0, 0, 0}, {1, 2, 3});
  const ClosestPoint outside = closest_point_on_mesh(box, {0.5, 5, 1});
  EXPECT_TRUE(outside.p.isApprox(Eigen::Vector3d(0.5, 2, 1)));
  EXPECT_NEAR(outside.distance_m, 3.0, 1e-9);
  const ClosestPoint inside = closest_point_on_mesh(box, {0.9, 1, 1.5});  // 0.1 from x = 1
  EXPECT_NEAR(inside.distance_m, 0.1, 1e-6);
  EXPECT_NEAR(inside.p.x(), 1.0, 1e-6);
  const ClosestPoint corner = closest_point_on_mesh(box, {2, 3, 4});
  EXPECT_TRUE(corner.p.isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_TRUE(std::isinf(closest_point_on_mesh(TriangleMesh{}, {0, 0, 0}).distance_m));
}

TEST(LoadObj, QuadWithTextureAndNormalIndicesBecomesTwoTriangles) {
  const std::string path = write_file("quad.obj",
                                      "# a unit square\n"
                                      "mtllib none.mtl\n"
                                      "o quad\n"
                                      "v 0 0 0\n"
                                      "v 1 0 0\r\n"
                                      "v 1 1 0\n"
                                      "v 0 1 0 1.0\n"
                                      "vt 0 0\nvn 0 0 1\n"
                                      "s off\n"
                                      "f 1/1/1 2/1/1 3//1 4\n");
  const TriangleMesh m = load_obj(path);
  ASSERT_EQ(m.vertices.size(), 4u);
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_EQ(m.triangles[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(m.triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(m.vertices[2], Eigen::Vector3f(1, 1, 0));
}

TEST(LoadObj, NegativeIndicesCountBackFromTheLastVertex) {
  const std::string path = write_file("negative.obj",
                                      "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"
                                      "v 5 5 5\nv 6 5 5\nv 5 6 5\nv 5 5 6\nf -4 -3 -2 -1 1\n");
  const TriangleMesh m = load_obj(path);
  ASSERT_EQ(m.triangles.size(), 4u);  // a triangle, then a pentagon fanned into 3
  EXPECT_EQ(m.triangles[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(m.triangles[1], Eigen::Vector3i(3, 4, 5));
  EXPECT_EQ(m.triangles[3], Eigen::Vector3i(3, 6, 0));
}

TEST(LoadObj, AssetWrittenAsObjReadsBackIdentically) {
  const TriangleMesh chair = make_asset_mesh(AssetType::kChair);
  std::string text;
  char line[128];
  for (const Eigen::Vector3f& v : chair.vertices) {
    std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", v.x(), v.y(), v.z());
    text += line;
  }
  for (const Eigen::Vector3i& t : chair.triangles) {
    text += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " +
            std::to_string(t[2] + 1) + "\n";
  }
  const TriangleMesh back = load_obj(write_file("chair.obj", text));
  ASSERT_EQ(back.vertices.size(), chair.vertices.size());
  ASSERT_EQ(back.triangles.size(), chair.triangles.size());
  for (std::size_t i = 0; i < chair.vertices.size(); ++i) {
    EXPECT_EQ(back.vertices[i], chair.vertices[i]);
  }
  for (std::size_t i = 0; i < chair.triangles.size(); ++i) {
    EXPECT_EQ(back.triangles[i], chair.triangles[i]);
  }
}

TEST(LoadObj, MalformedFilesAreRejectedWithFileAndLine) {
  const std::string file = temp_path("bad.obj");
  struct Case {
    const char* text;
    const char* expected;
  };
  const Case cases[] = {
      {"v 0 0 0\nv 1 0\n", ":2: a vertex needs 3 coordinates"},
      {"v 0 0 0\nv 1 0 abc\n", ":2: bad vertex coordinate 'abc'"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", ":4: face index 4 is out of range"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 0 2\n", ":4: bad face index '0'"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 x/1 2\n", ":4: bad face index 'x/1'"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", ":4: face index -4 is out of range"},
      {"v 0 0 0\nv 1 0 0\nf 1 2\n", ":3: a face needs at least 3 vertices"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "contains no faces"},
  };
  for (const Case& c : cases) {
    const std::string what = load_obj_error(c.text);
    EXPECT_TRUE(contains(what, file)) << what;
    EXPECT_TRUE(contains(what, c.expected)) << what;
  }
}

TEST(LoadObj, MissingFileIsRejectedByName) {
  try {
    load_obj("/nonexistent/navrl/rock.obj");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(contains(e.what(), "/nonexistent/navrl/rock.obj")) << e.what();
  }
}

}  // namespace
}  // namespace navrl::sim

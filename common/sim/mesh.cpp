#include "sim/mesh.h"

#include <limits>

// Nominal sizes of the procedural assets (thesis figure 6.2), in frame O: footprint centred at
// the origin, base on z = 0, z up. The thesis gives no dimensions (it rescaled URDF assets to
// "fit nicely"), so these are chosen for a ~1 kg quadrotor (0.5 m across, sim/collision_body.h)
// flying in a 3 m high enclosure: every asset is large enough to fill a good part of the
// depth image and to need a detour. The one height the thesis does give is the U-arch's: its
// drone, spawned at ~1 m, "needed to ascend to about 3 m to pass above the simple-u" (§7.2.4),
// with the episode ending above z = 3 m. So the arch is 3.0 m tall: to pass above it the
// body's centre must be above 3.0 + 0.075 m, out of bounds, and the way is through its
// opening or around it. The other assets keep the thesis' "most obstacles become thinner with
// height" (§7.2.1). sim.obstacle_height=ceiling stretches every asset in z up to the
// enclosure top (sim/scene.h). "Width" runs along y_O and "depth" along x_O, so at yaw 0 a
// flat asset stands across a corridor flown along +x.
//
//   asset      bounds x [m]      bounds y [m]     z [m]      parts
//   fence      [-0.04, 0.04]     [-1.0, 1.0]      [0, 1.6]   5 posts 0.08 x 0.08 x 1.6 at
//                                                            0.48 m pitch; 3 rails 0.04 deep x
//                                                            0.08 high x 2.0 wide at z 0.4,
//                                                            0.95, 1.5 (centres)
//   pine_tree  [-0.7, 0.7]       [-0.7, 0.7]      [0, 2.8]   trunk r 0.12, z 0-0.8; cones
//                                                            r 0.70 z 0.6-1.7, r 0.55 z
//                                                            1.3-2.3, r 0.40 z 1.9-2.8
//                                                            (16-sided)
//   u_arch     [-0.15, 0.15]     [-1.0, 1.0]      [0, 3.0]   two pillars 0.3 x 0.3 x 2.7,
//                                                            1.4 m apart (inner), top beam
//                                                            0.3 x 2.0 x 0.3 on z 2.7-3.0;
//                                                            the 1.4 x 2.7 m opening faces x
//   chair      [-0.45, 0.45]     [-0.45, 0.45]    [0, 1.7]   4 legs 0.08 x 0.08 x 0.85; seat
//                                                            0.9 x 0.9 x 0.1 on z 0.85-0.95;
//                                                            backrest 0.08 deep on the +x
//                                                            edge, z 0.95-1.7
//   stone      [-0.39, 0.40]     [-0.35, 0.35]    [0, 3.0]   irregular 10-sided pillar (vertex
//                                                            radii 0.32-0.40), three rings
//                                                            (z 0, 1.5, 3.0) tapering
//                                                            and twisting upwards
//   pyramid    [-0.8, 0.8]       [-0.8, 0.8]      [0, 2.0]   square base 1.6, apex at 2.0
//
// Assets are unions of closed, outward-oriented parts that may overlap (the inner faces are
// harmless to ray casting and to ODE's trimesh collision) and share no vertices.

#include <Eigen/Geometry>

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace navrl::sim {
namespace {

constexpr float kPi = 3.14159265358979323846f;

// Fence.
constexpr float kFenceWidth_m = 2.0f;
constexpr float kFenceHeight_m = 1.6f;
constexpr float kFencePost_m = 0.08f;  // square post side
constexpr int kFencePosts = 5;
constexpr float kFenceRailDepth_m = 0.04f;
constexpr float kFenceRailHeight_m = 0.08f;
constexpr std::array<float, 3> kFenceRailZ_m = {0.4f, 0.95f, 1.5f};  // rail centres
// Pine tree.
constexpr float kTrunkRadius_m = 0.12f;
constexpr float kTrunkHeight_m = 0.8f;
struct ConeTier {
  float radius_m, z0_m, z1_m;
};
constexpr std::array<ConeTier, 3> kPineTiers = {
    {{0.70f, 0.6f, 1.7f}, {0.55f, 1.3f, 2.3f}, {0.40f, 1.9f, 2.8f}}};
constexpr int kRoundSegments = 16;  // multiple of 4, so the round bounds are exactly +-r
// U-arch.
constexpr float kArchPillar_m = 0.3f;        // pillar side and beam depth/height
constexpr float kArchPillarHeight_m = 2.7f;  // + the 0.3 m beam: 3.0 m (§7.2.4, see above)
constexpr float kArchInnerWidth_m = 1.4f;
// Chair.
constexpr float kChairHalf_m = 0.45f;  // half the 0.9 m square footprint
constexpr float kChairLeg_m = 0.08f;
constexpr float kChairSeatZ0_m = 0.85f;
constexpr float kChairSeatZ1_m = 0.95f;
constexpr float kChairBackDepth_m = 0.08f;
constexpr float kChairBackTop_m = 1.7f;
// Stone: per-vertex radius and angular offset of the bottom ring (fixed, so the "irregular"
// shape is the same in every run), and the taper/twist of the upper rings.
constexpr int kStoneSides = 10;
constexpr std::array<float, kStoneSides> kStoneRadius_m = {0.40f, 0.35f, 0.38f, 0.32f, 0.37f,
                                                           0.39f, 0.33f, 0.36f, 0.34f, 0.38f};
constexpr std::array<float, kStoneSides> kStoneAngleJitter_rad = {
    0.00f, 0.12f, -0.08f, 0.10f, -0.05f, 0.07f, -0.11f, 0.04f, 0.09f, -0.06f};
struct StoneRing {
  float z_m, radius_factor, twist_rad;
};
constexpr std::array<StoneRing, 3> kStoneRings = {
    {{0.0f, 1.0f, 0.0f}, {1.5f, 0.92f, 0.15f}, {3.0f, 0.78f, 0.30f}}};
// Pyramid.
constexpr float kPyramidHalfBase_m = 0.8f;
constexpr float kPyramidHeight_m = 2.0f;

using Ring = std::vector<Eigen::Vector2f>;  // counter-clockwise seen from +z

// A closed solid through horizontal rings of equal vertex count (bottom to top): side quads
// between consecutive rings plus fan caps from the ring centroids. Rings must be star-shaped
// about their centroid for the caps to be valid.
TriangleMesh loft(const std::vector<Ring>& rings, const std::vector<float>& z_m) {
  TriangleMesh m;
  const int n = static_cast<int>(rings.front().size());
  const int num_rings = static_cast<int>(rings.size());
  for (int r = 0; r < num_rings; ++r) {
    for (const Eigen::Vector2f& xy : rings[r]) m.vertices.emplace_back(xy.x(), xy.y(), z_m[r]);
  }
  auto centroid = [](const Ring& ring) {
    Eigen::Vector2f c = Eigen::Vector2f::Zero();
    for (const Eigen::Vector2f& xy : ring) c += xy;
    return Eigen::Vector2f(c / static_cast<float>(ring.size()));
  };
  const Eigen::Vector2f c0 = centroid(rings.front());
  const Eigen::Vector2f c1 = centroid(rings.back());
  const int bottom = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(c0.x(), c0.y(), z_m.front());
  const int top = bottom + 1;
  m.vertices.emplace_back(c1.x(), c1.y(), z_m.back());
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.triangles.emplace_back(bottom, j, i);  // seen from below: clockwise in xy
    const int t = (num_rings - 1) * n;
    m.triangles.emplace_back(top, t + i, t + j);
    for (int r = 0; r + 1 < num_rings; ++r) {
      const int lo = r * n, hi = (r + 1) * n;
      m.triangles.emplace_back(lo + i, lo + j, hi + j);
      m.triangles.emplace_back(lo + i, hi + j, hi + i);
    }
  }
  return m;
}

Ring regular_ring(float radius_m, int segments) {
  Ring ring;
  for (int i = 0; i < segments; ++i) {
    const float a = 2.0f * kPi * static_cast<float>(i) / static_cast<float>(segments);
    ring.emplace_back(radius_m * std::cos(a), radius_m * std::sin(a));
  }
  return ring;
}

void check_segments(int segments) {
  if (segments < 3) {
    throw std::invalid_argument("mesh: segments must be >= 3, got " + std::to_string(segments));
  }
}

TriangleMesh make_fence() {
  TriangleMesh m;
  const float half_w = 0.5f * kFenceWidth_m, half_p = 0.5f * kFencePost_m;
  const float pitch = (kFenceWidth_m - kFencePost_m) / static_cast<float>(kFencePosts - 1);
  for (int k = 0; k < kFencePosts; ++k) {
    const float y = -half_w + half_p + pitch * static_cast<float>(k);
    m.append(make_box({-half_p, y - half_p, 0.0f}, {half_p, y + half_p, kFenceHeight_m}));
  }
  const float half_d = 0.5f * kFenceRailDepth_m, half_h = 0.5f * kFenceRailHeight_m;
  for (float z : kFenceRailZ_m) {
    m.append(make_box({-half_d, -half_w, z - half_h}, {half_d, half_w, z + half_h}));
  }
  return m;
}

TriangleMesh make_pine_tree() {
  TriangleMesh m = make_cylinder(kTrunkRadius_m, 0.0f, kTrunkHeight_m, kRoundSegments);
  for (const ConeTier& t : kPineTiers) {
    m.append(make_cone(t.radius_m, t.z0_m, t.z1_m, kRoundSegments));
  }
  return m;
}

TriangleMesh make_u_arch() {
  TriangleMesh m;
  const float half_d = 0.5f * kArchPillar_m;
  const float inner = 0.5f * kArchInnerWidth_m, outer = inner + kArchPillar_m;
  m.append(make_box({-half_d, -outer, 0.0f}, {half_d, -inner, kArchPillarHeight_m}));
  m.append(make_box({-half_d, inner, 0.0f}, {half_d, outer, kArchPillarHeight_m}));
  m.append(make_box({-half_d, -outer, kArchPillarHeight_m},
                    {half_d, outer, kArchPillarHeight_m + kArchPillar_m}));
  return m;
}

TriangleMesh make_chair() {
  TriangleMesh m;
  const float h = kChairHalf_m, l = kChairLeg_m;
  for (float sx : {-1.0f, 1.0f}) {
    for (float sy : {-1.0f, 1.0f}) {
      const float x0 = sx < 0 ? -h : h - l, y0 = sy < 0 ? -h : h - l;
      m.append(make_box({x0, y0, 0.0f}, {x0 + l, y0 + l, kChairSeatZ0_m}));
    }
  }
  m.append(make_box({-h, -h, kChairSeatZ0_m}, {h, h, kChairSeatZ1_m}));
  m.append(make_box({h - kChairBackDepth_m, -h, kChairSeatZ1_m}, {h, h, kChairBackTop_m}));
  return m;
}

TriangleMesh make_stone() {
  std::vector<Ring> rings;
  std::vector<float> z;
  for (const StoneRing& sr : kStoneRings) {
    Ring ring;
    for (int i = 0; i < kStoneSides; ++i) {
      const float a = 2.0f * kPi * static_cast<float>(i) / kStoneSides + kStoneAngleJitter_rad[i] +
                      sr.twist_rad;
      const float r = kStoneRadius_m[i] * sr.radius_factor;
      ring.emplace_back(r * std::cos(a), r * std::sin(a));
    }
    rings.push_back(std::move(ring));
    z.push_back(sr.z_m);
  }
  return loft(rings, z);
}

TriangleMesh make_pyramid() {
  const float h = kPyramidHalfBase_m;
  TriangleMesh m;
  m.vertices = {
      {-h, -h, 0.0f}, {h, -h, 0.0f}, {h, h, 0.0f}, {-h, h, 0.0f}, {0.0f, 0.0f, kPyramidHeight_m}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  return m;
}

constexpr std::array<std::pair<AssetType, const char*>, 7> kAssetNames = {{
    {AssetType::kFence, "fence"},
    {AssetType::kPineTree, "pine_tree"},
    {AssetType::kUArch, "u_arch"},
    {AssetType::kChair, "chair"},
    {AssetType::kStone, "stone"},
    {AssetType::kPyramid, "pyramid"},
    {AssetType::kMesh, "mesh"},
}};

// OBJ parsing helpers. Numbers go through from_chars so the C locale cannot change them.
bool parse_float(const std::string& token, float& out) {
  const char* first = token.data();
  const char* last = token.data() + token.size();
  if (first != last && *first == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, last, out);
  return ec == std::errc() && ptr == last && first != last && std::isfinite(out);
}

bool parse_index(const std::string& token, long& out) {
  // "i", "i/t", "i//n" or "i/t/n": only the vertex index i matters here.
  const std::string v = token.substr(0, token.find('/'));
  const char* first = v.data();
  const char* last = v.data() + v.size();
  if (first != last && *first == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, last, out);
  return ec == std::errc() && ptr == last && first != last;
}

}  // namespace

void TriangleMesh::append(const TriangleMesh& other) {
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const Eigen::Vector3i& t : other.triangles) {
    triangles.push_back(t + Eigen::Vector3i::Constant(offset));
  }
}

TriangleMesh TriangleMesh::transformed(const Eigen::Matrix3f& R, const Eigen::Vector3f& t) const {
  TriangleMesh m;
  m.triangles = triangles;
  m.vertices.reserve(vertices.size());
  for (const Eigen::Vector3f& p : vertices) m.vertices.push_back(R * p + t);
  return m;
}

Eigen::AlignedBox3f TriangleMesh::bounds() const {
  Eigen::AlignedBox3f box;  // empty until extended
  for (const Eigen::Vector3f& p : vertices) box.extend(p);
  return box;
}

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;  // vertex region A
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;  // vertex region B
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;  // edge AB
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;  // vertex region C
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;  // edge AC
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {  // edge BC
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double denom = va + vb + vc;
  if (!(denom > 0)) return a;                        // a degenerate (zero-area) triangle
  return a + ab * (vb / denom) + ac * (vc / denom);  // inside the face
}

ClosestPoint closest_point_on_mesh(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
  ClosestPoint best{p, std::numeric_limits<double>::infinity()};
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d q =
        closest_point_on_triangle(p, mesh.vertices[static_cast<std::size_t>(t[0])].cast<double>(),
                                  mesh.vertices[static_cast<std::size_t>(t[1])].cast<double>(),
                                  mesh.vertices[static_cast<std::size_t>(t[2])].cast<double>());
    const double d = (q - p).norm();
    if (d < best.distance_m) best = {q, d};
  }
  return best;
}

const char* asset_name(AssetType type) {
  for (const auto& [t, name] : kAssetNames) {
    if (t == type) return name;
  }
  throw std::invalid_argument("asset_name: unknown AssetType " +
                              std::to_string(static_cast<int>(type)));
}

AssetType asset_from_name(const std::string& name) {
  std::string allowed;
  for (const auto& [t, n] : kAssetNames) {
    if (name == n) return t;
    allowed += (allowed.empty() ? "" : ", ") + std::string(n);
  }
  throw std::invalid_argument("unknown obstacle type '" + name + "'; allowed: " + allowed);
}

TriangleMesh make_asset_mesh(AssetType type, const Eigen::Vector3d& scale) {
  if (!scale.allFinite() || (scale.array() <= 0.0).any()) {
    // A zero or negative factor would flatten the mesh or turn its normals inwards.
    throw std::invalid_argument("make_asset_mesh: scale must be positive and finite");
  }
  TriangleMesh m;
  switch (type) {
    case AssetType::kFence:
      m = make_fence();
      break;
    case AssetType::kPineTree:
      m = make_pine_tree();
      break;
    case AssetType::kUArch:
      m = make_u_arch();
      break;
    case AssetType::kChair:
      m = make_chair();
      break;
    case AssetType::kStone:
      m = make_stone();
      break;
    case AssetType::kPyramid:
      m = make_pyramid();
      break;
    case AssetType::kMesh:
      throw std::invalid_argument("make_asset_mesh: 'mesh' has no procedural shape; use load_obj");
  }
  const Eigen::Matrix3f S = scale.cast<float>().asDiagonal();
  return m.transformed(S, Eigen::Vector3f::Zero());
}

TriangleMesh load_obj(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open OBJ file '" + path + "'");
  TriangleMesh m;
  std::string line;
  int line_no = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ":" + std::to_string(line_no) + ": " + what + " in '" + line +
                             "'");
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream tokens(line);
    std::string kind;
    if (!(tokens >> kind) || kind[0] == '#') continue;
    if (kind == "v") {
      // "v x y z [w]" or "v x y z r g b" (vertex colours): the first three are the position.
      std::vector<float> values;
      std::string token;
      while (tokens >> token) {
        float f = 0;
        if (!parse_float(token, f)) fail("bad vertex coordinate '" + token + "'");
        values.push_back(f);
      }
      if (values.size() < 3) fail("a vertex needs 3 coordinates");
      m.vertices.emplace_back(values[0], values[1], values[2]);
    } else if (kind == "f") {
      std::vector<int> face;
      std::string token;
      const long num_vertices = static_cast<long>(m.vertices.size());
      while (tokens >> token) {
        long i = 0;
        if (!parse_index(token, i) || i == 0) fail("bad face index '" + token + "'");
        // Positive indices count from 1; negative ones back from the last vertex read so far.
        const long index = i > 0 ? i - 1 : num_vertices + i;
        if (index < 0 || index >= num_vertices) {
          fail("face index " + std::to_string(i) + " is out of range (" +
               std::to_string(num_vertices) + " vertices so far)");
        }
        face.push_back(static_cast<int>(index));
      }
      if (face.size() < 3) fail("a face needs at least 3 vertices");
      for (std::size_t k = 1; k + 1 < face.size(); ++k) {
        m.triangles.emplace_back(face[0], face[k], face[k + 1]);
      }
    }
    // vt, vn, o, g, s, usemtl, mtllib, l, p, ...: not geometry we collide with or render.
  }
  if (m.triangles.empty()) {
    throw std::runtime_error("OBJ file '" + path + "' contains no faces");
  }
  return m;
}

TriangleMesh make_box(const Eigen::Vector3f& min, const Eigen::Vector3f& max) {
  TriangleMesh m;
  // Corner k has x = bit 0, y = bit 1, z = bit 2 (0 -> min, 1 -> max).
  for (int k = 0; k < 8; ++k) {
    m.vertices.emplace_back((k & 1) ? max.x() : min.x(), (k & 2) ? max.y() : min.y(),
                            (k & 4) ? max.z() : min.z());
  }
  // Each face as a quad counter-clockwise seen from outside, split along its first diagonal.
  constexpr int kQuads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : kQuads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

TriangleMesh make_cylinder(float radius_m, float z0_m, float z1_m, int segments) {
  check_segments(segments);
  const Ring ring = regular_ring(radius_m, segments);
  return loft({ring, ring}, {z0_m, z1_m});
}

TriangleMesh make_cone(float radius_m, float z0_m, float z1_m, int segments) {
  check_segments(segments);
  TriangleMesh m;
  for (const Eigen::Vector2f& xy : regular_ring(radius_m, segments)) {
    m.vertices.emplace_back(xy.x(), xy.y(), z0_m);
  }
  const int base = segments, apex = segments + 1;
  m.vertices.emplace_back(0.0f, 0.0f, z0_m);
  m.vertices.emplace_back(0.0f, 0.0f, z1_m);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    m.triangles.emplace_back(base, j, i);
    m.triangles.emplace_back(i, j, apex);
  }
  return m;
}

}  // namespace navrl::sim

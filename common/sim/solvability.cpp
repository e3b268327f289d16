#include "sim/solvability.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>
#include <utility>

#include "sim/scene.h"

namespace navrl::sim {
namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Exact (grid-free) test that the body can fly the segment a-b: samples every kStep_m, each
// with the cylinder grown by half a step so that the sampled cylinders cover the swept one.
constexpr double kStep_m = 0.01;

bool body_fits(const WorldLayout& l, const TriangleMesh& obstacles_W, const CollisionBody& body,
               const Eigen::Vector3d& p, double grow_m) {
  const double r = body.horizontal_circumradius_m() + grow_m;
  const double h = 0.5 * body.height_m + grow_m;
  const bool inside_bounds = 0.5 * l.size_x_m - std::abs(p.x()) >= r &&
                             0.5 * l.size_y_m - std::abs(p.y()) >= r && p.z() >= h &&
                             p.z() <= l.height_m;
  return inside_bounds && !cylinder_touches(obstacles_W, p, r, h);
}

// The box around the segment a-b grown by the cylinder (radius r, half-height h).
Eigen::AlignedBox3d swept_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r,
                              double h) {
  const Eigen::Vector3d grow(r, r, h);
  return Eigen::AlignedBox3d(a.cwiseMin(b) - grow, a.cwiseMax(b) + grow);
}

bool segment_fits(const WorldLayout& l, const TriangleMesh& obstacles_W, const CollisionBody& body,
                  const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double grow = 0.5 * kStep_m;
  const TriangleMesh near =
      crop(obstacles_W,
           swept_box(a, b, body.horizontal_circumradius_m() + grow, 0.5 * body.height_m + grow));
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / kStep_m)));
  for (int k = 0; k <= n; ++k) {
    if (!body_fits(l, near, body, a + (b - a) * (static_cast<double>(k) / n), grow)) {
      return false;
    }
  }
  return true;
}

// The free cells among the 8 whose centres surround p (the corners of the cell-sized cube
// around it) that p can be joined to by an exactly checked segment, each with the length of
// that segment.
std::vector<std::pair<int, float>> connections(const OccupancyGrid& g, const WorldLayout& l,
                                               const TriangleMesh& obstacles_W,
                                               const CollisionBody& body,
                                               const Eigen::Vector3d& p) {
  std::vector<std::pair<int, float>> out;
  const std::optional<int> own = g.cell_of(p);
  if (!own) return out;
  // The lower corner of the surrounding cube: the own cell, minus one along each axis where p
  // lies in the lower half of its cell.
  Eigen::Vector3i lo = g.cell(*own);
  const Eigen::Vector3d offset = p - g.centre(*own);
  for (int k = 0; k < 3; ++k) lo[k] -= offset[k] < 0 ? 1 : 0;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3i n =
        lo + Eigen::Vector3i(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
    if ((n.array() < 0).any() || n.x() >= g.nx() || n.y() >= g.ny() || n.z() >= g.nz()) continue;
    const int i = g.index(n.x(), n.y(), n.z());
    if (!g.blocked(i) && segment_fits(l, obstacles_W, body, p, g.centre(i))) {
      out.emplace_back(i, static_cast<float>((g.centre(i) - p).norm()));
    }
  }
  return out;
}

struct SearchResult {
  std::vector<int> cells;  // start to goal; empty: no path
  std::size_t expanded = 0;
};

// A* over the 26-neighbourhood with Euclidean step costs. The heuristic is the exact cost of
// the obstacle-free 26-connected grid (the 3-D "octile" distance: sqrt(3) per diagonal step
// in all three axes, sqrt(2) in two, 1 in one), which is consistent and much tighter than the
// Euclidean distance, and ties go to the deeper cell: together they keep the expansions near
// the path length in open worlds. Every boundary cell is blocked (sim/occupancy.cpp), so the
// neighbours of a free cell are index offsets that never leave the grid.
// Multi-source, multi-goal: `starts` are entered at their given cost (the leg from the spawn),
// and the search ends at a virtual node (index n) reached from each of `goals` over its leg
// to the goal point. The heuristic of a cell is the exact obstacle-free cost to the goal point
// through the best goal cell, min over goal cells of (octile distance + leg): consistent,
// because the octile distance is a metric of the grid's step costs, and computed once per
// cell touched.
SearchResult astar(const OccupancyGrid& g, const std::vector<std::pair<int, float>>& starts,
                   const std::vector<std::pair<int, float>>& goals) {
  SearchResult r;
  const std::size_t n = g.size();
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::vector<float> cost(n + 1, kInf);
  std::vector<int> parent(n + 1, -1);
  std::vector<std::uint8_t> closed(n + 1, 0);
  std::vector<float> goal_leg(n, -1.0f);  // >= 0: a goal cell, with its leg's length
  for (const auto& [cell, leg] : goals) goal_leg[static_cast<std::size_t>(cell)] = leg;
  const int virtual_goal = static_cast<int>(n);
  const float res = static_cast<float>(g.resolution_m());
  const float kS2 = std::sqrt(2.0f), kS3 = std::sqrt(3.0f);
  struct Step {
    int offset;
    float length;
  };
  std::vector<Step> steps;
  for (int dz = -1; dz <= 1; ++dz) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int k = std::abs(dx) + std::abs(dy) + std::abs(dz);
        if (k == 0) continue;
        steps.push_back(
            {(dz * g.ny() + dy) * g.nx() + dx, res * (k == 1 ? 1.0f : (k == 2 ? kS2 : kS3))});
      }
    }
  }
  std::vector<std::pair<Eigen::Vector3i, float>> goal_cells;
  for (const auto& [cell, leg] : goals) goal_cells.emplace_back(g.cell(cell), leg);
  auto octile = [&](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    Eigen::Vector3i d = (a - b).cwiseAbs();
    std::sort(d.data(), d.data() + 3);  // d0 <= d1 <= d2
    return res * (kS3 * d[0] + kS2 * (d[1] - d[0]) + (d[2] - d[1]));
  };
  std::vector<float> h_cache(n, -1.0f);
  auto heuristic = [&](int i) {
    if (i == virtual_goal) return 0.0f;
    float& h = h_cache[static_cast<std::size_t>(i)];
    if (h < 0) {
      const Eigen::Vector3i c = g.cell(i);
      h = kInf;
      for (const auto& [gc, leg] : goal_cells) h = std::min(h, octile(c, gc) + leg);
    }
    return h;
  };
  struct Entry {
    float f, g;
    int cell;
    // std::priority_queue pops the largest: the smallest f first, then the largest g.
    bool operator<(const Entry& o) const { return f != o.f ? f > o.f : g < o.g; }
  };
  std::priority_queue<Entry> open;
  for (const auto& [cell, leg] : starts) {
    if (leg < cost[static_cast<std::size_t>(cell)]) {
      cost[static_cast<std::size_t>(cell)] = leg;
      open.push({leg + heuristic(cell), leg, cell});
    }
  }
  while (!open.empty()) {
    const int i = open.top().cell;
    open.pop();
    if (closed[static_cast<std::size_t>(i)]) continue;  // a stale, longer entry
    closed[static_cast<std::size_t>(i)] = 1;
    ++r.expanded;
    if (i == virtual_goal) break;
    const float ci = cost[static_cast<std::size_t>(i)];
    if (const float leg = goal_leg[static_cast<std::size_t>(i)]; leg >= 0 && ci + leg < cost[n]) {
      cost[n] = ci + leg;
      parent[n] = i;
      open.push({ci + leg, ci + leg, virtual_goal});
    }
    for (const Step& s : steps) {
      const int j = i + s.offset;
      if (g.blocked(j) || closed[static_cast<std::size_t>(j)]) continue;
      const float cj = ci + s.length;
      if (cj < cost[static_cast<std::size_t>(j)]) {
        cost[static_cast<std::size_t>(j)] = cj;
        parent[static_cast<std::size_t>(j)] = i;
        open.push({cj + heuristic(j), cj, j});
      }
    }
  }
  if (!closed[n]) return r;
  for (int i = parent[n]; i >= 0; i = parent[static_cast<std::size_t>(i)]) r.cells.push_back(i);
  std::reverse(r.cells.begin(), r.cells.end());
  return r;
}

// Drops the waypoints a line of sight through free cells can skip. Consecutive cells stay
// joinable even where the DDA would graze a blocked corner cell: a 26-neighbour step is safe
// by the grid's construction (sim/occupancy.h).
std::vector<Eigen::Vector3d> shorten(const OccupancyGrid& g, const std::vector<int>& cells) {
  std::vector<Eigen::Vector3d> out{g.centre(cells.front())};
  std::size_t anchor = 0;
  for (std::size_t i = 1; i + 1 < cells.size(); ++i) {
    if (!g.segment_free(g.centre(cells[anchor]), g.centre(cells[i + 1]))) {
      out.push_back(g.centre(cells[i]));
      anchor = i;
    }
  }
  if (cells.size() > 1) out.push_back(g.centre(cells.back()));
  return out;
}

// The spawn and the goal sit off the grid's centres: join each straight to the farthest
// waypoint an exactly checked segment reaches, dropping the cell centres between.
void pull_ends(const WorldLayout& l, const TriangleMesh& obstacles_W, const CollisionBody& body,
               std::vector<Eigen::Vector3d>& path) {
  for (std::size_t k = path.size() - 1; k >= 2; --k) {
    if (segment_fits(l, obstacles_W, body, path.front(), path[k])) {
      path.erase(path.begin() + 1, path.begin() + static_cast<long>(k));
      break;
    }
  }
  for (std::size_t k = 0; k + 2 < path.size(); ++k) {
    if (segment_fits(l, obstacles_W, body, path[k], path.back())) {
      path.erase(path.begin() + static_cast<long>(k) + 1, path.end() - 1);
      break;
    }
  }
}

}  // namespace

bool straight_line_blocked(const WorldLayout& layout, const TriangleMesh& obstacles_W,
                           const CollisionBody& body) {
  // A point found touching is a real touch, so no growth here (unlike segment_fits).
  // Pieces of ~0.5 m, each against the triangles near it only.
  constexpr double kLineStep_m = 0.02;
  constexpr int kStepsPerPiece = 25;
  const Eigen::Vector3d a = layout.p_WB_spawn, b = layout.p_WG;
  const double r = body.horizontal_inradius_m(), h = 0.5 * body.height_m;
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / kLineStep_m)));
  auto point = [&](int k) { return Eigen::Vector3d(a + (b - a) * (static_cast<double>(k) / n)); };
  for (int k0 = 0; k0 <= n; k0 += kStepsPerPiece) {
    const int k1 = std::min(n, k0 + kStepsPerPiece);
    const TriangleMesh near = crop(obstacles_W, swept_box(point(k0), point(k1), r, h));
    if (near.triangles.empty()) continue;
    for (int k = k0; k <= k1; ++k) {
      if (cylinder_touches(near, point(k), r, h)) return true;
    }
  }
  return false;
}

SolvabilityReport check_solvable(const WorldLayout& layout, const CollisionBody& body,
                                 const SolvabilityParams& params) {
  SolvabilityReport rep;
  const TriangleMesh obstacles_W = build_obstacle_mesh(layout);
  auto t0 = std::chrono::steady_clock::now();
  const OccupancyGrid grid(layout, obstacles_W, body, params.resolution_m);
  rep.grid_ms = ms_since(t0);
  rep.cells = grid.size();
  rep.blocked_cells = grid.blocked_count();
  if (params.straight_line)
    rep.straight_line_blocked = straight_line_blocked(layout, obstacles_W, body);

  t0 = std::chrono::steady_clock::now();
  const auto finish = [&](const std::string& reason) {
    rep.reason = reason;
    rep.search_ms = ms_since(t0);
    return rep;
  };
  for (const auto& [name, p] : {std::pair<const char*, Eigen::Vector3d>{"spawn", layout.p_WB_spawn},
                                {"goal", layout.p_WG}}) {
    if (inside_solid(obstacles_W, p)) return finish(std::string(name) + " is inside an obstacle");
  }
  const auto starts = connections(grid, layout, obstacles_W, body, layout.p_WB_spawn);
  if (starts.empty()) {
    return finish("the body does not fit at the spawn (an obstacle or wall is too close)");
  }
  const auto goals = connections(grid, layout, obstacles_W, body, layout.p_WG);
  if (goals.empty()) {
    return finish("the body does not fit at the goal (an obstacle or wall is too close)");
  }
  const SearchResult found = astar(grid, starts, goals);
  rep.expanded_cells = found.expanded;
  if (found.cells.empty()) return finish("no collision-free path from spawn to goal");

  std::vector<Eigen::Vector3d> waypoints;
  if (params.shorten) {
    waypoints = shorten(grid, found.cells);
  } else {
    for (int c : found.cells) waypoints.push_back(grid.centre(c));
  }
  rep.path_W.push_back(layout.p_WB_spawn);
  rep.path_W.insert(rep.path_W.end(), waypoints.begin(), waypoints.end());
  rep.path_W.push_back(layout.p_WG);
  if (params.shorten) pull_ends(layout, obstacles_W, body, rep.path_W);
  rep.shortest_path_m = 0;
  for (std::size_t k = 1; k < rep.path_W.size(); ++k) {
    rep.shortest_path_m += (rep.path_W[k] - rep.path_W[k - 1]).norm();
  }
  rep.solvable = true;
  return finish("");
}

bool quick_solvable(const WorldLayout& layout, const CollisionBody& body,
                    const SolvabilityParams& check) {
  // The 2-D column search settles almost every ceiling-height world in ~1 ms; only the rest
  // (a way over, under or through something) pay for the 3-D search.
  if (column_path_exists(layout, build_obstacle_mesh(layout), body, check.resolution_m)) {
    return true;
  }
  SolvabilityParams fast = check;
  fast.shorten = false;
  fast.straight_line = false;
  return check_solvable(layout, body, fast).solvable;
}

GeneratedWorld generate_solvable_level(int level, std::mt19937_64& rng,
                                       const CurriculumParams& params, const CollisionBody& body,
                                       const SolvabilityParams& check, int max_attempts) {
  GeneratedWorld w;
  for (int attempt = 0; attempt < max_attempts; ++attempt) {
    w.layout = generate_level(level, rng, params);
    if (quick_solvable(w.layout, body, check)) return w;
    ++w.regenerations;
  }
  throw std::runtime_error("generate_solvable_level: no solvable world of level " +
                           std::to_string(level) + " in " + std::to_string(max_attempts) +
                           " draws (check sim.body_*_m and the level's obstacle sizes)");
}

}  // namespace navrl::sim

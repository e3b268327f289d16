#include "actors/ceres_planner.h"

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "sim/observation_layout.h"
#include "sim/quadrotor.h"

namespace navrl::actors {
namespace {

using Field = ceres::BiCubicInterpolator<ceres::Grid2D<double, 1>>;

// The horizon's residuals for one command sequence c[3 H] (u, w, r per step, in m/s and
// rad/s) from the drone's current state; see ceres_planner.h for the terms.
struct HorizonCost {
  int horizon = 10;
  double dt = 0.2;
  double start[7] = {0, 0, 0, 0, 0, 0, 0};  // x y z yaw u w r, goal frame
  double lag[3] = {0, 0, 0};                // exp(-dt / tau) per axis
  double previous[3] = {0, 0, 0};           // the command flown last step
  double limit[3] = {1, 1, 1};
  double sqrt_w_goal = 1, sqrt_w_clear = 1, sqrt_w_smooth = 1, sqrt_w_terminal = 1;
  double clearance_m = 0.9;
  const Field* field = nullptr;
  double grid_x0 = 0, grid_y0 = 0, cell_m = 0.1;  // centre of cell (0, 0) in G [m]

  int residuals() const { return 5 * horizon + 1; }

  template <typename T>
  static T soft_l1_root(const T& d2) {  // sqrt(2 (sqrt(1 + d^2) - 1)): ~sqrt(2 d) far away
    using std::sqrt;
    return sqrt(2.0 * (sqrt(1.0 + d2) - 1.0) + 1e-9);
  }

  template <typename T>
  bool operator()(T const* const* params, T* res) const {
    using std::cos;
    using std::sin;
    const T* c = params[0];
    T x(start[0]), y(start[1]), z(start[2]), yaw(start[3]);
    T v[3] = {T(start[4]), T(start[5]), T(start[6])};
    int i = 0;
    T d2(0);
    for (int k = 0; k < horizon; ++k) {
      T mean[3];
      for (int a = 0; a < 3; ++a) {
        const T cmd = c[3 * k + a];
        const T next = cmd + (v[a] - cmd) * lag[a];
        mean[a] = 0.5 * (v[a] + next);
        v[a] = next;
      }
      const T yaw_mid = yaw + 0.5 * dt * mean[2];
      x += dt * mean[0] * cos(yaw_mid);
      y += dt * mean[0] * sin(yaw_mid);
      z += dt * mean[1];
      yaw += dt * mean[2];
      d2 = x * x + y * y + z * z;
      res[i++] = sqrt_w_goal * soft_l1_root(d2);
      T dist;
      field->Evaluate((y - grid_y0) / cell_m, (x - grid_x0) / cell_m, &dist);
      const T short_by = clearance_m - dist * cell_m;
      res[i++] = short_by > T(0) ? sqrt_w_clear * short_by : T(0);
      for (int a = 0; a < 3; ++a) {
        const T before = k == 0 ? T(previous[a]) : c[3 * (k - 1) + a];
        res[i++] = sqrt_w_smooth * (c[3 * k + a] - before) / limit[a];
      }
    }
    res[i++] = sqrt_w_terminal * soft_l1_root(d2);
    return true;
  }
};

class CeresPlanner : public EvalController {
 public:
  CeresPlanner(const EnvParams& env, const PlannerConfig& cfg) : env_(env), cfg_(cfg) {
    limit_[0] = env.action_scale.u_max_mps;
    limit_[1] = env.action_scale.w_max_mps;
    limit_[2] = env.action_scale.r_max_radps;
    cells_ = std::max(8, static_cast<int>(std::lround(cfg.grid_size_m / cfg.grid_cell_m)));
    stride_ = std::max(1, env.camera.width / 64);
    for (int r = 0; r < env.camera.height; r += stride_) {
      for (int c = 0; c < env.camera.width; c += stride_) {
        pixels_.push_back(r * env.camera.width + c);
        rays_.push_back(env.camera.ray_C(r, c));
      }
    }
  }

  void observe(const EnvView* views, int n) override { views_.assign(views, views + n); }

  void act(const float* state, const float* depth, int n, float* actions) override {
    const std::size_t px = static_cast<std::size_t>(env_.camera.width) * env_.camera.height;
    for (int i = 0; i < n; ++i) {
      const EnvView view = i < static_cast<int>(views_.size()) ? views_[static_cast<std::size_t>(i)]
                                                               : EnvView{i, false, 1.0};
      Slot& slot = slots_[view.slot];
      if (view.episode_start) slot = Slot{};
      plan(state + i * kStateDim, depth + static_cast<std::size_t>(i) * px, view.position_scale,
           slot, actions + i * kActionDim);
    }
  }

 private:
  struct Slot {
    std::deque<std::vector<Eigen::Vector3f>> frames;  // obstacle points in G
    std::vector<double> solution;                     // last step's commands, 3 per step
    double flown[3] = {0, 0, 0};
  };

  void plan(const float* s, const float* depth, double scale, Slot& slot, float* action) {
    const Eigen::Quaterniond q =
        Eigen::Quaterniond(s[6], s[7], s[8], s[9]).normalized();  // q_GB = q_WB
    const Eigen::Matrix3d R = q.toRotationMatrix();
    const Eigen::Vector3d p = R * (Eigen::Vector3d(s[0], s[1], s[2]) * scale);  // drone in G
    const Eigen::Vector3d v_W = R * Eigen::Vector3d(s[3], s[4], s[5]);
    const double yaw = sim::heading_of(q);

    // 1. This image's points in G, into the memory.
    std::vector<Eigen::Vector3f> pts;
    pts.reserve(pixels_.size());
    const Eigen::Matrix3d R_BC = env_.mount.q_BC().toRotationMatrix();
    for (std::size_t k = 0; k < pixels_.size(); ++k) {
      const float d = depth[pixels_[k]];
      if (d >= 1.0f) continue;  // no return
      const double z =
          std::max(static_cast<double>(d) * env_.camera.max_range_m, env_.camera.min_range_m);
      const Eigen::Vector3d p_C = rays_[k] * (z / rays_[k].x());
      pts.push_back((p + R * (env_.mount.p_BC + R_BC * p_C)).cast<float>());
    }
    slot.frames.push_back(std::move(pts));
    while (static_cast<int>(slot.frames.size()) > cfg_.memory_frames) slot.frames.pop_front();

    // 2. Distance field around the drone from the points near its height.
    const double half = 0.5 * cells_ * cfg_.grid_cell_m;
    const double x0 = p.x() - half + 0.5 * cfg_.grid_cell_m;
    const double y0 = p.y() - half + 0.5 * cfg_.grid_cell_m;
    cv::Mat free(cells_, cells_, CV_8U, cv::Scalar(255));
    for (const auto& frame : slot.frames) {
      for (const Eigen::Vector3f& o : frame) {
        if (std::abs(o.z() - p.z()) > cfg_.band_m) continue;
        const int col = static_cast<int>(std::lround((o.x() - x0) / cfg_.grid_cell_m));
        const int row = static_cast<int>(std::lround((o.y() - y0) / cfg_.grid_cell_m));
        if (row >= 0 && row < cells_ && col >= 0 && col < cells_)
          free.at<std::uint8_t>(row, col) = 0;
      }
    }
    cv::Mat dist;
    cv::distanceTransform(free, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    const double cap = (cfg_.clearance_m + 1.0) / cfg_.grid_cell_m;  // [cells]
    field_values_.resize(static_cast<std::size_t>(cells_) * cells_);
    for (int r = 0; r < cells_; ++r) {
      const float* row = dist.ptr<float>(r);
      for (int c = 0; c < cells_; ++c)
        field_values_[static_cast<std::size_t>(r) * cells_ + c] = std::min<double>(row[c], cap);
    }
    const ceres::Grid2D<double, 1> grid(field_values_.data(), 0, cells_, 0, cells_);
    const Field field(grid);

    // 3. The horizon.
    const int H = cfg_.horizon_steps;
    HorizonCost cost;
    cost.horizon = H;
    cost.dt = env_.physics.step_s();
    cost.start[0] = p.x();
    cost.start[1] = p.y();
    cost.start[2] = p.z();
    cost.start[3] = yaw;
    cost.start[4] = v_W.x() * std::cos(yaw) + v_W.y() * std::sin(yaw);
    cost.start[5] = v_W.z();
    cost.start[6] = s[12];
    const double tau[3] = {cfg_.tau_u_s, cfg_.tau_w_s, cfg_.tau_r_s};
    for (int a = 0; a < 3; ++a) {
      cost.lag[a] = std::exp(-cost.dt / tau[a]);
      cost.previous[a] = slot.flown[a];
      cost.limit[a] = limit_[a];
    }
    cost.sqrt_w_goal = std::sqrt(cfg_.w_goal);
    cost.sqrt_w_clear = std::sqrt(cfg_.w_clearance);
    cost.sqrt_w_smooth = std::sqrt(cfg_.w_smooth);
    cost.sqrt_w_terminal = std::sqrt(cfg_.w_terminal);
    cost.clearance_m = cfg_.clearance_m;
    cost.field = &field;
    cost.grid_x0 = x0;
    cost.grid_y0 = y0;
    cost.cell_m = cfg_.grid_cell_m;

    std::vector<std::vector<double>> starts;
    if (!slot.solution.empty()) {  // warm start: shifted by one step
      std::vector<double> w(slot.solution.begin() + 3, slot.solution.end());
      w.insert(w.end(), slot.solution.end() - 3, slot.solution.end());
      starts.push_back(std::move(w));
    }
    // Straight at the goal, then arcs to the left and to the right.
    const Eigen::Vector3d to_goal_B = -(Eigen::Vector3d(s[0], s[1], s[2]) * scale);
    const double bearing = std::atan2(to_goal_B.y(), to_goal_B.x());
    const double climb = std::clamp(to_goal_B.z(), -limit_[1], limit_[1]);
    for (double turn : {std::clamp(bearing, -1.0, 1.0), 0.8, -0.8}) {
      std::vector<double> g;
      for (int k = 0; k < H; ++k) {
        g.insert(g.end(), {0.6 * limit_[0], climb, k < H / 2 ? turn * limit_[2] : 0.0});
      }
      starts.push_back(std::move(g));
    }
    starts.resize(std::min<std::size_t>(starts.size(), static_cast<std::size_t>(cfg_.starts)));

    double best_cost = std::numeric_limits<double>::infinity();
    std::vector<double> best;
    for (std::vector<double>& c : starts) {
      ceres::Problem::Options po;
      po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
      ceres::Problem problem(po);
      ceres::DynamicAutoDiffCostFunction<HorizonCost, 10> fn(new HorizonCost(cost));
      fn.AddParameterBlock(3 * H);
      fn.SetNumResiduals(cost.residuals());
      problem.AddResidualBlock(&fn, nullptr, c.data());
      for (int k = 0; k < H; ++k) {
        const double lo[3] = {-0.5 * limit_[0], -limit_[1], -limit_[2]};
        for (int a = 0; a < 3; ++a) {
          c[3 * k + a] = std::clamp(c[3 * k + a], lo[a], limit_[a]);
          problem.SetParameterLowerBound(c.data(), 3 * k + a, lo[a]);
          problem.SetParameterUpperBound(c.data(), 3 * k + a, limit_[a]);
        }
      }
      ceres::Solver::Options so;
      so.linear_solver_type = ceres::DENSE_QR;
      so.max_num_iterations = cfg_.max_iterations;
      so.logging_type = ceres::SILENT;
      so.num_threads = 1;
      ceres::Solver::Summary summary;
      ceres::Solve(so, &problem, &summary);
      if (summary.IsSolutionUsable() && summary.final_cost < best_cost) {
        best_cost = summary.final_cost;
        best = c;
      }
    }
    if (best.empty()) best = starts.back();  // cannot happen with a finite cost; be safe
    slot.solution = best;
    for (int a = 0; a < 3; ++a) {
      slot.flown[a] = best[static_cast<std::size_t>(a)];
      action[a] =
          static_cast<float>(std::clamp(best[static_cast<std::size_t>(a)] / limit_[a], -1.0, 1.0));
    }
  }

  EnvParams env_;
  PlannerConfig cfg_;
  double limit_[3] = {1, 1, 1};
  int cells_ = 160, stride_ = 2;
  std::vector<int> pixels_;
  std::vector<Eigen::Vector3d> rays_;
  std::vector<EnvView> views_;
  std::map<int, Slot> slots_;
  std::vector<double> field_values_;
};

}  // namespace

std::unique_ptr<EvalController> make_ceres_planner(const EnvParams& env,
                                                   const PlannerConfig& config) {
  return std::make_unique<CeresPlanner>(env, config);
}

}  // namespace navrl::actors

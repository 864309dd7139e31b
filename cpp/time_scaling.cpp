#include "time_scaling.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <boost/fusion/container/vector.hpp>
#include <pinocchio/multibody/joint/joints.hpp>
#include <pinocchio/multibody/visitor.hpp>

namespace flyswatter {
namespace {

// One of the three inverse dynamics at a grid point: its (v, a) and RNEA's quantities,
// per joint. A lane whose v is an earlier lane's (`same_velocity`) takes that lane's
// velocity terms: the same operations on the same numbers, done once.
struct Lane {
  const double* v = nullptr;
  const double* a = nullptr;
  const Lane* same_velocity = nullptr;
  std::vector<pinocchio::Motion> velocity, bias, acceleration;  // bias: v_i ^ (S v_i)
  std::vector<pinocchio::Force> momentum, gyroscopic, force;    // gyroscopic: v_i x* (I v_i)
  Eigen::VectorXd tau;
};
using Lanes = std::array<Lane, 3>;
using ConstRow = Eigen::Map<const Eigen::VectorXd>;

// Pinocchio's RNEA forward step (rnea.hxx: RneaForwardStep) for the three lanes at once:
// the joint's placement is computed once from q, then each lane's velocity, acceleration
// and forces with Pinocchio's own operations in its order, as three rnea() calls would.
struct ForwardStep : pinocchio::fusion::JointUnaryVisitorBase<ForwardStep> {
  typedef boost::fusion::vector<const pinocchio::Model&, pinocchio::Data&, const ConstRow&,
                                Lanes&>
      ArgsType;

  template <typename JointModel>
  static void algo(const pinocchio::JointModelBase<JointModel>& jmodel,
                   pinocchio::JointDataBase<typename JointModel::JointDataDerived>& jdata,
                   const pinocchio::Model& model, pinocchio::Data& data, const ConstRow& q,
                   Lanes& lanes) {
    const pinocchio::JointIndex i = jmodel.id();
    const pinocchio::JointIndex parent = model.parents[i];
    jmodel.calc(jdata.derived(), q.derived());
    data.liMi[i] = model.jointPlacements[i] * jdata.M();
    const auto nv = static_cast<Eigen::Index>(model.nv);
    for (Lane& lane : lanes) {
      if (lane.same_velocity != nullptr) {
        const Lane& same = *lane.same_velocity;
        lane.velocity[i] = same.velocity[i];
        lane.bias[i] = same.bias[i];
        lane.gyroscopic[i] = same.gyroscopic[i];
      } else {
        // the joint's own velocity, S v_i: what calc(q, v) puts in jdata.v()
        const auto joint_v = jdata.S() * jmodel.JointMappedVelocitySelector(ConstRow(lane.v, nv));
        lane.velocity[i] = joint_v;
        if (parent > 0) lane.velocity[i] += data.liMi[i].actInv(lane.velocity[parent]);
        lane.bias[i] = lane.velocity[i] ^ joint_v;
        model.inertias[i].__mult__(lane.velocity[i], lane.momentum[i]);
        lane.gyroscopic[i] = lane.velocity[i].cross(lane.momentum[i]);
      }
      lane.acceleration[i] = jdata.c() + lane.bias[i];
      lane.acceleration[i] += jdata.S() * jmodel.JointMappedVelocitySelector(ConstRow(lane.a, nv));
      lane.acceleration[i] += data.liMi[i].actInv(lane.acceleration[parent]);
      model.inertias[i].__mult__(lane.acceleration[i], lane.force[i]);
      lane.force[i] += lane.gyroscopic[i];
    }
  }
};

// Pinocchio's RNEA backward step (RneaBackwardStep) for the three lanes.
struct BackwardStep : pinocchio::fusion::JointUnaryVisitorBase<BackwardStep> {
  typedef boost::fusion::vector<const pinocchio::Model&, pinocchio::Data&, Lanes&> ArgsType;

  template <typename JointModel>
  static void algo(const pinocchio::JointModelBase<JointModel>& jmodel,
                   pinocchio::JointDataBase<typename JointModel::JointDataDerived>& jdata,
                   const pinocchio::Model& model, pinocchio::Data& data, Lanes& lanes) {
    const pinocchio::JointIndex i = jmodel.id();
    const pinocchio::JointIndex parent = model.parents[i];
    for (Lane& lane : lanes) {
      jmodel.JointMappedVelocitySelector(lane.tau) += jdata.S().transpose() * lane.force[i];
      if (parent > 0) lane.force[parent] += data.liMi[i].act(lane.force[i]);
    }
  }
};

// The motors' torques of the three lanes at q, each as InverseDynamics::torques computes
// it (rnea() plus damping * v), into out[k] (nv each).
void three_torques(const pinocchio::Model& model, pinocchio::Data& data,
                   const Eigen::VectorXd& damping, const double* q, Lanes& lanes,
                   const std::array<double*, 3>& out) {
  const auto nv = static_cast<Eigen::Index>(model.nv);
  for (Lane& lane : lanes) {
    lane.tau.setZero(nv);
    lane.velocity[0].setZero();
    lane.acceleration[0] = -model.gravity;
  }
  const ConstRow configuration(q, nv);
  const ForwardStep::ArgsType forward(model, data, configuration, lanes);
  for (pinocchio::JointIndex i = 1; i < static_cast<pinocchio::JointIndex>(model.njoints); ++i) {
    ForwardStep::run(model.joints[i], data.joints[i], forward);
  }
  const BackwardStep::ArgsType backward(model, data, lanes);
  for (auto i = static_cast<pinocchio::JointIndex>(model.njoints) - 1; i > 0; --i) {
    BackwardStep::run(model.joints[i], data.joints[i], backward);
  }
  for (std::size_t k = 0; k < lanes.size(); ++k) {
    Lane& lane = lanes[k];
    const ConstRow v(lane.v, nv), a(lane.a, nv);
    lane.tau.array() += model.armature.array() * a.array();
    Eigen::Map<Eigen::VectorXd>(out[k], nv) = lane.tau + damping.cwiseProduct(v);
  }
}

// toppra's Seidel solver (cy_seidel_solverwrapper.pyx): its tolerances, the bounds every
// stage puts on u and x, and the bounds of its one-variable sub-problems
constexpr double kLpTiny = 1e-10;
constexpr double kLpSmall = 1e-8;
constexpr double kVarMin = -100000000.0;
constexpr double kVarMax = 100000000.0;
constexpr double kLpInf = 10000000000.0;
// toppra's algorithm (constants.py): the forward pass's margins and retries
constexpr double kTiny = 1e-8;
constexpr double kSmall = 1e-5;
constexpr int kMaxTries = 10;
// the joint velocity constraint's largest path speed, a single-precision float there as
// are its bounds on s' (_CythonUtils.pyx)
constexpr float kMaxSd = 100000000.0f;
// the controllable sets' objectives: x with a small weight on u
constexpr double kWeight = 1e-9;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Python's max(a, b) and min(a, b): the first argument unless the second is beyond it
double py_max(double a, double b) { return b > a ? b : a; }
double py_min(double a, double b) { return b < a ? b : a; }

struct Lp1d {
  bool feasible = false;
  double x = 0.0;
  int active = 0;
};

// max v0 x subject to a_i x + b_i <= 0 and low <= x <= high (cy_solve_lp1d): rows with
// |a_i| <= kLpTiny are ignored; the first row that binds is the active one (-1, -2: the
// bounds); a direction within kLpTiny of zero, or negative, takes the lower end.
Lp1d solve_lp1d(double v0, std::size_t rows, const double* a, const double* b, double low,
                double high) {
  double cur_min = low, cur_max = high;
  int active_min = -1, active_max = -2;
  for (std::size_t i = 0; i < rows; ++i) {
    if (a[i] > kLpTiny) {
      const double x = -b[i] / a[i];
      if (x < cur_max) {
        cur_max = x;
        active_max = static_cast<int>(i);
      }
    } else if (a[i] < -kLpTiny) {
      const double x = -b[i] / a[i];
      if (x > cur_min) {
        cur_min = x;
        active_min = static_cast<int>(i);
      }
    }
  }
  if (cur_min > cur_max) return {};
  if (std::abs(v0) < kLpTiny || v0 < 0) return {true, cur_min, active_min};
  return {true, cur_max, active_max};
}

}  // namespace

TimeScaling::TimeScaling(InverseDynamics dynamics, Eigen::MatrixX2d velocity,
                         Eigen::MatrixX2d torque)
    : dynamics_(std::move(dynamics)),
      data_(dynamics_.model()),
      velocity_(std::move(velocity)),
      torque_(std::move(torque)) {
  if (velocity_.rows() != dynamics_.nv() || torque_.rows() != dynamics_.nv()) {
    throw std::invalid_argument("the limits must have one row per joint");
  }
  // toppra's JointVelocityConstraint refuses these; its torque constraint takes any
  for (Eigen::Index i = 0; i < velocity_.rows(); ++i) {
    if (!(velocity_(i, 0) < velocity_(i, 1))) {
      throw std::invalid_argument("each joint's lower speed limit must be below its upper one");
    }
  }
  if (!velocity_.allFinite() || !torque_.allFinite()) {
    throw std::invalid_argument("the limits must be finite");
  }
}

void TimeScaling::fill_stages(const double* p, const double* dp, const double* ddp,
                              const double* grid, std::size_t n) {
  const auto nv = static_cast<std::size_t>(dynamics_.nv());
  stages_ = n - 1;
  rows_ = 2 + 4 * nv;
  deltas_.resize(stages_);
  for (std::size_t i = 0; i < stages_; ++i) deltas_[i] = grid[i + 1] - grid[i];

  // the torque along the path is a s'' + b s'^2 + c at each grid point (toppra's
  // JointTorqueConstraint): c = tau(p, 0, 0), a = tau(p, 0, p') - c, b = tau(p, p', p'') - c
  // (the three at each grid point in one pass: its joint placements are computed once)
  const std::size_t size = n * nv;
  std::vector<double> zero(nv, 0.0), c(size), a(size), b(size);
  const pinocchio::Model& model = dynamics_.model();
  Lanes lanes;
  for (Lane& lane : lanes) {
    const auto joints = static_cast<std::size_t>(model.njoints);
    for (auto* motions : {&lane.velocity, &lane.bias, &lane.acceleration}) motions->resize(joints);
    for (auto* forces : {&lane.momentum, &lane.gyroscopic, &lane.force}) forces->resize(joints);
  }
  lanes[1].same_velocity = &lanes[0];  // both at rest
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t row = i * nv;
    lanes[0].v = zero.data(), lanes[0].a = zero.data();
    lanes[1].v = zero.data(), lanes[1].a = dp + row;
    lanes[2].v = dp + row, lanes[2].a = ddp + row;
    three_torques(model, data_, dynamics_.damping(), p + row, lanes,
                  {c.data() + row, a.data() + row, b.data() + row});
  }
  for (std::size_t k = 0; k < size; ++k) {
    a[k] -= c[k];
    b[k] -= c[k];
  }

  a_.assign(n * rows_, 0.0);
  b_.assign(n * rows_, 0.0);
  c_.assign(n * rows_, 0.0);
  low_.resize(2 * n);
  high_.resize(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    double* ai = &a_[i * rows_];
    double* bi = &b_[i * rows_];
    double* ci = &c_[i * rows_];
    // the interpolation discretisation (canlinear_colloc_to_interpolate): the torques at
    // this grid point and at the next one reached with the stage's u, x + 2 delta u; the
    // last point has its own twice. Each joint bounds them from above and from below
    // (F = [I; -I], g = [upper; -lower]), rows 2.. after the two of the next stage.
    for (std::size_t j = 0; j < nv; ++j) {
      const std::size_t here = i * nv + j;
      double a_next = a[here], b_next = b[here], c_next = c[here];
      if (i < stages_) {
        const std::size_t next = here + nv;
        a_next = a[next] + 2 * deltas_[i] * b[next];
        b_next = b[next];
        c_next = c[next];
      }
      const double upper = torque_(static_cast<Eigen::Index>(j), 1);
      const double lower = -torque_(static_cast<Eigen::Index>(j), 0);
      const std::size_t rows[4] = {2 + j, 2 + nv + j, 2 + 2 * nv + j, 2 + 3 * nv + j};
      ai[rows[0]] = a[here], bi[rows[0]] = b[here], ci[rows[0]] = c[here] - upper;
      ai[rows[1]] = -a[here], bi[rows[1]] = -b[here], ci[rows[1]] = -c[here] - lower;
      ai[rows[2]] = a_next, bi[rows[2]] = b_next, ci[rows[2]] = c_next - upper;
      ai[rows[3]] = -a_next, bi[rows[3]] = -b_next, ci[rows[3]] = -c_next - lower;
    }
    // the joint speeds bound x = s'^2 (_create_velocity_constraint), through bounds on s'
    // rounded to single precision at each joint
    float sd_min = -kMaxSd, sd_max = kMaxSd;
    for (std::size_t k = 0; k < nv; ++k) {
      const double slope = dp[i * nv + k];
      const auto row = static_cast<Eigen::Index>(k);
      if (slope > 0) {
        const double up = velocity_(row, 1) / slope, down = velocity_(row, 0) / slope;
        sd_max = static_cast<float>(up <= sd_max ? up : static_cast<double>(sd_max));
        sd_min = static_cast<float>(down >= sd_min ? down : static_cast<double>(sd_min));
      } else if (slope < 0) {
        const double up = velocity_(row, 0) / slope, down = velocity_(row, 1) / slope;
        sd_max = static_cast<float>(up <= sd_max ? up : static_cast<double>(sd_max));
        sd_min = static_cast<float>(down >= sd_min ? down : static_cast<double>(sd_min));
      }
    }
    const float sd_max_squared = sd_max * sd_max;  // squared in single precision, as there
    const double floor = sd_min >= 0.0f ? static_cast<double>(sd_min) : 0.0;
    const double x_low = floor * floor, x_high = static_cast<double>(sd_max_squared);
    // the solver's bounds on u, and on x within them
    low_[2 * i] = kVarMin;
    high_[2 * i] = kVarMax;
    low_[2 * i + 1] = kVarMin > x_low ? kVarMin : x_low;
    high_[2 * i + 1] = kVarMax < x_high ? kVarMax : x_high;
  }
  bx_c_.resize(rows_);
  index_map_.resize(rows_);
  a_1d_.resize(rows_ + 4);
  b_1d_.resize(rows_ + 4);
  active_up_[0] = active_up_[1] = active_down_[0] = active_down_[1] = 0;
}

TimeScaling::Solution TimeScaling::stage(std::size_t i, double g0, double g1, double x_min,
                                         double x_max, double x_next_min, double x_next_max) {
  double low[2] = {low_[2 * i], low_[2 * i + 1]};
  double high[2] = {high_[2 * i], high_[2 * i + 1]};
  if (!std::isnan(x_min)) low[1] = low[1] > x_min ? low[1] : x_min;
  if (!std::isnan(x_max)) high[1] = high[1] < x_max ? high[1] : x_max;
  double* a = &a_[i * rows_];
  double* b = &b_[i * rows_];
  double* c = &c_[i * rows_];
  // rows 0 and 1: x_next_min <= x + 2 delta u <= x_next_max (none at the last grid point)
  a[0] = a[1] = b[0] = b[1] = 0.0;
  c[0] = c[1] = -1.0;
  if (i < stages_) {
    if (!std::isnan(x_next_min)) a[0] = -2 * deltas_[i], b[0] = -1.0, c[0] = x_next_min;
    if (!std::isnan(x_next_max)) a[1] = 2 * deltas_[i], b[1] = 1.0, c[1] = -x_next_max;
  }
  const double v[2] = {-g0, -g1};  // maximised

  // x fixed: the one-variable LP in u (toppra's solve_lp1d, which its TOPPRA enables)
  if (x_min == x_max) {
    for (std::size_t k = 0; k < rows_; ++k) bx_c_[k] = b[k] * x_min + c[k];
    const Lp1d lp = solve_lp1d(v[0], rows_, a, bx_c_.data(), low[0], high[0]);
    if (!lp.feasible) return {};
    (g1 > 0 ? active_up_ : active_down_)[0] = lp.active;
    return {true, lp.x, x_min};
  }

  // Seidel's LP in (u, x) (cy_solve_lp2d), warm-started from the rows that were active at
  // the last solution in the same direction: the "upper" solver for g1 > 0, else the lower
  long* active = g1 > 0 ? active_up_ : active_down_;
  double optimum[2];
  long solution_active[2];
  for (int k = 0; k < 2; ++k) {
    if (low[k] > high[k]) return {};
    const bool upper = v[k] > kLpTiny;
    optimum[k] = upper ? high[k] : low[k];
    solution_active[k] = upper ? -2 - 2 * k : -1 - 2 * k;
  }
  const std::size_t rows = rows_;
  unsigned* order = index_map_.data();
  if (active[0] >= 0 && active[0] < static_cast<long>(rows) && active[1] >= 0 &&
      active[1] < static_cast<long>(rows) && active[0] != active[1]) {
    order[0] = static_cast<unsigned>(active[1]);
    order[1] = static_cast<unsigned>(active[0]);
    std::size_t next = 2;
    for (std::size_t k = 0; k < rows; ++k) {
      if (static_cast<long>(k) != active[0] && static_cast<long>(k) != active[1]) {
        order[next++] = static_cast<unsigned>(k);
      }
    }
  } else {
    for (std::size_t k = 0; k < rows; ++k) order[k] = static_cast<unsigned>(k);
  }
  double* a_1d = a_1d_.data();
  double* b_1d = b_1d_.data();
  for (std::size_t k = 0; k < rows; ++k) {
    const std::size_t r = order[k];
    if (a[r] * optimum[0] + b[r] * optimum[1] + c[r] < kLpTiny) continue;
    // the optimum moves onto this row's line: the 1-D LP along it of the rows before it
    // and the four bounds, from the origin's projection onto it
    solution_active[0] = static_cast<long>(r);
    const double norm = a[r] * a[r] + b[r] * b[r];
    if (norm == 0.0) {
      // Cython's checked division raises there, and so does toppra
      throw std::domain_error("float division by zero (an LP row that bounds neither u nor x)");
    }
    const double origin[2] = {-a[r] * c[r] / norm, -b[r] * c[r] / norm};
    const double tangent[2] = {-b[r], a[r]};
    const double direction = tangent[0] * v[0] + tangent[1] * v[1];
    const std::size_t rows_1d = 4 + k;
    for (std::size_t j = 0; j < rows_1d; ++j) {
      double aj, bj, cj;
      if (j == k) {
        aj = -1, bj = 0, cj = low[0];
      } else if (j == k + 1) {
        aj = 1, bj = 0, cj = -high[0];
      } else if (j == k + 2) {
        aj = 0, bj = -1, cj = low[1];
      } else if (j == k + 3) {
        aj = 0, bj = 1, cj = -high[1];
      } else {
        aj = a[order[j]], bj = b[order[j]], cj = c[order[j]];
      }
      const double denom = tangent[0] * aj + tangent[1] * bj;
      const double offset = cj + origin[1] * bj + origin[0] * aj;
      if (denom > kLpTiny) {
        a_1d[j] = 1.0;
        b_1d[j] = -(-offset / denom);
      } else if (denom < -kLpTiny) {
        a_1d[j] = -1.0;
        b_1d[j] = -offset / denom;
      } else {
        // parallel to this row's line: infeasible if it excludes the line
        if (offset > kLpSmall) return {};
        a_1d[j] = 0;
        b_1d[j] = -1.0;
      }
    }
    const Lp1d lp = solve_lp1d(direction, rows_1d, a_1d, b_1d, -kLpInf, kLpInf);
    if (!lp.feasible) return {};
    optimum[0] = origin[0] + lp.x * tangent[0];
    optimum[1] = origin[1] + lp.x * tangent[1];
    // the other active row; the sub-problem's own bounds (-1, -2) never bind at a solution
    // (toppra counts it a failure if one does)
    if (lp.active < 0) return {};
    const auto at = static_cast<std::size_t>(lp.active);
    solution_active[1] = at < k ? static_cast<long>(order[at]) : -1 - static_cast<long>(at - k);
  }
  active[0] = solution_active[0];
  active[1] = solution_active[1];
  return {true, optimum[0], optimum[1]};
}

bool TimeScaling::speeds(const double* p, const double* dp, const double* ddp,
                         const double* grid, std::size_t n, double x_end, double* speeds) {
  if (n < 2) throw std::invalid_argument("the grid must have at least 2 points");
  fill_stages(p, dp, ddp, grid, n);
  const std::size_t last = stages_;

  // the controllable sets K_i = [lower, upper] of x, backwards from x_end at the end
  std::vector<double> lower(n), upper(n);
  lower[last] = upper[last] = x_end;
  for (std::size_t i = last; i-- > 0;) {
    const Solution top = stage(i, kWeight, -1.0, kNaN, kNaN, lower[i + 1], upper[i + 1]);
    const Solution bottom = stage(i, -kWeight, 1.0, kNaN, kNaN, lower[i + 1], upper[i + 1]);
    lower[i] = bottom.feasible ? bottom.x : kNaN;
    upper[i] = top.feasible ? top.x : kNaN;
    if (lower[i] < 0) lower[i] = 0;
    if (std::isnan(lower[i]) || std::isnan(upper[i])) return false;
  }
  // from rest: x = 0 must be in K_0, to toppra's margin
  const double x_start = 0.0;
  if (x_start + kSmall < lower[0] || upper[0] + kSmall < x_start) return false;

  // the greedy forward pass: the largest u that keeps x controllable; a stage the LP
  // cannot solve (rounding at the edge of K) is retried with x slightly lowered
  std::vector<double> xs(n, 0.0);
  xs[0] = x_start;
  int tries = 0;
  for (std::size_t i = 0; i < last;) {
    const Solution step = stage(i, -2 * deltas_[i], -1.0, xs[i], xs[i], lower[i + 1], upper[i + 1]);
    if (!step.feasible) {
      if (tries >= kMaxTries) return false;
      xs[i] = py_max(xs[i] - kTiny, 0.999 * xs[i]);
      ++tries;
      continue;
    }
    tries = 0;
    double x_next = xs[i] + 2 * deltas_[i] * step.u;
    x_next = py_max(x_next - kTiny, 0.9999 * x_next);
    xs[i + 1] = py_min(upper[i + 1], py_max(lower[i + 1], x_next));
    ++i;
  }
  for (std::size_t i = 0; i < n; ++i) speeds[i] = std::sqrt(xs[i]);
  return true;
}

}  // namespace flyswatter

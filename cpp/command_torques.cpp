#include "command_torques.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

#include <boost/variant/get.hpp>
#include <pinocchio/multibody/joint/joints.hpp>

namespace flyswatter {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTwoPi = 6.283185307179586;
// [rad]: an extremum of sin or cos this close outside a span of angles counts as inside it
// (the multiples of pi/2 are rounded)
constexpr double kAngleSlack = 1e-9;
// The absolute error of std::sin and std::cos, which are not correctly rounded (glibc's err
// by less than one unit in the last place, at most 2^-53 on [-1, 1])
constexpr double kTrigError = 0x1p-50;
// On the ratios: the floating-point RNEA's own rounding, which the bounds of the real
// torques must also cover. Within the bounded speeds and accelerations (CommandTorques'
// kBounded*) no term of the RNEA exceeds some 1e6 N or N m, so that its rounding errors stay
// below 1e-8 N m, and this is 1e-9 of the smallest torque limit (56 N m) and more
constexpr double kRounding = 1e-9;
// States per span of the first bounds, and the longest span that is evaluated rather than
// split: a bound costs as much as several RNEA calls, and shorter spans' bounds are
// tighter (their boxes are smaller)
constexpr std::size_t kFirstSpan = 64;
constexpr std::size_t kLeaf = 16;

// x moved away by at least one unit in the last place (round to nearest errs by half of one):
// |x| 2^-52 is one or two units, and denorm_min moves a zero or an underflow
double below(double x) {
  return x - (std::abs(x) * 0x1p-52 + std::numeric_limits<double>::denorm_min());
}
double above(double x) {
  return x + (std::abs(x) * 0x1p-52 + std::numeric_limits<double>::denorm_min());
}

// A closed interval of reals, its ends rounded outwards by every operation, so that it holds
// the real result of the same operations on any reals in the operands' intervals.
struct Interval {
  double lo = 0.0, hi = 0.0;
};

Interval operator+(Interval a, Interval b) { return {below(a.lo + b.lo), above(a.hi + b.hi)}; }
Interval operator-(Interval a, Interval b) { return {below(a.lo - b.hi), above(a.hi - b.lo)}; }
Interval operator*(double c, Interval a) {
  if (c == 0.0) return {0.0, 0.0};  // exact: the operands are finite
  const double x = c * a.lo, y = c * a.hi;
  return {below(std::min(x, y)), above(std::max(x, y))};
}
Interval operator*(Interval a, Interval b) {
  const double p = a.lo * b.lo, q = a.lo * b.hi, r = a.hi * b.lo, s = a.hi * b.hi;
  return {below(std::min(std::min(p, q), std::min(r, s))),
          above(std::max(std::max(p, q), std::max(r, s)))};
}

// cos over [x.lo, x.hi], shifted by `phase` (sin(x) = cos(x - pi/2)): the ends' values and
// 1 or -1 where a maximum (2 pi k) or minimum (pi + 2 pi k) of the shifted angle lies inside
Interval cosine(Interval x, double phase, bool sine) {
  if (!(x.hi - x.lo < kTwoPi)) return {-1.0, 1.0};
  const double a = sine ? std::sin(x.lo) : std::cos(x.lo);
  const double b = sine ? std::sin(x.hi) : std::cos(x.hi);
  Interval out{std::min(a, b) - kTrigError, std::max(a, b) + kTrigError};
  const double lo = x.lo - phase - kAngleSlack, hi = x.hi - phase + kAngleSlack;
  if (std::ceil(lo / kTwoPi) * kTwoPi <= hi) out.hi = 1.0;
  if (std::ceil((lo - kTwoPi / 2) / kTwoPi) * kTwoPi + kTwoPi / 2 <= hi) out.lo = -1.0;
  return {std::max(out.lo, -1.0), std::min(out.hi, 1.0)};
}

using Vector = std::array<Interval, 3>;

// A spatial motion (linear, angular) or force (force, moment) of intervals.
struct Spatial {
  Vector linear, angular;
};

Vector operator+(const Vector& a, const Vector& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vector operator-(const Vector& a, const Vector& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vector cross(const Vector& a, const Vector& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vector cross(const Eigen::Vector3d& a, const Vector& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vector scaled(const Eigen::Vector3d& a, Interval x) { return {a[0] * x, a[1] * x, a[2] * x}; }
// m v for a matrix of numbers (its transpose for `transposed`); its zeros add nothing and its
// ones multiply nothing (a placement's rotation is often made of them)
Vector times(const Eigen::Matrix3d& m, const Vector& v, bool transposed) {
  Vector out;
  for (int i = 0; i < 3; ++i) {
    bool first = true;
    for (int j = 0; j < 3; ++j) {
      const double entry = transposed ? m(j, i) : m(i, j);
      if (entry == 0.0) continue;
      const Interval term = entry == 1.0 ? v[j] : entry * v[j];
      out[i] = first ? term : out[i] + term;
      first = false;
    }
    if (first) out[i] = Interval{0.0, 0.0};
  }
  return out;
}

// A joint's turn by an angle whose cosine and sine are intervals: about a coordinate axis
// (axis 0, 1 or 2: two coordinates change) or, by Rodrigues' formula, about any unit axis
// (axis -1).
struct Turn {
  int axis = -1;
  Interval c, s;
  std::array<std::array<Interval, 3>, 3> matrix;  // the general case's

  // R v, or R^T v for `transposed`
  Vector apply(const Vector& v, bool transposed) const {
    Vector out;
    if (axis >= 0) {
      // the two other coordinates in cyclic order: R v = (c v_a - s v_b, s v_a + c v_b)
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      out[static_cast<std::size_t>(axis)] = v[static_cast<std::size_t>(axis)];
      const Interval& va = v[static_cast<std::size_t>(a)];
      const Interval& vb = v[static_cast<std::size_t>(b)];
      if (transposed) {
        out[static_cast<std::size_t>(a)] = c * va + s * vb;
        out[static_cast<std::size_t>(b)] = c * vb - s * va;
      } else {
        out[static_cast<std::size_t>(a)] = c * va - s * vb;
        out[static_cast<std::size_t>(b)] = s * va + c * vb;
      }
      return out;
    }
    for (int i = 0; i < 3; ++i) {
      const auto entry = [&](int j) { return transposed ? matrix[j][i] : matrix[i][j]; };
      out[i] = entry(0) * v[0] + entry(1) * v[1] + entry(2) * v[2];
    }
    return out;
  }
};

Interval dot(const Eigen::Vector3d& a, const Vector& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// The turn by an angle of cosine c and sine s about a unit axis: a coordinate axis, or
// Rodrigues' c I + s [u]x + (1 - c) u u^T
Turn turn_about(const Eigen::Vector3d& u, Interval c, Interval s) {
  Turn turn;
  turn.c = c;
  turn.s = s;
  for (int k = 0; k < 3; ++k) {
    if (u == Eigen::Vector3d::Unit(k)) turn.axis = k;
  }
  if (turn.axis >= 0) return turn;
  const Interval versine = Interval{1.0, 1.0} - c;
  const Eigen::Matrix3d skew = (Eigen::Matrix3d() << 0.0, -u[2], u[1], u[2], 0.0, -u[0], -u[1],
                                u[0], 0.0).finished();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      turn.matrix[i][j] = (i == j ? 1.0 : 0.0) * c + skew(i, j) * s + (u[i] * u[j]) * versine;
    }
  }
  return turn;
}

Interval hull(const double* values, std::size_t n, std::size_t stride) {
  Interval out{values[0], values[0]};
  for (std::size_t k = 1; k < n; ++k) {
    out.lo = std::min(out.lo, values[k * stride]);
    out.hi = std::max(out.hi, values[k * stride]);
  }
  return out;
}

bool bounded(const double* values, std::size_t count, double largest) {
  for (std::size_t k = 0; k < count; ++k) {
    if (!(std::abs(values[k]) <= largest)) return false;  // NaN too
  }
  return true;
}

}  // namespace

CommandStates command_states(const Timeline& timeline, double period, std::size_t periods,
                             std::size_t contact, const double* qd_hit) {
  const auto d = static_cast<std::size_t>(timeline.dofs());
  // the configurations at t_k = k period, k = 0..periods (numpy's arange(periods + 1) * dt)
  std::vector<double> times(periods + 1);
  for (std::size_t k = 0; k <= periods; ++k) times[k] = static_cast<double>(k) * period;
  std::vector<double> q((periods + 1) * d), velocity((periods + 1) * d);
  timeline.state(times.data(), periods + 1, q.data(), velocity.data());
  // the commands, periods + 1 rows: each period's average velocity, the hit velocity in the
  // contact's period, at rest after the last
  std::vector<double> commands((periods + 1) * d, 0.0);
  for (std::size_t k = 0; k < periods; ++k) {
    for (std::size_t i = 0; i < d; ++i) {
      commands[k * d + i] = (q[(k + 1) * d + i] - q[k * d + i]) / period;
    }
  }
  std::copy(qd_hit, qd_hit + d, commands.begin() + static_cast<std::ptrdiff_t>(contact * d));
  // the measured rows, at t_1..t_periods
  CommandStates states;
  states.q.assign(q.begin() + static_cast<std::ptrdiff_t>(d), q.end());
  states.qd.assign(commands.begin() + static_cast<std::ptrdiff_t>(d), commands.end());
  states.qdd.resize(periods * d);
  for (std::size_t r = 0; r < periods; ++r) {
    const double step = times[r + 1] - times[r];
    for (std::size_t i = 0; i < d; ++i) {
      states.qdd[r * d + i] = (commands[(r + 1) * d + i] - commands[r * d + i]) / step;
    }
  }
  return states;
}

CommandTorques::CommandTorques(const InverseDynamics& dynamics)
    : dynamics_(dynamics),
      armature_(dynamics.model().armature),
      damping_(dynamics.damping()),
      limits_(dynamics.limits()),
      gravity_(dynamics.model().gravity.linear()) {
  using namespace pinocchio;
  const Model& model = dynamics.model();
  if (!model.gravity.angular().isZero(0.0)) return;  // no bounds: they take linear gravity
  for (JointIndex id = 1; id < static_cast<JointIndex>(model.njoints); ++id) {
    const JointModel& joint = model.joints[id];
    const std::string type = joint.shortname();
    Joint numbers;
    if (type == "JointModelRX") {
      numbers.axis = Eigen::Vector3d::UnitX();
    } else if (type == "JointModelRY") {
      numbers.axis = Eigen::Vector3d::UnitY();
    } else if (type == "JointModelRZ") {
      numbers.axis = Eigen::Vector3d::UnitZ();
    } else if (type == "JointModelRevoluteUnaligned") {
      numbers.axis = boost::get<JointModelRevoluteUnaligned>(joint.toVariant()).axis;
    } else {  // no bounds: every state is evaluated
      joints_.clear();
      return;
    }
    if (joint.idx_v() != static_cast<int>(id) - 1) {  // the velocities in joint order
      joints_.clear();
      return;
    }
    numbers.parent = static_cast<int>(model.parents[id]);
    numbers.rotation = model.jointPlacements[id].rotation();
    numbers.translation = model.jointPlacements[id].translation();
    numbers.mass = model.inertias[id].mass();
    numbers.lever = model.inertias[id].lever();
    numbers.inertia = model.inertias[id].inertia().matrix();
    joints_.push_back(numbers);
  }
}

void CommandTorques::bound(const double* q, const double* qd, const double* qdd, std::size_t n,
                           double* ratios) const {
  const auto nv = static_cast<std::size_t>(this->nv());
  std::fill(ratios, ratios + nv, kInf);
  if (joints_.empty() || n == 0 || !bounded(q, n * nv, kBoundedAngle) ||
      !bounded(qd, n * nv, kBoundedSpeed) || !bounded(qdd, n * nv, kBoundedAcceleration)) {
    return;
  }
  const std::size_t count = joints_.size();
  // index 0 is the universe: at rest, accelerated against gravity (Pinocchio's a_gf[0])
  std::vector<Spatial> v(count + 1), a(count + 1), f(count + 1);
  for (int i = 0; i < 3; ++i) a[0].linear[i] = Interval{-gravity_[i], -gravity_[i]};
  std::vector<Turn> turns(count);
  std::vector<Interval> speeds(count), accelerations(count);
  // forward: each body's velocity and acceleration in its own frame, and the force it takes
  for (std::size_t j = 0; j < count; ++j) {
    const Joint& joint = joints_[j];
    const Interval angle = hull(q + j, n, nv);
    speeds[j] = hull(qd + j, n, nv);
    accelerations[j] = hull(qdd + j, n, nv);
    turns[j] = turn_about(joint.axis, cosine(angle, 0.0, false), cosine(angle, kTwoPi / 4, true));
    // the parent's motion in this joint's frame: the placement's inverse, then the turn's
    const auto inward = [&](const Spatial& m) {
      const Vector w = times(joint.rotation, m.angular, true);
      const Vector u = times(joint.rotation, m.linear - cross(joint.translation, m.angular), true);
      return Spatial{turns[j].apply(u, true), turns[j].apply(w, true)};
    };
    const Spatial parent_v = inward(v[static_cast<std::size_t>(joint.parent)]);
    const Spatial parent_a = inward(a[static_cast<std::size_t>(joint.parent)]);
    const Vector spin = scaled(joint.axis, speeds[j]);  // the joint's own angular velocity
    Spatial& vj = v[j + 1];
    Spatial& aj = a[j + 1];
    vj = {parent_v.linear, parent_v.angular + spin};
    // the parent's velocity crossed with the joint's (the joint's own with itself is zero)
    aj.linear = parent_a.linear + cross(parent_v.linear, spin);
    aj.angular =
        parent_a.angular + cross(parent_v.angular, spin) + scaled(joint.axis, accelerations[j]);
    // f = I a + v x* (I v), Pinocchio's Inertia * motion: m (v - c x w), I_c w + c x that
    const auto inertia_times = [&](const Spatial& m) {
      Spatial out;
      out.linear = m.linear - cross(joint.lever, m.angular);
      for (auto& x : out.linear) x = joint.mass * x;
      out.angular = times(joint.inertia, m.angular, false) + cross(joint.lever, out.linear);
      return out;
    };
    const Spatial h = inertia_times(vj);
    const Spatial ia = inertia_times(aj);
    f[j + 1].linear = ia.linear + cross(vj.angular, h.linear);
    f[j + 1].angular = ia.angular + cross(vj.angular, h.angular) + cross(vj.linear, h.linear);
  }
  // backward: each joint's torque, its body's force carried into its parent's frame
  for (std::size_t j = count; j-- > 0;) {
    const Joint& joint = joints_[j];
    const Spatial& fj = f[j + 1];
    const Interval tau = dot(joint.axis, fj.angular) + armature_[static_cast<Eigen::Index>(j)] *
                                                          accelerations[j] +
                         damping_[static_cast<Eigen::Index>(j)] * speeds[j];
    const double largest = std::max(std::abs(tau.lo), std::abs(tau.hi));
    ratios[j] = above(largest / limits_[static_cast<Eigen::Index>(j)]) + kRounding;
    if (joint.parent > 0) {
      const Vector force = times(joint.rotation, turns[j].apply(fj.linear, false), false);
      const Vector moment = times(joint.rotation, turns[j].apply(fj.angular, false), false) +
                            cross(joint.translation, force);
      Spatial& fp = f[static_cast<std::size_t>(joint.parent)];
      fp.linear = fp.linear + force;
      fp.angular = fp.angular + moment;
    }
  }
  for (std::size_t i = 0; i < nv; ++i) {
    if (!std::isfinite(ratios[i])) ratios[i] = kInf;
  }
}

double CommandTorques::span_bound(const double* q, const double* qd, const double* qdd,
                                  std::size_t n) const {
  std::array<double, 64> ratios{};
  const auto nv = static_cast<std::size_t>(this->nv());
  if (nv > ratios.size()) return kInf;
  bound(q, qd, qdd, n, ratios.data());
  return *std::max_element(ratios.begin(), ratios.begin() + static_cast<std::ptrdiff_t>(nv));
}

CommandPeak CommandTorques::peak(const double* q, const double* qd, const double* qdd,
                                 std::size_t n, double above) {
  const auto nv = static_cast<std::size_t>(this->nv());
  CommandPeak out;
  // (bound, first state, count): the spans still open, the highest bound first
  using Span = std::tuple<double, std::size_t, std::size_t>;
  std::priority_queue<Span> open;
  // a span's own bound; a short one keeps the bound of the span it was split from, which
  // holds for its states too (bounding it would cost about as much as evaluating it)
  const auto push = [&](std::size_t first, std::size_t count, double enclosing) {
    const std::size_t offset = first * nv;
    double bound = enclosing;
    if (count > kLeaf) {
      bound = std::min(bound, span_bound(q + offset, qd + offset, qdd + offset, count));
      ++out.bounded;
    }
    open.emplace(bound, first, count);
  };
  for (std::size_t first = 0; first < n; first += kFirstSpan) {
    push(first, std::min(kFirstSpan, n - first), kInf);
  }
  bool found = false;
  while (!open.empty()) {
    const auto [bound, first, count] = open.top();
    // every state left is in a span whose bound the peak found reaches: none is above it
    if (found && bound <= out.ratio) break;
    open.pop();
    if (count > kLeaf && bound < kInf) {  // split, unless nothing can be proven of it
      push(first, count / 2, bound);
      push(first + count / 2, count - count / 2, bound);
      continue;
    }
    const std::size_t offset = first * nv;
    const TorquePeak exact = dynamics_.peak(q + offset, qd + offset, qdd + offset, count);
    out.evaluated += count;
    if (std::isnan(exact.ratio)) {  // a NaN torque makes the peak NaN, as numpy's max does
      out.ratio = exact.ratio;
      return out;
    }
    if (!found || exact.ratio > out.ratio) out.ratio = exact.ratio;
    found = true;
    if (out.ratio > above) return out;
  }
  return out;
}

}  // namespace flyswatter

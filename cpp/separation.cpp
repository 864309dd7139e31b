#include "separation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

namespace flyswatter {
namespace {

// the third-derivative bound is raised by this factor, far more than the rounding of its
// sums (see third_derivative_bound)
constexpr double kBoundSlack = 1.0 + 1e-14;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// numpy.minimum: NaN if either is NaN.
double numpy_minimum(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return kNaN;
  return std::min(a, b);
}

// numpy.maximum: NaN if either is NaN.
double numpy_maximum(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return kNaN;
  return std::max(a, b);
}

// a x b as numpy.cross computes it, component by component.
void cross(const double* a, const double* b, double* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// |a| as numpy.linalg.norm along a row: the squares summed in order.
double norm3(const double* a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

// g + rate u + curvature u^2 / 2 - L u^3 / 6, in the reference's order of operations.
double cubic(double g, double rate, double curvature, double L, double u) {
  return g + rate * u + 0.5 * curvature * (u * u) - L * std::pow(u, 3.0) / 6.0;
}

// The pieces of a motion after contact must exist and move the model's joints.
void check_pieces(const std::vector<std::shared_ptr<const Trajectory>>& pieces, int nv) {
  for (const auto& piece : pieces) {
    if (!piece || piece->dofs() != nv) {
      throw std::invalid_argument("the motion's pieces must move the model's " +
                                  std::to_string(nv) + " joints");
    }
  }
}

}  // namespace

double cubic_minimum(double g, double rate, double curvature, double L, double span) {
  double lowest = numpy_minimum(g, cubic(g, rate, curvature, L, span));
  // the stationary points: rate + curvature u - L u^2 / 2 = 0
  const double disc = curvature * curvature + 2.0 * L * rate;
  const double root = std::sqrt(numpy_maximum(disc, 0.0));
  for (const double candidate : {(curvature + root) / L, (curvature - root) / L}) {
    const bool inside = disc >= 0.0 && candidate > 0.0 && candidate < span;
    lowest = numpy_minimum(lowest, cubic(g, rate, curvature, L, inside ? candidate : 0.0));
  }
  return lowest;
}

SeparationProof::SeparationProof(const InverseDynamics& dynamics, int tip_joint,
                                 const pinocchio::SE3& tip_placement, Eigen::VectorXd reach,
                                 Eigen::VectorXd jerk, Eigen::Vector3d offset,
                                 SeparationSettings settings)
    : model_(dynamics.model()),
      data_(model_),
      tip_joint_(static_cast<pinocchio::JointIndex>(tip_joint)),
      tip_placement_(tip_placement),
      reach_(std::move(reach)),
      jerk_(std::move(jerk)),
      offset_(std::move(offset)),
      settings_(std::move(settings)) {
  if (tip_joint < 1 || tip_joint >= model_.njoints) {
    throw std::invalid_argument("the tip's joint must be one of the model's joints");
  }
  if (reach_.size() != model_.nv || jerk_.size() != model_.nv) {
    throw std::invalid_argument("reach and jerk must have one value per joint");
  }
  if (settings_.first_samples.empty()) {
    throw std::invalid_argument("the proof needs at least one first sample");
  }
  const auto nv = static_cast<std::size_t>(model_.nv);
  q_.resize(nv), qd_.resize(nv), qdd_.resize(nv);
}

void SeparationProof::values(const std::vector<std::shared_ptr<const Trajectory>>& pieces,
                             double contact, const double* times, std::size_t n,
                             const Flight& flight, SeparationSamples& out) {
  check_pieces(pieces, model_.nv);
  const auto nv = static_cast<std::size_t>(model_.nv);
  using Row = Eigen::Map<const Eigen::VectorXd>;
  const double gravity[3] = {0.0, 0.0, flight.gravity};
  out.gravity = flight.gravity;
  out.contact = contact;
  for (std::size_t m = 0; m < n; ++m) {
    const double t = times[m];
    // the piece holding t (an instant where two meet belongs to the earlier one); after
    // the last, at rest where it ends
    bool inside = false;
    double start = contact;
    for (const auto& piece : pieces) {
      if (t <= start + piece->duration()) {
        piece->at(t - start, q_.data(), qd_.data(), qdd_.data());
        inside = true;
        break;
      }
      start += piece->duration();
    }
    if (!inside) {
      std::fill(q_.begin(), q_.end(), 0.0);
      if (!pieces.empty()) {
        pieces.back()->at(pieces.back()->duration(), q_.data(), qd_.data(), qdd_.data());
      }
      std::fill(qd_.begin(), qd_.end(), 0.0);
      std::fill(qdd_.begin(), qdd_.end(), 0.0);
    }
    const auto size = static_cast<Eigen::Index>(nv);
    pinocchio::forwardKinematics(model_, data_, Row(q_.data(), size), Row(qd_.data(), size),
                                 Row(qdd_.data(), size));
    // the tip's frame as Pinocchio's updateFramePlacement, getFrameVelocity and
    // getFrameClassicalAcceleration (LOCAL_WORLD_ALIGNED) compute it from its joint
    const pinocchio::SE3 placement = data_.oMi[tip_joint_] * tip_placement_;
    const pinocchio::Motion twist = pinocchio::getFrameVelocity(
        model_, data_, tip_joint_, tip_placement_, pinocchio::LOCAL_WORLD_ALIGNED);
    const pinocchio::Motion accel = pinocchio::getFrameClassicalAcceleration(
        model_, data_, tip_joint_, tip_placement_, pinocchio::LOCAL_WORLD_ALIGNED);
    // the plate's axes a_k (the columns of the tip's rotation), and their rates and
    // curvatures as they turn with the tip: a' = w x a, a'' = alpha x a + w x a'
    const Eigen::Vector3d omega = twist.angular(), alpha = accel.angular();
    double axes[3][3], a_rate[3][3], a_curve[3][3];
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 3; ++i) axes[k][i] = placement.rotation()(i, k);
      cross(omega.data(), axes[k], a_rate[k]);
      double turned[3], spun[3];
      cross(alpha.data(), axes[k], turned);
      cross(omega.data(), a_rate[k], spun);
      for (int i = 0; i < 3; ++i) a_curve[k][i] = turned[i] + spun[i];
    }
    // the ball's centre from the tip, d, and its first two derivatives
    const double elapsed = t - contact;
    double d[3], d_rate[3], d_curve[3];
    for (int i = 0; i < 3; ++i) {
      const double ball = flight.fly[i] + flight.launch[i] * elapsed +
                          0.5 * gravity[i] * (elapsed * elapsed);
      d[i] = ball - placement.translation()[i];
      d_rate[i] = (flight.launch[i] + gravity[i] * elapsed) - twist.linear()[i];
      d_curve[i] = gravity[i] - accel.linear()[i];
    }
    out.t.push_back(t);
    out.qd.insert(out.qd.end(), qd_.begin(), qd_.end());
    out.qdd.insert(out.qdd.end(), qdd_.begin(), qdd_.end());
    for (int k = 0; k < 3; ++k) {
      out.dot.push_back(dot3(axes[k], d));
      out.rate.push_back(dot3(a_rate[k], d) + dot3(axes[k], d_rate));
      out.curvature.push_back(dot3(a_curve[k], d) + 2.0 * dot3(a_rate[k], d_rate) +
                              dot3(axes[k], d_curve));
    }
    out.d0.push_back(norm3(d));
    out.d1.push_back(norm3(d_rate));
  }
}

double SeparationProof::third_derivative_bound(const SeparationSamples& samples,
                                               std::size_t first, std::size_t second,
                                               double span) const {
  const auto nv = static_cast<std::size_t>(model_.nv);
  const double* qd0 = samples.qd.data() + first * nv;
  const double* qd1 = samples.qd.data() + second * nv;
  const double* qdd0 = samples.qdd.data() + first * nv;
  const double* qdd1 = samples.qdd.data() + second * nv;
  // from both ends: |qdd| grows at most at the jerk limit from each, |qd| at the bound on
  // |qdd|; Omega, A and J their sums over the joints
  std::vector<double> speed(nv), acceleration(nv);
  double omega = 0.0, A = 0.0, jerk = 0.0;
  for (std::size_t i = 0; i < nv; ++i) {
    const auto e = static_cast<Eigen::Index>(i);
    acceleration[i] = 0.5 * (std::abs(qdd0[i]) + std::abs(qdd1[i]) + jerk_[e] * span);
    speed[i] = 0.5 * (std::abs(qd0[i]) + std::abs(qd1[i]) + acceleration[i] * span);
    omega = i == 0 ? speed[i] : omega + speed[i];
    A = i == 0 ? acceleration[i] : A + acceleration[i];
    jerk = i == 0 ? jerk_[e] : jerk + jerk_[e];
  }
  const double a1 = omega, a2 = omega * omega + A;
  const double a3 = std::pow(omega, 3.0) + 3.0 * A * omega + jerk;
  // the tip's: each product of joint derivatives weighted by the reach of its last joint
  double o2 = 0.0, o3 = 0.0, mixed = 0.0, linear2 = 0.0, linear3 = 0.0;
  for (std::size_t i = 0; i < nv; ++i) {
    for (std::size_t j = 0; j < nv; ++j) {
      const double r2 = reach_[static_cast<Eigen::Index>(std::max(i, j))];
      o2 += speed[i] * r2 * speed[j];
      mixed += acceleration[i] * r2 * speed[j];
      for (std::size_t k = 0; k < nv; ++k) {
        o3 += speed[i] * speed[j] * speed[k] * reach_[static_cast<Eigen::Index>(std::max({i, j, k}))];
      }
    }
    linear2 += acceleration[i] * reach_[static_cast<Eigen::Index>(i)];
    linear3 += jerk_[static_cast<Eigen::Index>(i)] * reach_[static_cast<Eigen::Index>(i)];
  }
  o2 = o2 + linear2;
  o3 = o3 + 3.0 * mixed + linear3;
  // the ball-to-tip vector d and its first two derivatives over the interval (the ball's
  // third derivative is zero)
  const double d2 = std::abs(samples.gravity) + o2;
  const double d1 = 0.5 * (samples.d1[first] + samples.d1[second] + d2 * span);
  const double d0 = 0.5 * (samples.d0[first] + samples.d0[second] + d1 * span);
  // the weighted sums above are added in loop order, NumPy's einsum and matrix product in
  // theirs: raised by far more than their rounding, the bound is never below the NumPy one
  return (a3 * d0 + 3.0 * a2 * d1 + 3.0 * a1 * d2 + o3) * kBoundSlack;
}

void SeparationProof::heights(const SeparationSamples& samples, std::size_t m, double* g,
                              double* rate, double* curvature) const {
  // the opening margin a u^2 / 2 and its derivatives, taken off every h_k (its third
  // derivative is zero: the bound on |h_k'''| holds as it is)
  const double a = settings_.opening, u = samples.t[m] - samples.contact;
  for (std::size_t k = 0; k < 3; ++k) {
    const double dot = samples.dot[3 * m + k];
    const double side = dot >= 0.0 ? 1.0 : -1.0;
    g[k] = std::abs(dot) - offset_[static_cast<Eigen::Index>(k)] - 0.5 * a * (u * u);
    rate[k] = side * samples.rate[3 * m + k] - a * u;
    curvature[k] = side * samples.curvature[3 * m + k] - a;
  }
}

bool SeparationProof::below(const SeparationSamples& samples, std::size_t m) const {
  double g[3], rate[3], curvature[3];
  heights(samples, m, g, rate, curvature);
  for (const double h : g) {
    if (h >= -settings_.rounding) return false;
  }
  return true;
}

bool SeparationProof::proven(const SeparationSamples& samples, std::size_t first,
                             std::size_t second) const {
  const double span = samples.t[second] - samples.t[first];
  const double L = third_derivative_bound(samples, first, second, span);
  const double half = 0.5 * span;
  double g[3], rate[3], curvature[3];
  // from t0 over the first half, then from t1 backwards over the second (NaN proves nothing)
  heights(samples, first, g, rate, curvature);
  bool ahead = false;
  for (int k = 0; k < 3 && !ahead; ++k) {
    ahead = cubic_minimum(g[k], rate[k], curvature[k], L, half) >= -settings_.rounding;
  }
  if (!ahead) return false;
  heights(samples, second, g, rate, curvature);
  for (int k = 0; k < 3; ++k) {
    if (cubic_minimum(g[k], -rate[k], curvature[k], L, half) >= -settings_.rounding) return true;
  }
  return false;
}

std::optional<double> SeparationProof::prove(
    const std::vector<std::shared_ptr<const Trajectory>>& pieces, double contact, double until,
    const Flight& flight) {
  if (!(until > contact)) return std::nullopt;
  check_pieces(pieces, model_.nv);
  std::vector<double> times{contact};
  for (const double share : settings_.first_samples) {
    times.push_back(contact + (until - contact) * share);
  }
  SeparationSamples samples;
  values(pieces, contact, times.data(), times.size(), flight, samples);
  // the unproven intervals, in the reference's order: every round's first halves, then its
  // second halves
  std::vector<std::size_t> first(times.size() - 1), second(times.size() - 1);
  std::iota(first.begin(), first.end(), 0);
  std::iota(second.begin(), second.end(), 1);
  std::size_t checked = 0;  // samples known not to fail
  std::vector<std::size_t> next_first, next_second;
  std::vector<double> middles;
  for (int round = 0; round < settings_.max_rounds; ++round) {
    for (; checked < samples.t.size(); ++checked) {
      if (below(samples, checked)) return samples.t[checked];
    }
    next_first.clear(), next_second.clear();
    for (std::size_t i = 0; i < first.size(); ++i) {
      if (!proven(samples, first[i], second[i])) {
        next_first.push_back(first[i]);
        next_second.push_back(second[i]);
      }
    }
    std::swap(first, next_first), std::swap(second, next_second);
    if (first.empty()) return std::nullopt;
    // the shortest interval (numpy.argmin's: the first of them) fails if too short
    std::size_t shortest = 0;
    bool too_short = false;
    for (std::size_t i = 0; i < first.size(); ++i) {
      const double span = samples.t[second[i]] - samples.t[first[i]];
      const double least = samples.t[second[shortest]] - samples.t[first[shortest]];
      too_short = too_short || span < settings_.min_interval;
      if (!std::isnan(least) && (std::isnan(span) || span < least)) shortest = i;
    }
    if (too_short) return samples.t[first[shortest]];
    middles.clear();
    for (std::size_t i = 0; i < first.size(); ++i) {
      middles.push_back(0.5 * (samples.t[first[i]] + samples.t[second[i]]));
    }
    const std::size_t count = samples.t.size(), halves = first.size();
    values(pieces, contact, middles.data(), middles.size(), flight, samples);
    // [first, new] then [new, second]
    next_second.resize(halves);
    std::iota(next_second.begin(), next_second.end(), count);
    next_second.insert(next_second.end(), second.begin(), second.end());
    std::swap(second, next_second);
    for (std::size_t i = 0; i < halves; ++i) first.push_back(count + i);
  }
  double earliest = samples.t[first.front()];
  for (const std::size_t i : first) earliest = numpy_minimum(earliest, samples.t[i]);
  return earliest;
}

}  // namespace flyswatter

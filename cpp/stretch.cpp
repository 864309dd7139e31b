#include "stretch.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace flyswatter {
namespace {

constexpr int kHit = 1;   // Phase.HIT: the controller's five tasks
constexpr int kDone = 3;  // Phase.DONE: no command
constexpr int kSubsteps = 4;  // contact.SUBSTEPS: the gap's samples in a period

// float(np.abs(x).sum()) of six values: NumPy adds so few in order, from the first
double abs_sum(const double* x) {
  double sum = std::abs(x[0]);
  for (int i = 1; i < 6; ++i) sum += std::abs(x[i]);
  return sum;
}

}  // namespace

// ball.py's _position_at and _velocity_at, their zero gravity terms included (the same bits)
Eigen::Vector3d BallFlight::position(double t) const {
  if (!launched) return fly;
  if (t >= landing_time) return landing_position;
  const double elapsed = t - launch_time;
  const double tau = elapsed > 0.0 ? elapsed : 0.0;  // Python's max(0.0, elapsed)
  const double drop = 0.5 * gravity, squared = tau * tau;
  const double flat = 0.5 * 0.0 * squared;
  const Eigen::Vector3d& s = launch_position;
  const Eigen::Vector3d& v = launch_velocity;
  return {s[0] + v[0] * tau + flat, s[1] + v[1] * tau + flat, s[2] + v[2] * tau + drop * squared};
}

Eigen::Vector3d BallFlight::velocity(double t) const {
  if (!launched || t < launch_time) return Eigen::Vector3d::Zero();
  if (t == launch_time) return launch_velocity;
  if (t >= landing_time) return Eigen::Vector3d::Zero();
  const double tau = t - launch_time;
  const double flat = 0.0 * tau;
  const Eigen::Vector3d& v = launch_velocity;
  return {v[0] + flat, v[1] + flat, v[2] + gravity * tau};
}

KinematicStretch::KinematicStretch(TrackingStep& tracking, ReferenceRows reference,
                                   FilterRates rates, bool filter, const Vector6& speed_limit,
                                   double dt, double max_time, double plan_end,
                                   PlateNumbers plate, Dgemv* dgemv, Ddot* ddot)
    : tracking_(tracking),
      reference_(std::move(reference)),
      rates_(std::move(rates)),
      filter_(filter),
      speed_limit_(speed_limit),
      dt_(dt),
      max_time_(max_time),
      plan_end_(plan_end),
      plate_(std::move(plate)),
      dgemv_(dgemv),
      ddot_(ddot) {
  const auto n = reference_.phase.size();
  if (reference_.qd.rows() != n || reference_.position.rows() != n ||
      reference_.rotation.rows() != n || reference_.twist.rows() != n) {
    throw std::invalid_argument("the reference's rows must agree in number");
  }
  if ((reference_.phase.array() < 0).any() || (reference_.phase.array() > kDone).any()) {
    throw std::invalid_argument("the reference's phases must be 0 to 3");
  }
  const auto slacks = rates_.stacked.rows();
  if (rates_.floor.size() != slacks || rates_.floor.array().isNaN().any()) {
    throw std::invalid_argument("every stacked slack needs its floor (-inf: none), not NaN");
  }
  if (rates_.revolved_row.size() != slacks) {
    throw std::invalid_argument("every stacked slack needs its revolved row (-1: none)");
  }
  if ((rates_.revolved_row.array() < -1).any() ||
      (rates_.revolved_row.array() >= rates_.revolved.rows()).any()) {
    throw std::invalid_argument("a revolved row must be -1 or a row of the revolved rates");
  }
  if (!(speed_limit_.array() > 0.0).all()) {
    throw std::invalid_argument("the speed limits must be positive");
  }
  if (!(dt_ > 0.0) || !std::isfinite(dt_)) {
    throw std::invalid_argument("the control period must be positive");
  }
  if (dgemv_ == nullptr || ddot_ == nullptr) {
    throw std::invalid_argument("the BLAS dgemv and ddot must be given");
  }
}

double KinematicStretch::norm(const Eigen::Vector3d& v) const {
  int n = 3, inc = 1;
  double* x = const_cast<double*>(v.data());
  return std::sqrt(ddot_(&n, x, &inc, x, &inc));
}

double KinematicStretch::plate_gap(const double* q, const Eigen::Vector3d& centre) {
  // geometry.point_box_distance: the centre in the plate's frame, the norm of the positive
  // excess (its squares added in order) plus the largest excess where it is negative
  // (inside), less the ball's radius. NumPy's einsum sums each column of Pinocchio's
  // column-major rotation with its vector loop: the first and third products, then the second.
  const pinocchio::SE3 tip = tracking_.tip_placement(q);
  const Eigen::Matrix3d& R = tip.rotation();
  const Eigen::Vector3d d = centre - tip.translation();
  double excess[3], outside[3];
  for (int i = 0; i < 3; ++i) {
    const double local = (R(0, i) * d[0] + R(2, i) * d[2]) + R(1, i) * d[1];
    excess[i] = std::abs(local) - plate_.half_extents[i];
    outside[i] = std::isnan(excess[i]) ? excess[i] : std::max(excess[i], 0.0);
  }
  const double squares = outside[0] * outside[0] + outside[1] * outside[1] + outside[2] * outside[2];
  double largest = excess[0];
  for (int i = 1; i < 3; ++i) {
    largest = std::isnan(largest) || std::isnan(excess[i]) ? NAN : std::max(largest, excess[i]);
  }
  const double inside = std::isnan(largest) ? largest : std::min(largest, 0.0);
  return (std::sqrt(squares) + inside) - plate_.ball_radius;
}

bool KinematicStretch::clear(StretchState& state, const BallFlight& ball, const double* q,
                             const double* qd, double t) {
  const double g = std::abs(ball.gravity);
  const double turned = abs_sum(qd);  // the joints' path in the period, over dt
  GapCertificate& certificate = state.gap;
  if (certificate.certified) {  // GapCertificate.covers
    const double path = certificate.path + dt_ * turned;
    double slack = certificate.gap - plate_.reach * path;
    if (!std::isnan(certificate.speed)) {
      const double elapsed = t + dt_ - certificate.time;
      slack -= elapsed * (certificate.speed + g * elapsed);
    }
    if (!(slack <= plate_.gap_margin)) {
      certificate.path = path;
      return true;
    }
  }
  // KinematicPhysics._first_contact: the gap at t, kept as the certificate, and
  // PlateContact.first_contact_from's search from it
  double q_s[6];
  for (int i = 0; i < 6; ++i) q_s[i] = q[i] + qd[i] * 0.0;  // PlateContact.start_gap's q
  const double gap = plate_gap(q_s, ball.position(t + 0.0));
  if (!(gap > 0.0)) return false;  // a touch at t (or a NaN): Python's code runs the period
  certificate.certified = true;
  certificate.gap = gap;
  certificate.time = t;
  certificate.speed = ball.launched ? norm(ball.velocity(t)) : NAN;
  certificate.path = dt_ * turned;
  double ball_speed = 0.0;
  if (ball.state == BallFlight::kFlying) ball_speed = norm(ball.velocity(t)) + g * dt_;
  if (gap > (turned * plate_.reach + ball_speed) * dt_) return true;  // too far to touch
  for (int k = 1; k <= kSubsteps; ++k) {
    const double s = dt_ * k / kSubsteps;
    for (int i = 0; i < 6; ++i) q_s[i] = q[i] + qd[i] * s;
    if (!(plate_gap(q_s, ball.position(t + s)) > 0.0)) return false;  // a touch: Python's
  }
  return true;
}

void KinematicStretch::product(const double* a, int rows, const double* x, double* out) const {
  int n = 6, inc = 1;
  if (rows == 1) {  // NumPy's matmul takes a (1, n) @ (n,) product for a dot product
    out[0] = ddot_(&n, const_cast<double*>(a), &inc, const_cast<double*>(x), &inc);
    return;
  }
  // its dgemv on the row-major matrix, the column-major transpose
  char trans = 'T';
  double one = 1.0, zero = 0.0;
  dgemv_(&trans, &n, &rows, &one, const_cast<double*>(a), &n, const_cast<double*>(x), &inc, &zero,
         out, &inc);
}

bool KinematicStretch::certified(const StretchState& state, const double* q_next,
                                 double* left) const {
  // SafetyFilter._certified: left = max(slack - stacked @ |q_next - q_c|, floor), a NaN kept
  // (NumPy's maximum)
  double moved[6];
  for (int i = 0; i < 6; ++i) moved[i] = std::abs(q_next[i] - state.certified_q[i]);
  const auto slacks = static_cast<int>(rates_.stacked.rows());
  if (slacks == 0) return false;  // NumPy's min of nothing raises: Python's code says so
  product(rates_.stacked.data(), slacks, moved, left);
  double smallest = 0.0;
  for (int s = 0; s < slacks; ++s) {
    left[s] = state.slack[s] - left[s];
    if (left[s] < rates_.floor[s]) left[s] = rates_.floor[s];
    if (std::isnan(left[s])) return false;  // a NaN: Python's summary decides
    smallest = s == 0 ? left[s] : std::min(smallest, left[s]);
  }
  if (smallest >= 0.0) return true;
  // a base pair below zero may still be proven apart by its pan-free bound: the rows
  // gathered in order, as NumPy's fancy index gives them to its matmul
  RowMatrixX6 gathered(slacks, 6);
  Eigen::VectorXd measured(slacks);
  int rows = 0;
  for (int s = 0; s < slacks; ++s) {
    if (!(left[s] < 0.0)) continue;
    const int row = rates_.revolved_row[s];
    if (row < 0) return false;
    gathered.row(rows) = rates_.revolved.row(row);
    measured[rows] = state.revolved[row];
    ++rows;
  }
  Eigen::VectorXd bound(rows);
  product(gathered.data(), rows, moved, bound.data());
  for (int r = 0; r < rows; ++r) {
    if (measured[r] - bound[r] < rates_.revolved_margin) return false;
  }
  return true;
}

bool KinematicStretch::due(const StretchState& state, int& phase, StretchStop& stop) const {
  const long k = state.period;
  const double t = static_cast<double>(k) * dt_;  // Python's world.t, periods * dt
  if (!(t <= max_time_)) {
    stop = StretchStop::kTimeLimit;
    return false;
  }
  if (!(t < plan_end_) || k >= reference_.phase.size()) {
    stop = StretchStop::kPlanEnd;
    return false;
  }
  phase = reference_.phase[k];
  if (phase == kDone) {
    stop = StretchStop::kDone;
    return false;
  }
  return true;
}

bool KinematicStretch::command(StretchState& state, int phase, const ExactCheck& exact,
                               double* left, double* qd, double* q_next, bool& covered,
                               StretchStop& stop) {
  const long k = state.period;
  // the controller: Controller.command's on its table row
  const double* rotation = reference_.rotation.row(k).data();
  const int info = tracking_.command(state.q.data(), phase == kHit ? 5 : 6,
                                     reference_.qd.row(k).data(),
                                     reference_.position.row(k).data(), rotation,
                                     reference_.twist.row(k).data(), qd);
  bool finite = info == 0, moving = false;
  for (int i = 0; i < 6; ++i) {
    finite = finite && std::isfinite(qd[i]);
    moving = moving || qd[i] != 0.0;
  }
  if (!finite) {
    stop = StretchStop::kCommand;
    return false;
  }
  for (int i = 0; i < 6; ++i) q_next[i] = state.q[i] + qd[i] * dt_;
  // the safety filter: the command its certificate covers passes; where it lapses, the
  // filter's own check (which counts its period itself) must pass it unchanged
  covered = filter_ && moving && state.filter_certified && certified(state, q_next, left);
  if (filter_ && moving && !covered && !(exact && exact(state.q.data(), qd, k, state))) {
    stop = StretchStop::kFilter;
    return false;
  }
  return true;
}

double KinematicStretch::speed_ratio(const double* qd) const {
  double ratio = std::abs(qd[0]) / speed_limit_[0];
  for (int i = 1; i < 6; ++i) ratio = std::max(ratio, std::abs(qd[i]) / speed_limit_[i]);
  return ratio;
}

void KinematicStretch::check_certificate(const StretchState& state) const {
  if (state.filter_certified && (state.slack.size() != rates_.stacked.rows() ||
                                 state.revolved.size() != rates_.revolved.rows())) {
    throw std::invalid_argument("the certificate's slacks do not match the filter's rates");
  }
}

std::size_t KinematicStretch::run(StretchState& state, const BallFlight& ball,
                                  std::size_t capacity, const StretchRows& rows,
                                  StretchStop& stop, const ExactCheck& exact) {
  check_certificate(state);
  Eigen::VectorXd left(rates_.stacked.rows());
  std::size_t done = 0;
  stop = StretchStop::kCapacity;
  while (done < capacity) {
    const long k = state.period;
    const double t = static_cast<double>(k) * dt_;
    int phase = 0;
    if (!due(state, phase, stop)) break;
    double qd[6], q_next[6];
    bool covered = false;
    if (!command(state, phase, exact, left.data(), qd, q_next, covered, stop)) break;
    // the kinematic step: no touch (the gap certificate, or else the contact search)
    const GapCertificate before = state.gap;
    if (ball.state != BallFlight::kResting && !clear(state, ball, state.q.data(), qd, t)) {
      state.gap = before;
      stop = StretchStop::kContact;
      break;
    }
    const double t_next = static_cast<double>(k + 1) * dt_;
    if (ball.state == BallFlight::kFlying && ball.landing_time <= t_next) {
      state.gap = before;
      stop = StretchStop::kLanding;
      break;
    }
    // the period runs: its start recorded, the state advanced
    state.peak = std::max(state.peak, speed_ratio(qd));
    const Eigen::Vector3d where = ball.position(t), speed = ball.velocity(t);
    rows.t[done] = t;
    for (int i = 0; i < 6; ++i) {
      rows.q[6 * done + i] = state.q[i];
      rows.qd[6 * done + i] = qd[i];
    }
    for (int i = 0; i < 3; ++i) {
      rows.ball_position[3 * done + i] = where[i];
      rows.ball_velocity[3 * done + i] = speed[i];
    }
    rows.phase[done] = phase;
    if (covered) ++state.covered;
    for (int i = 0; i < 6; ++i) state.q[i] = q_next[i];
    state.period = k + 1;
    ++done;
  }
  return done;
}

}  // namespace flyswatter

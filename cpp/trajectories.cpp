#include "trajectories.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace flyswatter {
namespace {

constexpr std::size_t kPhases = 7;  // a Ruckig profile's phases of constant jerk
constexpr std::size_t kColumns = 8;  // a phase table's rows: the phases' starts and the end
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// min(max(x, low), high), as numpy.clip: a NaN stays NaN.
double clip(double x, double low, double high) { return std::min(std::max(x, low), high); }

// The index of the first of values[0, n) greater than x (numpy.searchsorted's side="right"):
// n for a NaN, as NumPy sorts NaN last.
std::size_t upper_index(const double* values, std::size_t n, double x) {
  return static_cast<std::size_t>(std::upper_bound(values, values + n, x) - values);
}

// The piece of a spline's breakpoints x[0, pieces] holding s, as scipy's PPoly finds it
// (the first or last piece beyond the ends).
std::size_t path_piece(const double* x, std::size_t pieces, double s) {
  const std::size_t after = upper_index(x, pieces + 1, s);
  return std::min(after == 0 ? 0 : after - 1, pieces - 1);
}

// upper_index's answer, and the index of the first of values[0, n) not less than x
// (numpy.searchsorted's side="left"; n for a NaN), found by stepping from `hint` (a previous
// answer) rather than by bisection: for the increasing positions of a path's pieces, a step
// or two. On sorted values they are the searches' answers for any x and hint.
std::size_t upper_index_from(const double* values, std::size_t n, double x, std::size_t hint) {
  if (std::isnan(x)) return n;
  std::size_t i = std::min(hint, n);
  while (i > 0 && values[i - 1] > x) --i;
  while (i < n && values[i] <= x) ++i;
  return i;
}

std::size_t lower_index_from(const double* values, std::size_t n, double x, std::size_t hint) {
  if (std::isnan(x)) return n;
  std::size_t i = std::min(hint, n);
  while (i > 0 && values[i - 1] >= x) --i;
  while (i < n && values[i] < x) ++i;
  return i;
}

// numpy.maximum: NaN if either is NaN.
double numpy_maximum(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return kNaN;
  return std::max(a, b);
}

// numpy's min and max of a column: NaN as soon as one value is NaN.
void extend(std::pair<double, double>& range, double value) {
  if (std::isnan(range.first)) return;
  if (std::isnan(value)) {
    range = {kNaN, kNaN};
    return;
  }
  range.first = std::min(range.first, value);
  range.second = std::max(range.second, value);
}

void check_rows(const std::vector<double>& values, std::size_t rows, std::size_t columns,
                const char* name) {
  if (values.size() != rows * columns) {
    throw std::invalid_argument(std::string(name) + " must have " + std::to_string(rows) + " x " +
                                std::to_string(columns) + " values");
  }
}

// Where each piece of a chain starts (the running sum of the durations, as numpy.cumsum),
// the chain's duration last; the pieces must exist and move the same joints.
std::vector<double> piece_starts(const std::vector<std::shared_ptr<const Trajectory>>& pieces) {
  if (pieces.empty()) throw std::invalid_argument("a chain needs at least one piece");
  std::vector<double> starts = {0.0};
  for (const auto& piece : pieces) {
    if (!piece || piece->dofs() != pieces.front()->dofs()) {
      throw std::invalid_argument("a chain's pieces must move the same joints");
    }
    starts.push_back(starts.back() + piece->duration());
  }
  return starts;
}

// *trajectory, which must exist.
const Trajectory& existing(const std::shared_ptr<const RuckigPhases>& trajectory) {
  if (!trajectory) throw std::invalid_argument("a tail needs a trajectory");
  return *trajectory;
}

const Trajectory& existing(const std::shared_ptr<const Trajectory>& trajectory) {
  if (!trajectory) throw std::invalid_argument("a head needs a trajectory");
  return *trajectory;
}

// numpy.maximum(a, b): a NaN in either gives NaN.
double maximum(double a, double b) { return (a >= b || std::isnan(a)) ? a : b; }

// numpy's floor_divide of doubles (npy_divmod), so that a time falls on the same piece.
double floor_divide(double a, double b) {
  if (b == 0.0) return a / b;
  const double mod = std::fmod(a, b);
  double div = (a - mod) / b;
  if (mod != 0.0 && (b < 0) != (mod < 0)) div -= 1.0;
  if (div == 0.0) return std::copysign(0.0, a / b);
  double floored = std::floor(div);
  if (div - floored > 0.5) floored += 1.0;
  return floored;
}

}  // namespace

void Trajectory::sample(const double* times, std::size_t n, double* q, double* qd,
                        double* qdd) const {
  const auto d = static_cast<std::size_t>(dofs_);
  for (std::size_t k = 0; k < n; ++k) at(times[k], q + k * d, qd + k * d, qdd + k * d);
}

RuckigPhases::RuckigPhases(PhaseTable table, double duration)
    : Trajectory(static_cast<int>(table.brake.size()), duration), table_(std::move(table)) {
  const auto d = table_.brake.size();
  if (d == 0) throw std::invalid_argument("a Ruckig trajectory needs at least one joint");
  check_rows(table_.starts, d, kColumns, "starts");
  check_rows(table_.p, d, kColumns, "p");
  check_rows(table_.v, d, kColumns, "v");
  check_rows(table_.a, d, kColumns, "a");
  check_rows(table_.j, d, kColumns, "j");
  check_rows(table_.brake_starts, d, 2, "brake_starts");
  check_rows(table_.brake_p, d, 2, "brake_p");
  check_rows(table_.brake_v, d, 2, "brake_v");
  check_rows(table_.brake_a, d, 2, "brake_a");
  check_rows(table_.brake_j, d, 2, "brake_j");
}

void RuckigPhases::at(double t, double* q, double* qd, double* qdd) const {
  const PhaseTable& tab = table_;
  t = clip(t, 0.0, duration());
  const bool ended = t >= duration();
  for (std::size_t dof = 0; dof < static_cast<std::size_t>(dofs()); ++dof) {
    const std::size_t row = dof * kColumns;
    const double* starts = tab.starts.data() + row;
    const double local = t - tab.brake[dof];
    std::size_t i = upper_index(starts + 1, kPhases, local);
    double dt = local - starts[i];
    if (ended) {  // Ruckig: time - (brake + t_sum.back())
      i = kPhases;
      dt = t - (tab.brake[dof] + starts[kPhases]);
    }
    double p = tab.p[row + i], v = tab.v[row + i], a = tab.a[row + i], j = tab.j[row + i];
    if (t < tab.brake[dof]) {
      const std::size_t b = 2 * dof + (t < tab.brake_starts[2 * dof + 1] ? 0 : 1);
      dt = t - tab.brake_starts[b];
      p = tab.brake_p[b], v = tab.brake_v[b], a = tab.brake_a[b], j = tab.brake_j[b];
    }
    q[dof] = p + dt * (v + dt * (a / 2 + dt * j / 6));
    qd[dof] = v + dt * (a + dt * j / 2);
    qdd[dof] = a + dt * j;
  }
}

std::vector<std::pair<double, double>> RuckigPhases::position_extrema(double start,
                                                                      double end) const {
  const PhaseTable& tab = table_;
  start = std::max(0.0, start);
  end = std::min(end, duration());
  if (!(start <= end)) throw std::invalid_argument("the span of the extrema holds no time");
  const auto d = static_cast<std::size_t>(dofs());
  // (begin, length, v, a, j) of each phase of a joint, the brake's two first
  struct Phase {
    double begin, length, v, a, j;
  };
  std::vector<double> shared = {start, end};  // times where every joint is evaluated
  std::vector<std::vector<double>> own(d);    // where a joint's own qd is zero
  for (std::size_t dof = 0; dof < d; ++dof) {
    const double* b_starts = tab.brake_starts.data() + 2 * dof;
    const double* starts = tab.starts.data() + kColumns * dof;
    Phase phases[2 + kPhases];
    for (std::size_t k = 0; k < 2; ++k) {
      phases[k] = {b_starts[k], (k == 0 ? b_starts[1] : tab.brake[dof]) - b_starts[k],
                   tab.brake_v[2 * dof + k], tab.brake_a[2 * dof + k], tab.brake_j[2 * dof + k]};
    }
    for (std::size_t i = 0; i < kPhases; ++i) {
      const std::size_t at = kColumns * dof + i;
      phases[2 + i] = {tab.brake[dof] + starts[i], starts[i + 1] - starts[i], tab.v[at], tab.a[at],
                       tab.j[at]};
    }
    for (const Phase& phase : phases) {
      if (phase.length <= 0.0) continue;
      shared.push_back(phase.begin);
      shared.push_back(phase.begin + phase.length);
      // qd = v + a tau + j tau^2 / 2 = 0 inside the phase
      double roots[2];
      int count = 0;
      const double disc = phase.a * phase.a - 2.0 * phase.j * phase.v;
      if (phase.j != 0.0) {
        if (disc >= 0) {
          const double root = std::sqrt(disc);
          roots[count++] = (-phase.a + root) / phase.j;
          roots[count++] = (-phase.a - root) / phase.j;
        }
      } else if (phase.a != 0.0) {
        roots[count++] = -phase.v / phase.a;
      }
      for (int r = 0; r < count; ++r) {
        if (0.0 < roots[r] && roots[r] < phase.length) own[dof].push_back(phase.begin + roots[r]);
      }
    }
  }
  std::vector<std::pair<double, double>> extrema(
      d, {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()});
  std::vector<double> q(d), qd(d), qdd(d);
  for (const double t : shared) {
    if (!(t >= start && t <= end)) continue;
    at(t, q.data(), qd.data(), qdd.data());
    for (std::size_t dof = 0; dof < d; ++dof) extend(extrema[dof], q[dof]);
  }
  for (std::size_t dof = 0; dof < d; ++dof) {
    for (const double t : own[dof]) {
      if (!(start <= t && t <= end)) continue;
      at(t, q.data(), qd.data(), qdd.data());
      extend(extrema[dof], q[dof]);
    }
  }
  return extrema;
}

TrajectoryTail::TrajectoryTail(std::shared_ptr<const RuckigPhases> trajectory, double start)
    : Trajectory(existing(trajectory).dofs(), existing(trajectory).duration() - start),
      trajectory_(std::move(trajectory)),
      start_(start) {}

void TrajectoryTail::at(double t, double* q, double* qd, double* qdd) const {
  trajectory_->at(clip(t, 0.0, duration()) + start_, q, qd, qdd);
}

TrajectoryHead::TrajectoryHead(std::shared_ptr<const Trajectory> trajectory, double end)
    : Trajectory(existing(trajectory).dofs(), end), trajectory_(std::move(trajectory)) {
  if (!(end >= 0.0 && end <= trajectory_->duration())) {
    throw std::invalid_argument("a trajectory's head ends inside it");
  }
}

void TrajectoryHead::at(double t, double* q, double* qd, double* qdd) const {
  trajectory_->at(clip(t, 0.0, duration()), q, qd, qdd);
}

PathTiming::PathTiming(PathTimingNumbers numbers, int dofs)
    : Trajectory(dofs, numbers.starts.empty() ? 0.0 : numbers.starts.back()),
      numbers_(std::move(numbers)) {
  const PathTimingNumbers& n = numbers_;
  if (dofs < 1) throw std::invalid_argument("a path needs at least one joint");
  if (n.breakpoints.size() < 2) throw std::invalid_argument("a path needs two breakpoints");
  check_rows(n.coefficients, 4 * (n.breakpoints.size() - 1), static_cast<std::size_t>(dofs),
             "the path's coefficients");
  if (n.grid.size() < 2) throw std::invalid_argument("a time scaling needs two grid points");
  if (n.speeds.size() != n.grid.size() || n.starts.size() != n.grid.size() ||
      n.accelerations.size() + 1 != n.grid.size()) {
    throw std::invalid_argument("a time scaling needs speeds and starts per grid point and "
                                "an acceleration per interval");
  }
}

void PathTiming::at(double t, double* q, double* qd, double* qdd) const {
  const PathTimingNumbers& n = numbers_;
  // the time scaling (s, sd, sdd)
  t = clip(t, 0.0, duration());
  const std::size_t last = n.grid.size() - 2;
  const std::size_t above = upper_index(n.starts.data(), n.starts.size(), t);
  const std::size_t i = std::min(above == 0 ? 0 : above - 1, last);
  const double tau = std::max(t - n.starts[i], 0.0);
  const double u = n.accelerations[i];
  double s = std::min(n.grid[i] + tau * (n.speeds[i] + 0.5 * u * tau), 1.0);
  double sd = std::max(n.speeds[i] + u * tau, 0.0);
  double sdd = u;
  if (t < n.hold) s = 0.0, sd = 0.0, sdd = 0.0;
  if (t >= duration()) s = 1.0, sd = n.speeds.back();
  // the path's piece holding s, as scipy's PPoly finds it (extrapolated beyond the ends)
  const std::size_t pieces = n.breakpoints.size() - 1;
  const double* x = n.breakpoints.data();
  if (std::isnan(s)) {
    std::fill(q, q + dofs(), kNaN);
    std::fill(qd, qd + dofs(), kNaN);
    std::fill(qdd, qdd + dofs(), kNaN);
    return;
  }
  const std::size_t k = path_piece(x, pieces, s);
  // P, P', P'' by scipy's sum of c_m h^m (not Horner's rule), so that it rounds alike;
  // the derivatives' coefficients are scipy's, 3 c0, 2 c1, c2 and 6 c0, 2 c1
  const double h = s - x[k], h2 = h * h, h3 = h2 * h;
  const auto d = static_cast<std::size_t>(dofs());
  const double* c0 = n.coefficients.data() + k * d;
  const double* c1 = c0 + pieces * d;
  const double* c2 = c1 + pieces * d;
  const double* c3 = c2 + pieces * d;
  for (std::size_t dof = 0; dof < d; ++dof) {
    const double value = c3[dof] + c2[dof] * h + c1[dof] * h2 + c0[dof] * h3;
    const double slope = c2[dof] + (2.0 * c1[dof]) * h + (3.0 * c0[dof]) * h2;
    const double bend = 2.0 * c1[dof] + (6.0 * c0[dof]) * h;
    q[dof] = value;
    qd[dof] = slope * sd;
    qdd[dof] = bend * (sd * sd) + slope * sdd;
  }
}

void PathTiming::path_derivatives(double s, std::size_t first, std::size_t count, double* slope,
                                  double* bend, std::size_t& hint) const {
  if (std::isnan(s)) {
    std::fill(slope, slope + count, kNaN);
    std::fill(bend, bend + count, kNaN);
    return;
  }
  const auto d = static_cast<std::size_t>(dofs());
  const std::size_t pieces = numbers_.breakpoints.size() - 1;
  const double* x = numbers_.breakpoints.data();
  // the piece holding s, as path_piece finds it
  hint = upper_index_from(x, pieces + 1, s, hint);
  const std::size_t k = std::min(hint == 0 ? 0 : hint - 1, pieces - 1);
  // as in at(): scipy's coefficients of P' and P'' summed as c_m h^m
  const double h = s - x[k], h2 = h * h;
  const double* c0 = numbers_.coefficients.data() + k * d + first;
  const double* c1 = c0 + pieces * d;
  const double* c2 = c1 + pieces * d;
  for (std::size_t dof = 0; dof < count; ++dof) {
    slope[dof] = c2[dof] + (2.0 * c1[dof]) * h + (3.0 * c0[dof]) * h2;
    bend[dof] = 2.0 * c1[dof] + (6.0 * c0[dof]) * h;
  }
}

std::pair<std::vector<double>, std::vector<double>> PathTiming::bounds(int subdivision,
                                                                       double rounding) const {
  if (subdivision < 1) throw std::invalid_argument("a subdivision needs at least one piece");
  const PathTimingNumbers& n = numbers_;
  const auto d = static_cast<std::size_t>(dofs());
  // the cuts: the union of the grid and the knots (numpy.union1d: sorted, one NaN last),
  // each interval again into `subdivision`, then the path's end
  std::vector<double> knots(n.grid);
  knots.insert(knots.end(), n.breakpoints.begin(), n.breakpoints.end());
  const auto nan_end = std::partition(knots.begin(), knots.end(),
                                      [](double value) { return !std::isnan(value); });
  const bool has_nan = nan_end != knots.end();
  knots.erase(nan_end, knots.end());
  std::sort(knots.begin(), knots.end());
  knots.erase(std::unique(knots.begin(), knots.end()), knots.end());
  if (has_nan) knots.push_back(kNaN);
  std::vector<double> cuts;
  cuts.reserve((knots.size() - 1) * static_cast<std::size_t>(subdivision) + 1);
  const double step = 1.0 / subdivision;  // numpy.linspace's shares are j times this
  for (std::size_t i = 0; i + 1 < knots.size(); ++i) {
    const double width = knots[i + 1] - knots[i];
    for (int j = 0; j < subdivision; ++j) cuts.push_back(knots[i] + width * (j * step));
  }
  cuts.push_back(1.0);
  const std::size_t last = n.grid.size() - 2;
  std::vector<double> speed(d, 0.0), top(d, 0.0);
  // P' and P'' at the piece's ends: a piece's end is the next one's start
  std::vector<double> slope_a(d), bend_a(d), slope_b(d), bend_b(d);
  std::size_t knot = 0, point = 0;  // the last searches' answers, where the next ones start
  path_derivatives(cuts.front(), 0, d, slope_b.data(), bend_b.data(), knot);
  bool first = true;
  for (std::size_t r = 0; r + 1 < cuts.size(); ++r) {
    const double a = cuts[r], b = cuts[r + 1];
    // the grid interval holding the piece's middle (numpy.searchsorted's side="left")
    point = lower_index_from(n.grid.data(), n.grid.size(), 0.5 * (a + b), point);
    const std::size_t i = std::min(point == 0 ? 0 : point - 1, last);
    const double u = n.accelerations[i];
    const double start_sq = n.speeds[i] * n.speeds[i], origin = n.grid[i];
    // x = sd^2 at a path position of the piece
    const auto squared = [&](double s) {
      return numpy_maximum(start_sq + 2.0 * u * (s - origin), 0.0);
    };
    const double x_a = squared(a), x_b = squared(b);
    const double root = std::sqrt(numpy_maximum(x_a, x_b));
    std::swap(slope_a, slope_b), std::swap(bend_a, bend_b);
    path_derivatives(b, 0, d, slope_b.data(), bend_b.data(), knot);
    for (std::size_t dof = 0; dof < d; ++dof) {
      double slope_in, bend_in;  // P' and P'' of this joint inside the piece
      const double p2a = bend_a[dof], p2b = bend_b[dof];
      // speeds: max |P'| at an end or where P'' (linear) is zero
      double slope = numpy_maximum(std::abs(slope_a[dof]), std::abs(slope_b[dof]));
      double where = p2a / (p2a - p2b);
      if (std::isfinite(where) && where > 0.0 && where < 1.0) {
        std::size_t near = knot;
        path_derivatives(a + where * (b - a), dof, 1, &slope_in, &bend_in, near);
        slope = numpy_maximum(slope, std::abs(slope_in));
      }
      const double piece_speed = slope * root;
      // accelerations: qdd = P'' x + P' u at the ends and where its derivative vanishes
      double largest = numpy_maximum(std::abs(p2a * x_a + slope_a[dof] * u),
                                     std::abs(p2b * x_b + slope_b[dof] * u));
      const double third = (p2b - p2a) / (b - a);  // P''' on the piece
      const double d_a = third * x_a + 3.0 * u * p2a;
      const double d_b = third * x_b + 3.0 * u * p2b;
      where = d_a / (d_a - d_b);
      if (std::isfinite(where) && where > 0.0 && where < 1.0) {
        const double s_in = a + where * (b - a);
        std::size_t near = knot;
        path_derivatives(s_in, dof, 1, &slope_in, &bend_in, near);
        const double value = bend_in * squared(s_in) + slope_in * u;
        largest = numpy_maximum(largest, std::abs(value));
      }
      speed[dof] = first ? piece_speed : numpy_maximum(speed[dof], piece_speed);
      top[dof] = first ? largest : numpy_maximum(top[dof], largest);
    }
    first = false;
  }
  const double raise = 1.0 + rounding;
  for (std::size_t dof = 0; dof < d; ++dof) speed[dof] *= raise, top[dof] *= raise;
  return {speed, top};
}

AccelerationSpline::AccelerationSpline(AccelerationSplineNumbers numbers, int dofs)
    : Trajectory(dofs, numbers.hold + numbers.length), numbers_(std::move(numbers)) {
  const AccelerationSplineNumbers& n = numbers_;
  if (dofs < 1) throw std::invalid_argument("a spline needs at least one joint");
  const std::size_t knots = n.knots.size() / static_cast<std::size_t>(dofs);
  if (knots < 2) throw std::invalid_argument("a spline needs two knots");
  check_rows(n.knots, knots, static_cast<std::size_t>(dofs), "knots");
  check_rows(n.v, knots, static_cast<std::size_t>(dofs), "v");
  check_rows(n.p, knots, static_cast<std::size_t>(dofs), "p");
}

void AccelerationSpline::at(double t, double* q, double* qd, double* qdd) const {
  const AccelerationSplineNumbers& n = numbers_;
  const auto d = static_cast<std::size_t>(dofs());
  const std::size_t last = n.knots.size() / d - 2;  // the last piece
  t = clip(t - n.hold, 0.0, n.length);
  // the piece holding t, clipped to the pieces (a NaN to the first, as numpy's cast)
  const double piece = floor_divide(t, n.h);
  const std::size_t i = piece >= static_cast<double>(last) ? last
                        : piece > 0.0                      ? static_cast<std::size_t>(piece)
                                                           : 0;
  const double tau = t - static_cast<double>(i) * n.h;
  const double tau2 = tau * tau, tau3 = std::pow(tau, 3.0);
  for (std::size_t dof = 0; dof < d; ++dof) {
    const std::size_t at = i * d + dof;
    const double a0 = n.knots[at], slope = (n.knots[at + d] - a0) / n.h;
    qdd[dof] = a0 + slope * tau;
    qd[dof] = n.v[at] + a0 * tau + slope * tau2 / 2;
    q[dof] = n.p[at] + n.v[at] * tau + a0 * tau2 / 2 + slope * tau3 / 6;
  }
}

Chain::Chain(std::vector<std::shared_ptr<const Trajectory>> pieces)
    : Chain(pieces, piece_starts(pieces)) {}

Chain::Chain(std::vector<std::shared_ptr<const Trajectory>> pieces, std::vector<double> starts)
    : Trajectory(pieces.front()->dofs(), starts.back()),
      pieces_(std::move(pieces)),
      starts_(std::move(starts)) {}

void Chain::at(double t, double* q, double* qd, double* qdd) const {
  t = clip(t, 0.0, duration());
  const std::size_t above = upper_index(starts_.data(), starts_.size(), t);
  const std::size_t k = std::min(above == 0 ? 0 : above - 1, pieces_.size() - 1);
  pieces_[k]->at(t - starts_[k], q, qd, qdd);
}

Timeline::Timeline(std::shared_ptr<const Trajectory> approach,
                   std::shared_ptr<const Trajectory> brake, std::shared_ptr<const Trajectory> back,
                   std::vector<double> q_end)
    : approach_(std::move(approach)),
      brake_(std::move(brake)),
      back_(std::move(back)),
      q_end_(std::move(q_end)) {
  for (const auto* piece : {&approach_, &brake_, &back_}) {
    if (!*piece || (*piece)->dofs() != dofs()) {
      throw std::invalid_argument("a timeline's pieces and end pose must have the same joints");
    }
  }
  contact_ = approach_->duration();
  back_start_ = contact_ + brake_->duration();
  end_ = back_start_ + back_->duration();
}

void Timeline::state(const double* times, std::size_t n, double* q, double* qd) const {
  const auto d = static_cast<std::size_t>(dofs());
  std::vector<double> qdd(d);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = times[k];
    double* qk = q + k * d;
    double* qdk = qd + k * d;
    // the return before the brake before the approach, where a zero-length brake makes
    // them meet
    if (t >= back_start_ && t <= end_) {
      back_->at(t - back_start_, qk, qdk, qdd.data());
    } else if (t > contact_ && t < back_start_) {
      brake_->at(t - contact_, qk, qdk, qdd.data());
    } else if (t <= contact_) {
      approach_->at(t - 0.0, qk, qdk, qdd.data());
    } else {  // at rest after the end (and for a NaN time)
      std::copy(q_end_.begin(), q_end_.end(), qk);
      std::fill(qdk, qdk + d, 0.0);
    }
  }
}

void interval_bounds(const double* t0, const double* t1, std::size_t n, const double* starts,
                     const double* ends, const double* bounds, std::size_t pieces,
                     std::size_t dofs, double* out) {
  for (std::size_t k = 0; k < n; ++k) {
    double* row = out + k * dofs;
    std::fill(row, row + dofs, 0.0);
    for (std::size_t p = 0; p < pieces; ++p) {
      if (!(t0[k] <= ends[p] && t1[k] >= starts[p])) continue;
      for (std::size_t i = 0; i < dofs; ++i) row[i] = maximum(row[i], bounds[p * dofs + i]);
    }
  }
}

}  // namespace flyswatter

// The planner's joint trajectories, sampled in closed form: Ruckig's phases, a path run
// along a time scaling, their tails and chains, and a planned motion's timeline. Each one
// answers the state at a time exactly as its Python class (src/flyswatter/trajectories/)
// defines it, with the same floating-point operations in the same order.
#pragma once

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

namespace flyswatter {

// A joint trajectory over [0, duration], held at its end state after it.
class Trajectory {
 public:
  virtual ~Trajectory() = default;

  int dofs() const { return dofs_; }
  double duration() const { return duration_; }

  // (q, qd, qdd), dofs values each, at t [s] (clamped to [0, duration]).
  virtual void at(double t, double* q, double* qd, double* qdd) const = 0;

  // The same at n times: q, qd, qdd are row-major (n, dofs).
  void sample(const double* times, std::size_t n, double* q, double* qd, double* qdd) const;

 protected:
  Trajectory(int dofs, double duration) : dofs_(dofs), duration_(duration) {}

 private:
  int dofs_;
  double duration_;
};

// The phases of a one-section Ruckig trajectory, per joint: row-major (dofs, 8) tables of
// the phases' start times (from the end of the brake), the state (p, v, a) at each phase's
// start (the end state last) and the phases' jerks (0 after the end); and the optional
// brake pre-trajectory of two phases: its durations (dofs,), its phases' start times and
// their (p, v, a, j), (dofs, 2) each.
struct PhaseTable {
  std::vector<double> starts, p, v, a, j;
  std::vector<double> brake;
  std::vector<double> brake_starts, brake_p, brake_v, brake_a, brake_j;
};

class RuckigPhases final : public Trajectory {
 public:
  // duration: Ruckig's own (which the joints' phase ends reach only to rounding).
  RuckigPhases(PhaseTable table, double duration);

  // The state integrated from the start of the phase holding t, as Ruckig's
  // Trajectory::at_time does: the phase is the first whose end is after t; at the duration
  // and after it, the end state is integrated from the end of the last phase.
  void at(double t, double* q, double* qd, double* qdd) const override;

  // Per joint, the (min, max) position over [max(0, start), min(end, duration)]: at the
  // span's ends, at every phase end of every joint, and where the joint's own qd is zero
  // inside a phase (qd is quadratic in a phase of constant jerk).
  std::vector<std::pair<double, double>> position_extrema(double start, double end) const;

  const PhaseTable& table() const { return table_; }

 private:
  PhaseTable table_;
};

// The end of a Ruckig trajectory from `start` [s] on, as a trajectory of its own.
class TrajectoryTail final : public Trajectory {
 public:
  TrajectoryTail(std::shared_ptr<const RuckigPhases> trajectory, double start);

  void at(double t, double* q, double* qd, double* qdd) const override;

 private:
  std::shared_ptr<const RuckigPhases> trajectory_;
  double start_;
};

// The start of any trajectory, until `end` [s], as a trajectory of its own: a motion
// already under way, which a plan made while it runs continues.
class TrajectoryHead final : public Trajectory {
 public:
  TrajectoryHead(std::shared_ptr<const Trajectory> trajectory, double end);

  void at(double t, double* q, double* qd, double* qdd) const override;

 private:
  std::shared_ptr<const Trajectory> trajectory_;
};

// A cubic spline path q(s) (scipy's PPoly layout: breakpoints x (K + 1,), coefficients
// c (4, K, dofs) row-major, highest power first) run along TOPP-RA's time scaling: on the
// grid (G + 1,) the path speeds, the constant path accelerations of the G intervals and the
// times they start (the hold before the motion included, the duration last).
struct PathTimingNumbers {
  std::vector<double> breakpoints, coefficients;
  std::vector<double> grid, speeds, accelerations, starts;
  double hold = 0.0;
};

class PathTiming final : public Trajectory {
 public:
  PathTiming(PathTimingNumbers numbers, int dofs);

  // q = P(s), qd = P'(s) sd, qdd = P''(s) sd^2 + P'(s) sdd, with (s, sd, sdd) at rest
  // before the hold ends and (1, the last path speed) at the duration.
  void at(double t, double* q, double* qd, double* qdd) const override;

  // (dofs,) bounds on |qd| and on |qdd| over the whole motion, as PathTiming's
  // _compute_bounds defines them: the path cut at every grid point and knot and each piece
  // again into `subdivision`; on a piece P'' is linear, P' quadratic and x = sd^2 linear, so
  // |qd| <= max |P'| sqrt(max x) (max |P'| at an end or where P'' = 0) and |qdd| is largest
  // at an end or where d qdd / ds = P''' x + 3 u P'' vanishes. Both are raised by `rounding`
  // (relative) for the float evaluations; NaN anywhere gives NaN (numpy.maximum's).
  std::pair<std::vector<double>, std::vector<double>> bounds(int subdivision,
                                                             double rounding) const;

 private:
  // P'(s) and P''(s) of the `count` joints from `first` on, as scipy's PPoly evaluates the
  // spline's derivatives (extrapolated beyond the ends; NaN for a NaN s); `hint`: where the
  // search for s's piece starts (a previous search's answer), updated to this one's.
  void path_derivatives(double s, std::size_t first, std::size_t count, double* slope,
                        double* bend, std::size_t& hint) const;

  PathTimingNumbers numbers_;
};

// A motion from rest at q0 whose accelerations are linear in time between P + 1 knots
// h [s] apart, after a rest of `hold` [s]: the knots' accelerations and the exact
// velocities and positions there, row-major (P + 1, dofs) each.
struct AccelerationSplineNumbers {
  std::vector<double> knots, v, p;
  double h = 0.0, hold = 0.0, length = 0.0;
};

class AccelerationSpline final : public Trajectory {
 public:
  AccelerationSpline(AccelerationSplineNumbers numbers, int dofs);

  // On the piece holding t - hold (clamped to [0, length]), qdd is linear in time and
  // qd, q its integrals from the piece's knot.
  void at(double t, double* q, double* qd, double* qdd) const override;

 private:
  AccelerationSplineNumbers numbers_;
};

// Trajectories run one after the other: each piece from the sum of the previous durations.
class Chain final : public Trajectory {
 public:
  explicit Chain(std::vector<std::shared_ptr<const Trajectory>> pieces);

  void at(double t, double* q, double* qd, double* qdd) const override;

 private:
  Chain(std::vector<std::shared_ptr<const Trajectory>> pieces, std::vector<double> starts);

  std::vector<std::shared_ptr<const Trajectory>> pieces_;
  std::vector<double> starts_;  // (pieces + 1,) from 0 to the duration
};

// A planned hit in time: the approach up to the contact (the contact instant included),
// the brake, the return, then at rest at `q_end` (the return's end state).
class Timeline {
 public:
  Timeline(std::shared_ptr<const Trajectory> approach, std::shared_ptr<const Trajectory> brake,
           std::shared_ptr<const Trajectory> back, std::vector<double> q_end);

  int dofs() const { return static_cast<int>(q_end_.size()); }

  // q, qd, row-major (n, dofs), at n times [s] from the start.
  void state(const double* times, std::size_t n, double* q, double* qd) const;

 private:
  std::shared_ptr<const Trajectory> approach_, brake_, back_;
  std::vector<double> q_end_;
  double contact_, back_start_, end_;
};

// Per interval [t0[k], t1[k]] of n, the largest of the bounds (row-major (pieces, dofs))
// of the pieces [starts[p], ends[p]] it overlaps, and 0 (numpy.maximum's: NaN wins), into
// the row-major (n, dofs) out: a timeline's bound on |qdd| over each interval.
void interval_bounds(const double* t0, const double* t1, std::size_t n, const double* starts,
                     const double* ends, const double* bounds, std::size_t pieces,
                     std::size_t dofs, double* out);

}  // namespace flyswatter

namespace nanobind {
class module_;
}

namespace flyswatter {

// The Python classes of these trajectories in the compiled module (trajectory_bindings.cpp).
void bind_trajectories(nanobind::module_& m);

}  // namespace flyswatter

// Ruckig's time-optimal, jerk-limited motions, computed in the core from Ruckig's own C++
// sources (built with the core, CMakeLists.txt): to a target state (the position
// interface) and to rest (the velocity interface), each kept as Ruckig's trajectory (its
// own state at a time) and as its phases (RuckigPhases, which the proofs sample). This
// header includes none of Ruckig's, which are C++20: the rest of the core is C++17.
#pragma once

#include <memory>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "trajectories.hpp"

namespace flyswatter {

// Ruckig found no trajectory for the input: its own error, or a result that is none.
class RuckigFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Per-joint bounds [rad/s, rad/s^2, rad/s^3], one value per joint each.
struct JerkLimits {
  std::vector<double> velocity, acceleration, jerk;
};

// A joint state [rad, rad/s, rad/s^2], one value per joint each.
struct JointState {
  std::vector<double> q, qd, qdd;
};

// One section of Ruckig's (no waypoints): its trajectory and its phases.
class RuckigMotion {
 public:
  RuckigMotion(const RuckigMotion&) = delete;
  RuckigMotion& operator=(const RuckigMotion&) = delete;
  ~RuckigMotion();

  int dofs() const;
  double duration() const;

  // (q, qd, qdd) at t, clamped to [0, duration]: Ruckig's Trajectory::at_time.
  void at_time(double t, double* q, double* qd, double* qdd) const;

  // The phases, as the proofs and the samples read them.
  std::shared_ptr<const RuckigPhases> phases() const { return phases_; }

  // (dofs,) max |qd| and (dofs,) max |qdd| over the whole trajectory, exact: from the
  // phases, the brake pre-trajectory's included. In a phase of constant jerk j, qdd is
  // linear, so |qdd| is largest at an end, and qd is quadratic, largest at an end or where
  // qdd = a + j tau vanishes inside.
  std::pair<std::vector<double>, std::vector<double>> peak_rates() const;

  struct Impl;  // Ruckig's trajectory

 private:
  friend std::shared_ptr<RuckigMotion> make_motion(std::unique_ptr<Impl> impl);
  explicit RuckigMotion(std::unique_ptr<Impl> impl);

  std::unique_ptr<Impl> impl_;
  std::shared_ptr<const RuckigPhases> phases_;
};

// The time-optimal motion from `start` to `target` within `limits`, at least
// `minimum_duration` [s] long if given (Ruckig's position interface).
// Throws RuckigFailure when Ruckig finds none, std::invalid_argument on mismatched sizes.
std::shared_ptr<RuckigMotion> ruckig_reach(const JointState& start, const JointState& target,
                                           const JerkLimits& limits,
                                           std::optional<double> minimum_duration);

// The time-optimal brake from `start` to rest (Ruckig's velocity interface).
std::shared_ptr<RuckigMotion> ruckig_stop(const JointState& start, const JerkLimits& limits);

// Where a motion's end is put: the middle of a control period `period` [s], the motion
// starting at `offset` [s]; `tries` middles are tried from the first at or after the
// time-optimal end (`tolerance` [s] from it counts as on it); `least` [s]: the motion
// lasts at least this, if given (a continued motion's aim).
struct Alignment {
  double period = 0.0, offset = 0.0, tolerance = 0.0;
  int tries = 0;
  std::optional<double> least;
};

// The time-optimal motion to `target` with its end moved to the middle of a control
// period (HitMotions.aligned): the natural motion if its end is there, else Ruckig's
// motion of the duration that ends there, for the first middle it can end on exactly.
// Throws RuckigFailure when Ruckig finds no motion or none ends on a middle.
std::shared_ptr<RuckigMotion> aligned_reach(const JointState& start, const JointState& target,
                                            const JerkLimits& limits, const Alignment& alignment);

// A hit's approach from rest at `q_start` to (q, qd) (HitMotions.approach): aligned, its
// final acceleration `braking` times the first of `scales` Ruckig can end on, else zero.
// Returns the motion and its final acceleration.
std::pair<std::shared_ptr<RuckigMotion>, std::vector<double>> hit_approach(
    const std::vector<double>& q_start, const std::vector<double>& q,
    const std::vector<double>& qd, const std::vector<double>& braking,
    const std::vector<double>& scales, const JerkLimits& limits, const Alignment& alignment);

// After a hit at (q, qd, qdd): the time-optimal brake to rest, then the time-optimal
// return from where it stops to rest at `q_start` (HitMotions.motion).
std::pair<std::shared_ptr<RuckigMotion>, std::shared_ptr<RuckigMotion>> brake_and_return(
    const JointState& hit, const std::vector<double>& q_start, const JerkLimits& limits);

}  // namespace flyswatter

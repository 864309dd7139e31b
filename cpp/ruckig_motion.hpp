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

}  // namespace flyswatter

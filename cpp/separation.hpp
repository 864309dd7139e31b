// The plate clear of the flying ball just after contact, proven to second order
// (src/flyswatter/safety/separation.py's module docstring derives the bound): the gaps
// h_k = s_k a_k . (c - o) - e_k - r between the ball's centre c and the plate's planes, their
// rate and curvature at samples of the motion after contact, and a bound on their third
// derivative over each interval between samples; unproven intervals are split at their
// middle. Every operation is the NumPy reference's (tests/reference/separation.py), in its
// order, so that both prove the same windows and fail at the same samples.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include "dynamics.hpp"
#include "trajectories.hpp"

namespace flyswatter {

// The ball's flight after contact: its centre and velocity at contact [m, m/s, world] and
// gravity along world z [m/s^2].
struct Flight {
  Eigen::Vector3d fly, launch;
  double gravity = 0.0;
};

// The motion and the gaps' terms at samples, row-major along the samples: the joints' qd and
// qdd (n, nv), a_k . d and its first two time derivatives per plate axis (n, 3), and |d|,
// |d'| (n,), with d = c - o the ball's centre from the tip; and gravity [m/s^2] along z.
struct SeparationSamples {
  std::vector<double> t, qd, qdd, dot, rate, curvature, d0, d1;
  double gravity = 0.0;
  double contact = 0.0;  // [s], the instant the samples' time since contact is counted from
};

// The proof's numbers that are not the model's: the separation module's constants.
struct SeparationSettings {
  std::vector<double> first_samples;  // the first samples, as shares of the span after contact
  double rounding = 0.0;              // [m] the gap may be this much below zero
  // [m/s^2] the gap must open at least this fast: at u [s] after contact it is proven at
  // least opening u^2 / 2 (a plan whose plate closes on the ball again, however slightly,
  // has the executed plate strike it twice)
  double opening = 0.0;
  double min_interval = 0.0;          // [s] an interval this short that is unproven fails
  int max_rounds = 0;                 // of splitting
};

class SeparationProof {
 public:
  // dynamics: its model (copied); tip_joint and tip_placement: the
  // tip frame's parent joint and placement in it (the plate's centre and axes); reach (nv,):
  // no point of the plate is farther than this from joint i's axis [m]; jerk (nv,): the
  // motion's jerk limits after contact, their rounding slack included [rad/s^3]; offset (3,):
  // the plate's half extents plus the ball's radius [m].
  SeparationProof(const InverseDynamics& dynamics, int tip_joint,
                  const pinocchio::SE3& tip_placement, Eigen::VectorXd reach,
                  Eigen::VectorXd jerk, Eigen::Vector3d offset, SeparationSettings settings);

  int nv() const { return model_.nv; }

  // None if the ball stays clear of the plate over [contact, until] by the opening margin,
  // else the time [s] of the first sample where it is not (or of the interval that could not be proven); pieces:
  // the motion after contact, in order from the contact, then at rest where the last ends.
  std::optional<double> prove(const std::vector<std::shared_ptr<const Trajectory>>& pieces,
                              double contact, double until, const Flight& flight);

  // The samples at n times [s], appended to `out`.
  void values(const std::vector<std::shared_ptr<const Trajectory>>& pieces, double contact,
              const double* times, std::size_t n, const Flight& flight, SeparationSamples& out);

  // A bound on every |h_k'''| over the interval between samples `first` and `second`
  // [m/s^3]: the joints' speed, acceleration and jerk bounded from both ends.
  double third_derivative_bound(const SeparationSamples& samples, std::size_t first,
                                std::size_t second, double span) const;

 private:
  // (h_k, h_k', h_k'') of sample m on the side of plane k the ball is on.
  void heights(const SeparationSamples& samples, std::size_t m, double* g, double* rate,
               double* curvature) const;

  // Whether sample m fails: no h_k at least -rounding (a NaN fails).
  bool below(const SeparationSamples& samples, std::size_t m) const;

  // Whether the interval [t[first], t[second]] is proven from both of its ends.
  bool proven(const SeparationSamples& samples, std::size_t first, std::size_t second) const;

  pinocchio::Model model_;
  pinocchio::Data data_;
  pinocchio::JointIndex tip_joint_;
  pinocchio::SE3 tip_placement_;
  Eigen::VectorXd reach_, jerk_;
  Eigen::Vector3d offset_;
  SeparationSettings settings_;
  std::vector<double> q_, qd_, qdd_;  // one sample's joints, reused
};

// min over u in [0, span] of g + rate u + curvature u^2 / 2 - L u^3 / 6 (L > 0): at the
// ends and at the stationary points inside, as the reference's _cubic_minimum.
double cubic_minimum(double g, double rate, double curvature, double L, double span);

}  // namespace flyswatter

// The torque check of a planned motion: the motors' torques of the velocity commands the
// simulator sends, one per control period, and their peak over the torque limits. The peak
// is the exact one (Pinocchio's RNEA at the periods that can hold it), found with far fewer
// RNEA calls than periods: spans of periods whose proven bound (interval arithmetic over the
// span's states) cannot reach the peak found so far are never evaluated one by one.
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "dynamics.hpp"
#include "trajectories.hpp"

namespace flyswatter {

// The velocity commands of a timeline, one per control period `period` [s]: the
// configurations at t_k = k period (k = 0..periods), the command of period k the average
// velocity (q_{k+1} - q_k) / period over it, the hit velocity in the period `contact` that
// holds the contact, and at rest (zero) from t_periods on. Row r (r = 0..periods - 1) is the
// state the torques are measured at, at t_{r+1}: (q_{r+1}, qd_{r+1}) and the command
// acceleration (qd_{r+1} - qd_r) / (t_{r+1} - t_r). Row-major (periods, dofs) each, computed
// with the operations of MotionCheck's NumPy form, in its order.
struct CommandStates {
  std::vector<double> q, qd, qdd;
};

CommandStates command_states(const Timeline& timeline, double period, std::size_t periods,
                             std::size_t contact, const double* qd_hit);

// The peak of a batch of states, how many of them the exact RNEA was run on and how many
// spans of them were bounded.
struct CommandPeak {
  double ratio = 0.0;  // max_k,i |tau_i(k)| / limit_i; NaN if a torque is NaN
  std::size_t evaluated = 0;
  std::size_t bounded = 0;
};

class CommandTorques {
 public:
  // The inverse dynamics (its model, damping and limits) whose peaks are computed; a model
  // with a joint other than revolute has no bounds, and every state is evaluated.
  explicit CommandTorques(const InverseDynamics& dynamics);

  int nv() const { return dynamics_.nv(); }

  // The exact peak of InverseDynamics::peak over the n row-major (n, nv) states, best
  // first: spans of states ordered by their bound, split while longer than a few states,
  // evaluated exactly only while their bound is above the largest ratio found. The search
  // stops at the first evaluated ratio above `above`: a check that refuses such a peak needs
  // no more of it (the ratio returned is then one the states reach, not their peak).
  CommandPeak peak(const double* q, const double* qd, const double* qdd, std::size_t n,
                   double above = std::numeric_limits<double>::infinity());

  // Per joint (nv values into `ratios`), an upper bound on |tau_i| / limit_i at every state
  // inside the box that the n states span (each coordinate from its smallest to its largest
  // value), as the floating-point RNEA computes it. +inf where nothing is proven (no bounds
  // for the model, a value that is not finite or beyond the kBounded* below).
  void bound(const double* q, const double* qd, const double* qdd, std::size_t n,
             double* ratios) const;

  // States beyond these are not bounded: [rad], [rad/s], [rad/s^2]. Far above any planned
  // motion's (a hit period's command acceleration included), they keep the float RNEA's
  // rounding within the bounds' margin for it.
  static constexpr double kBoundedAngle = 1e3;
  static constexpr double kBoundedSpeed = 1e2;
  static constexpr double kBoundedAcceleration = 1e4;

 private:
  // One revolute joint's numbers, for the interval RNEA.
  struct Joint {
    int parent = 0;                 // 0: the universe
    Eigen::Matrix3d rotation;       // of the joint's placement in its parent
    Eigen::Vector3d translation;    // of the same
    Eigen::Vector3d axis;           // unit, in the joint frame
    double mass = 0.0;
    Eigen::Vector3d lever;          // centre of mass, in the joint frame
    Eigen::Matrix3d inertia;        // rotational, about the centre of mass
  };

  // The largest bound of `bound` over the joints, +inf if any is not finite.
  double span_bound(const double* q, const double* qd, const double* qdd, std::size_t n) const;

  InverseDynamics dynamics_;
  std::vector<Joint> joints_;  // empty when the model cannot be bounded
  Eigen::VectorXd armature_, damping_, limits_;
  Eigen::Vector3d gravity_;
};

}  // namespace flyswatter

namespace nanobind {
class module_;
}

namespace flyswatter {

// The Python class of the torque check in the compiled module (command_torques_bindings.cpp),
// bound after InverseDynamics and Timeline, which it takes.
void bind_command_torques(nanobind::module_& m);

}  // namespace flyswatter

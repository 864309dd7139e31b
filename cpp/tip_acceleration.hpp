// The swatter tip's acceleration terms and the hit's braking acceleration: Pinocchio's
// forward kinematics with velocities, the tip frame's classical acceleration and Jacobian
// (world axes at the tip), and the minimum-norm joint acceleration of the five hit tasks.
#pragma once

#include <Eigen/Core>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include "dynamics.hpp"

namespace flyswatter {

// What the tip's classical acceleration at (q, qd) is made of: J qdd + [linear; angular].
struct TipTerms {
  Eigen::Matrix3d rotation;                        // R_world_tip
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;  // LOCAL_WORLD_ALIGNED, (6, nv)
  Eigen::Vector3d linear, angular;                 // the bias (qdd = 0)
};

class TipAcceleration {
 public:
  // The model of `dynamics` with one frame added: the tip, fixed to joint `parent` at
  // `placement` (the frame's placement in the joint's).
  TipAcceleration(const InverseDynamics& dynamics, int parent, const pinocchio::SE3& placement);

  int nv() const { return model_.nv; }

  TipTerms terms(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

  // The joint accelerations whose tip acceleration is `tip` (3, world) with no tilt or roll
  // acceleration (the tip's y and z axes): the minimum-norm solution of the five tasks
  // J5 qdd = a5 - J5dot qd, as numpy.linalg.pinv solves it (singular values below 1e-15 of
  // the largest left out); scaled by margin / r when its largest ratio r to `limits` is
  // above `margin`.
  Eigen::VectorXd hit_acceleration(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                   const Eigen::Vector3d& tip, const Eigen::VectorXd& limits,
                                   double margin);

 private:
  pinocchio::Model model_;
  pinocchio::Data data_;
  pinocchio::FrameIndex frame_;
};

}  // namespace flyswatter

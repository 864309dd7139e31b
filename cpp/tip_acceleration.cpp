#include "tip_acceleration.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/SVD>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/multibody/frame.hpp>

namespace flyswatter {

namespace {
constexpr double kPinvCutoff = 1e-15;  // numpy.linalg.pinv's default rcond
constexpr int kTilt = 1, kRoll = 2;    // the tip axes whose rotations tilt and roll the plate
}  // namespace

TipAcceleration::TipAcceleration(const InverseDynamics& dynamics, int parent,
                                 const pinocchio::SE3& placement)
    : model_(dynamics.model()) {
  if (parent <= 0 || parent >= model_.njoints) {
    throw std::invalid_argument("the tip's parent must be a joint of the model (1 to " +
                                std::to_string(model_.njoints - 1) + ")");
  }
  frame_ = model_.addFrame(pinocchio::Frame("tip", static_cast<pinocchio::JointIndex>(parent),
                                            placement, pinocchio::OP_FRAME));
  data_ = pinocchio::Data(model_);
}

TipTerms TipAcceleration::terms(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  if (q.size() != model_.nq || qd.size() != model_.nv) {
    throw std::invalid_argument("q and qd must have " + std::to_string(model_.nv) + " values");
  }
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model_.nv);
  pinocchio::forwardKinematics(model_, data_, q, qd, zero);
  const pinocchio::Motion bias = pinocchio::getFrameClassicalAcceleration(
      model_, data_, frame_, pinocchio::LOCAL_WORLD_ALIGNED);
  TipTerms out;
  out.jacobian.setZero(6, model_.nv);
  pinocchio::computeFrameJacobian(model_, data_, q, frame_, pinocchio::LOCAL_WORLD_ALIGNED,
                                  out.jacobian);
  out.rotation = pinocchio::updateFramePlacement(model_, data_, frame_).rotation();
  out.linear = bias.linear();
  out.angular = bias.angular();
  return out;
}

Eigen::VectorXd TipAcceleration::hit_acceleration(const Eigen::VectorXd& q,
                                                  const Eigen::VectorXd& qd,
                                                  const Eigen::Vector3d& tip,
                                                  const Eigen::VectorXd& limits, double margin) {
  if (limits.size() != model_.nv) {
    throw std::invalid_argument("limits must have " + std::to_string(model_.nv) + " values");
  }
  const TipTerms t = terms(q, qd);
  Eigen::MatrixXd J5(5, model_.nv);
  Eigen::VectorXd a5(5);
  J5.topRows<3>() = t.jacobian.topRows<3>();
  a5.head<3>() = tip - t.linear;
  const int axes[2] = {kTilt, kRoll};
  for (int r = 0; r < 2; ++r) {
    const Eigen::Vector3d axis = t.rotation.col(axes[r]);
    J5.row(3 + r) = axis.transpose() * t.jacobian.bottomRows<3>();
    a5[3 + r] = -axis.dot(t.angular);
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J5, Eigen::ComputeThinU | Eigen::ComputeThinV);
  svd.setThreshold(kPinvCutoff);
  Eigen::VectorXd qdd = svd.solve(a5);
  double ratio = 0.0;
  for (Eigen::Index i = 0; i < qdd.size(); ++i) {
    const double r = std::abs(qdd[i]) / limits[i];
    if (std::isnan(r) || r > ratio) ratio = r;  // a NaN stays, as numpy's max keeps it
  }
  if (ratio > margin) {
    for (Eigen::Index i = 0; i < qdd.size(); ++i) qdd[i] = qdd[i] / ratio * margin;
  }
  return qdd;
}

}  // namespace flyswatter

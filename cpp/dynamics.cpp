#include "dynamics.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/joint/joints.hpp>

namespace flyswatter {
namespace {

pinocchio::JointModel make_joint(const std::string& type, const Eigen::Vector3d& axis) {
  using namespace pinocchio;
  if (type == "JointModelRX") return JointModelRX();
  if (type == "JointModelRY") return JointModelRY();
  if (type == "JointModelRZ") return JointModelRZ();
  if (type == "JointModelRevoluteUnaligned") return JointModelRevoluteUnaligned(axis);
  if (type == "JointModelPX") return JointModelPX();
  if (type == "JointModelPY") return JointModelPY();
  if (type == "JointModelPZ") return JointModelPZ();
  if (type == "JointModelPrismaticUnaligned") return JointModelPrismaticUnaligned(axis);
  throw std::invalid_argument("unsupported joint type " + type);
}

}  // namespace

pinocchio::Model build_model(const ModelNumbers& numbers) {
  const auto njoints = static_cast<Eigen::Index>(numbers.parents.size());
  if (njoints < 1 || static_cast<Eigen::Index>(numbers.joint_types.size()) != njoints ||
      numbers.axes.rows() != njoints || numbers.placements.rows() != njoints ||
      numbers.masses.size() != njoints || numbers.levers.rows() != njoints ||
      numbers.rotational.rows() != njoints) {
    throw std::invalid_argument("the model's arrays must have one row per joint");
  }
  pinocchio::Model model;
  for (Eigen::Index i = 1; i < njoints; ++i) {
    const int parent = numbers.parents[static_cast<std::size_t>(i)];
    if (parent < 0 || parent >= i) {
      throw std::invalid_argument("a joint's parent must come before it");
    }
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(
        numbers.placements.row(i).data());
    const Eigen::Vector3d p = numbers.placements.row(i).tail<3>().transpose();
    const pinocchio::SE3 placement(Eigen::Matrix3d(R), p);
    const pinocchio::JointModel joint =
        make_joint(numbers.joint_types[static_cast<std::size_t>(i)], numbers.axes.row(i));
    const auto id = model.addJoint(static_cast<pinocchio::JointIndex>(parent), joint, placement,
                                   "joint_" + std::to_string(i));
    // assigned, not appended: appending to the joint's zero inertia would recompute the
    // centre of mass and could change its last bits
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> I(
        numbers.rotational.row(i).data());
    model.inertias[id] = pinocchio::Inertia(numbers.masses[i], numbers.levers.row(i).transpose(),
                                            pinocchio::Symmetric3(Eigen::Matrix3d(I)));
  }
  if (numbers.armature.size() != model.nv) {
    throw std::invalid_argument("the armature must have one value per velocity");
  }
  model.armature = numbers.armature;
  model.gravity.linear(numbers.gravity);
  model.gravity.angular().setZero();
  return model;
}

InverseDynamics::InverseDynamics(pinocchio::Model model, Eigen::VectorXd damping,
                                 Eigen::VectorXd limits)
    : model_(std::move(model)),
      data_(model_),
      damping_(std::move(damping)),
      limits_(std::move(limits)) {
  if (model_.nq != model_.nv) {
    throw std::invalid_argument("the model's configurations must be its joint angles (nq == nv)");
  }
  if (damping_.size() != model_.nv || limits_.size() != model_.nv) {
    throw std::invalid_argument("damping and limits must have one value per joint");
  }
  if (!(limits_.array() > 0.0).all()) {
    throw std::invalid_argument("the torque limits must be positive");
  }
}

void InverseDynamics::torques(const double* q, const double* v, const double* a, std::size_t n,
                              double* tau) {
  const Eigen::Index nv = model_.nv;
  using Row = Eigen::Map<const Eigen::VectorXd>;
  for (std::size_t k = 0; k < n; ++k) {
    const auto offset = static_cast<std::ptrdiff_t>(k) * nv;
    const Row qk(q + offset, nv), vk(v + offset, nv), ak(a + offset, nv);
    pinocchio::rnea(model_, data_, qk, vk, ak);
    Eigen::Map<Eigen::VectorXd>(tau + offset, nv) = data_.tau + damping_.cwiseProduct(vk);
  }
}

TorquePeak InverseDynamics::peak(const double* q, const double* v, const double* a,
                                 std::size_t n) {
  const Eigen::Index nv = model_.nv;
  using Row = Eigen::Map<const Eigen::VectorXd>;
  TorquePeak peak;
  for (std::size_t k = 0; k < n; ++k) {
    const auto offset = static_cast<std::ptrdiff_t>(k) * nv;
    const Row qk(q + offset, nv), vk(v + offset, nv), ak(a + offset, nv);
    pinocchio::rnea(model_, data_, qk, vk, ak);
    for (Eigen::Index i = 0; i < nv; ++i) {
      const double ratio = std::abs(data_.tau[i] + damping_[i] * vk[i]) / limits_[i];
      // the first sample at the peak; a NaN makes the peak NaN, as numpy's max does
      if (peak.sample < 0 || ratio > peak.ratio || (std::isnan(ratio) && !std::isnan(peak.ratio))) {
        peak = {ratio, static_cast<std::ptrdiff_t>(k), static_cast<int>(i)};
      }
    }
  }
  return peak;
}

}  // namespace flyswatter

// The motors' inverse dynamics of a batch of samples: Pinocchio's RNEA, the drives'
// viscous friction, and the peak of |tau| over the torque limits.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

namespace flyswatter {

// The numbers of a Pinocchio model that its inverse dynamics depends on, joint by joint
// (index 0 is the universe and is skipped): handed over from the Python model so that both
// sides compute with the same model.
struct ModelNumbers {
  std::vector<int> parents;                    // (njoints,) each joint's parent joint
  std::vector<std::string> joint_types;        // (njoints,) Pinocchio's short names
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> axes;          // (njoints, 3)
  Eigen::Matrix<double, Eigen::Dynamic, 12, Eigen::RowMajor> placements;   // R row-major, p
  Eigen::VectorXd masses;                      // (njoints,)
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> levers;        // (njoints, 3)
  Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor> rotational;    // 3x3 row-major
  Eigen::VectorXd armature;                    // (nv,)
  Eigen::Vector3d gravity;                     // linear gravity [m/s^2]
};

// A Pinocchio model of revolute and prismatic joints built from those numbers.
pinocchio::Model build_model(const ModelNumbers& numbers);

// Where the largest |tau_i| / limit_i of a batch is.
struct TorquePeak {
  double ratio = 0.0;
  std::ptrdiff_t sample = -1;  // row of the batch; -1 for an empty batch
  int joint = -1;
};

class InverseDynamics {
 public:
  // damping: (nv,) viscous friction [N m s/rad], added as damping * v; limits: (nv,) [N m].
  InverseDynamics(pinocchio::Model model, Eigen::VectorXd damping, Eigen::VectorXd limits);

  int nv() const { return model_.nv; }
  const pinocchio::Model& model() const { return model_; }
  const Eigen::VectorXd& damping() const { return damping_; }
  const Eigen::VectorXd& limits() const { return limits_; }

  // tau (n, nv), row-major, of the row-major (n, nv) batches q, v, a.
  void torques(const double* q, const double* v, const double* a, std::size_t n, double* tau);

  // The largest |tau_i| / limit_i over the batch, and where.
  TorquePeak peak(const double* q, const double* v, const double* a, std::size_t n);

 private:
  pinocchio::Model model_;
  pinocchio::Data data_;
  Eigen::VectorXd damping_;
  Eigen::VectorXd limits_;
};

}  // namespace flyswatter

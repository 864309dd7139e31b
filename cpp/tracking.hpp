// The tracking controller's command of one control period (flyswatter.controllers): the
// tip's kinematics, the task rows, the null-space repulsion and the task-priority step.
//
// Every operation up to the task-priority step is the one the Python controller makes, in
// its order: Pinocchio's kinematics, scalar arithmetic, and the very BLAS products NumPy and
// SciPy call (SciPy's routines, by their function pointers, with the layouts and
// transposition flags NumPy hands them). The step itself is the Python controller's SVD
// (LAPACK's dgesvd) near a singularity only: where every singular value of the task
// Jacobian is above the threshold, the step is the pseudo-inverse's, which a Cholesky
// factor of J J^T gives at a fraction of the SVD's cost, equal to it to rounding.
#pragma once

#include <cstddef>

#include <Eigen/Core>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/spatial/se3.hpp>

namespace flyswatter {

// Fortran BLAS and LAPACK routines (SciPy's cython_blas and cython_lapack export them).
using Dgemv = void(char*, int*, int*, double*, double*, int*, double*, int*, double*, double*,
                   int*);
using Dgemm = void(char*, char*, int*, int*, int*, double*, double*, int*, double*, int*, double*,
                   double*, int*);
using Dgesvd = void(char*, char*, int*, int*, double*, int*, double*, double*, int*, double*, int*,
                    double*, int*, int*);

struct LinearAlgebra {
  Dgemv* dgemv = nullptr;
  Dgemm* dgemm = nullptr;
  Dgesvd* dgesvd = nullptr;
};

// The controller's numbers (flyswatter.controllers.base.Controller and its modes).
struct TrackingGains {
  double task_gain = 0.0;         // lambda [1/s]
  double gamma = 0.0;             // the SVD inverse's singular-value threshold
  double repulsion_gain = 0.0;    // factor of every repulsion force
  double repulsion_decay = 0.0;   // [m], of the ground forces
  double base_radius = 0.0;       // [m]
  bool base_exponential = false;  // the tip-base force fades with base_decay (else 0.1 / d)
  double base_decay = 0.0;        // [m]
  bool feedforward = false;       // command the reference velocity plus the correction
  Eigen::VectorXd speed_limit;    // (nv,) [rad/s]; empty: no limiter
};

class TrackingStep {
 public:
  // The arm's model (a 6-joint chain), the tip frame and the elbow frame as (parent joint,
  // placement in it).
  TrackingStep(pinocchio::Model model, int tip_joint, const pinocchio::SE3& tip, int elbow_joint,
               const pinocchio::SE3& elbow, TrackingGains gains, LinearAlgebra routines);

  // qd (6,) for the period from q (6,) toward the reference: 6 tasks (full) or 5 (the hit),
  // the reference velocity qd_d (6,), the reference tip position (3,), rotation (3, 3)
  // row-major and twist (6,: linear, angular). Returns LAPACK's info (0: done).
  int command(const double* q, int tasks, const double* qd_d, const double* position,
              const double* rotation, const double* twist, double* qd);

  // How many commands took the SVD's step (near or at a singularity), since construction.
  std::size_t svd_steps() const { return svd_steps_; }

  // The tip's placement at q (6,): Pinocchio's forward kinematics and frame placement, as
  // SwatterRobot.tip_placement computes it.
  pinocchio::SE3 tip_placement(const double* q);

 private:
  using RowMatrix6 = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;

  // x (tasks,) and the task Jacobian J_ (tasks rows, row-major) from the tip's state.
  void task_rows(int tasks, const double* position, const double* rotation, const double* twist,
                 double* x);
  // the null-space task: the repulsion's joint "torques" (6,)
  void repulsion(double* secondary) const;
  // step (6,) = J^+ (x - J secondary), J's first `tasks` rows, with J^+ = J^T (J J^T)^-1,
  // if every singular value of J is above gamma sqrt(1 + kAboveThreshold) (J J^T - gamma^2
  // (1 + kAboveThreshold) I has a Cholesky factor); false (step untouched) otherwise.
  bool full_rank_step(int tasks, const double* x, const double* secondary, double* step) const;
  // qd (6,) of the step: plus qd_d with feed-forward, then the limiter; returns 0
  int feed_and_limit(const double* qd_d, double* qd) const;
  // y = op(A) x by BLAS's dgemv on column-major A (m, n) with leading dimension lda
  void gemv(char trans, int m, int n, const double* a, int lda, const double* x, double* y) const;

  pinocchio::Model model_;
  pinocchio::Data data_;
  int tip_joint_, elbow_joint_;
  pinocchio::SE3 tip_, elbow_;
  TrackingGains gains_;
  LinearAlgebra blas_;
  // this period's tip state, and the task Jacobian (row-major, the rows in use)
  pinocchio::SE3 oMtip_;
  Eigen::Vector3d elbow_position_;
  RowMatrix6 J_tip_, J_origin_, J_;
  std::size_t svd_steps_ = 0;
};

}  // namespace flyswatter

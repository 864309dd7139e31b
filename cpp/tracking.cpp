#include "tracking.hpp"

#include <math.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <Eigen/Cholesky>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

namespace flyswatter {
namespace {

// Python's x ** y: the C library's pow, called. A compiler folds pow(x, 2.0) into x * x,
// which the library's pow, within half an ulp but not always correctly rounded, need not be.
double (*volatile libm_pow)(double, double) = &::pow;

// np.sign: -1, 0 or 1, NaN for NaN (and +0 for -0)
double sign(double x) {
  if (x > 0.0) return 1.0;
  if (x < 0.0) return -1.0;
  return x == 0.0 ? 0.0 : x;
}

// How far above gamma^2, relatively, the smallest eigenvalue of J J^T must be proven for the
// Cholesky step: far above the rounding of forming and factoring J J^T (about 1e-15 of its
// norm here), so that LAPACK's smallest singular value is then above gamma too, and the SVD
// step would have taken the same branch (1 / s_i for every i).
constexpr double kAboveThreshold = 1e-6;

// J J^T and its kin: at most 6 x 6, on the stack
using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, 6, 6>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, 6, 1>;

}  // namespace

TrackingStep::TrackingStep(pinocchio::Model model, int tip_joint, const pinocchio::SE3& tip,
                           int elbow_joint, const pinocchio::SE3& elbow, TrackingGains gains,
                           LinearAlgebra routines)
    : model_(std::move(model)),
      data_(model_),
      tip_joint_(tip_joint),
      elbow_joint_(elbow_joint),
      tip_(tip),
      elbow_(elbow),
      gains_(std::move(gains)),
      blas_(routines) {
  if (model_.nq != 6 || model_.nv != 6) {
    throw std::invalid_argument("the tracking step is for a 6-joint arm (nq == nv == 6)");
  }
  for (const int joint : {tip_joint_, elbow_joint_}) {
    if (joint < 1 || joint >= model_.njoints) {
      throw std::invalid_argument("the tip's and the elbow's joints must be joints of the model");
    }
  }
  if (gains_.speed_limit.size() != 0 &&
      (gains_.speed_limit.size() != 6 || !(gains_.speed_limit.array() > 0.0).all())) {
    throw std::invalid_argument("the speed limits must be 6 positive numbers (or none)");
  }
  if (blas_.dgemv == nullptr || blas_.dgemm == nullptr || blas_.dgesvd == nullptr) {
    throw std::invalid_argument("the BLAS and LAPACK routines must all be given");
  }
}

void TrackingStep::gemv(char trans, int m, int n, const double* a, int lda, const double* x,
                        double* y) const {
  double one = 1.0, zero = 0.0;
  int inc = 1;
  blas_.dgemv(&trans, &m, &n, &one, const_cast<double*>(a), &lda, const_cast<double*>(x), &inc,
              &zero, y, &inc);
}

void TrackingStep::task_rows(int tasks, const double* position, const double* rotation,
                             const double* twist, double* x) {
  const double gain = gains_.task_gain;
  const Eigen::Matrix3d& R = oMtip_.rotation();
  const Eigen::Vector3d& p = oMtip_.translation();
  // Rd(i, j) of the row-major reference rotation
  const auto Rd = [rotation](int i, int j) { return rotation[3 * i + j]; };
  for (int i = 0; i < 3; ++i) x[i] = twist[i] + gain * (position[i] - p[i]);
  if (tasks == 6) {
    // e_o: the columns' cross products summed in column order, halved
    double e[3];
    e[0] = (R(1, 0) * Rd(2, 0) - R(2, 0) * Rd(1, 0)) + (R(1, 1) * Rd(2, 1) - R(2, 1) * Rd(1, 1)) +
           (R(1, 2) * Rd(2, 2) - R(2, 2) * Rd(1, 2));
    e[1] = (R(2, 0) * Rd(0, 0) - R(0, 0) * Rd(2, 0)) + (R(2, 1) * Rd(0, 1) - R(0, 1) * Rd(2, 1)) +
           (R(2, 2) * Rd(0, 2) - R(0, 2) * Rd(2, 2));
    e[2] = (R(0, 0) * Rd(1, 0) - R(1, 0) * Rd(0, 0)) + (R(0, 1) * Rd(1, 1) - R(1, 1) * Rd(0, 1)) +
           (R(0, 2) * Rd(1, 2) - R(1, 2) * Rd(0, 2));
    for (int i = 0; i < 3; ++i) x[3 + i] = twist[3 + i] + gain * (0.5 * e[i]);
    J_ = J_tip_;
    return;
  }
  // the hit: the plate normal's error, the tilt and roll rows (w @ R[:, 1:3]), and the
  // adjusted Jacobian's rows R[:, 1:3]^T J_tip[3:], as NumPy's dgemv and dgemm compute them
  const double e_n[3] = {R(1, 0) * Rd(2, 0) - R(2, 0) * Rd(1, 0),
                         R(2, 0) * Rd(0, 0) - R(0, 0) * Rd(2, 0),
                         R(0, 0) * Rd(1, 0) - R(1, 0) * Rd(0, 0)};
  double w[3];
  for (int i = 0; i < 3; ++i) w[i] = twist[3 + i] + gain * e_n[i];
  gemv('T', 3, 2, R.data() + 3, 3, w, x + 3);
  J_.topRows<3>() = J_tip_.topRows<3>();
  char no = 'N';
  int m = 6, n = 2, k = 3, ldb = 6, lda = 3, ldc = 6;
  double one = 1.0, zero = 0.0;
  // row-major C (2, 6) = A (2, 3) B (3, 6) is column-major C^T = B^T A^T
  blas_.dgemm(&no, &no, &m, &n, &k, &one, J_tip_.data() + 18, &ldb,
              const_cast<double*>(R.data() + 3), &lda, &zero, J_.data() + 18, &ldc);
}

void TrackingStep::repulsion(double* secondary) const {
  const Eigen::Vector3d& tip = oMtip_.translation();
  const double t0 = tip[0], t1 = tip[1], t2 = tip[2];
  const double gain = gains_.repulsion_gain, decay = gains_.repulsion_decay;
  const double f_elbow = gain * std::exp(-elbow_position_[2] / decay);
  const double f_tip_ground = gain * std::exp(-t2 / decay);
  const double distance = std::sqrt(libm_pow(t0, 2.0) + libm_pow(t1, 2.0) + libm_pow(t2, 2.0));
  const double magnitude =
      gains_.base_exponential
          ? gain * std::exp(-(distance - gains_.base_radius) / gains_.base_decay)
          : gain * distance / libm_pow(std::max(distance, 1e-9), 2.0);
  const double f0 = magnitude * sign(t0), f1 = magnitude * sign(t1);
  const double f2 = magnitude * sign(t2) + f_tip_ground;
  const double e0 = elbow_position_[0], e1 = elbow_position_[1];
  const double force[3] = {f0, f1, f2 + f_elbow};
  const double moment[3] = {t1 * f2 - t2 * f1 + e1 * f_elbow, t2 * f0 - t0 * f2 - e0 * f_elbow,
                            t0 * f1 - t1 * f0};
  // J_origin^T [F; M] on the shoulder joints: force @ J[:3, :3] + moment @ J[3:, :3]
  double from_force[3], from_moment[3];
  gemv('N', 3, 3, J_origin_.data(), 6, force, from_force);
  gemv('N', 3, 3, J_origin_.data() + 18, 6, moment, from_moment);
  for (int i = 0; i < 3; ++i) secondary[i] = from_force[i] + from_moment[i];
  for (int i = 3; i < 6; ++i) secondary[i] = 0.0;
}

pinocchio::SE3 TrackingStep::tip_placement(const double* q) {
  pinocchio::forwardKinematics(model_, data_, Eigen::Map<const Eigen::Matrix<double, 6, 1>>(q));
  return data_.oMi[tip_joint_] * tip_;
}

int TrackingStep::command(const double* q, int tasks, const double* qd_d, const double* position,
                          const double* rotation, const double* twist, double* qd) {
  if (tasks != 5 && tasks != 6) throw std::invalid_argument("tasks must be 5 or 6");
  using namespace pinocchio;
  computeJointJacobians(model_, data_, Eigen::Map<const Eigen::Matrix<double, 6, 1>>(q));
  oMtip_ = data_.oMi[tip_joint_] * tip_;
  elbow_position_ = (data_.oMi[elbow_joint_] * elbow_).translation();
  J_tip_.setZero();
  getFrameJacobian(model_, data_, static_cast<JointIndex>(tip_joint_), tip_, LOCAL_WORLD_ALIGNED,
                   J_tip_);
  J_origin_.setZero();
  getFrameJacobian(model_, data_, static_cast<JointIndex>(tip_joint_), tip_, WORLD, J_origin_);

  double x[6], secondary[6];
  task_rows(tasks, position, rotation, twist, x);
  repulsion(secondary);
  if (gains_.feedforward) {  // the task step only corrects what the feed-forward leaves undone
    double fed[6];
    gemv('T', 6, tasks, J_.data(), 6, qd_d, fed);
    for (int i = 0; i < tasks; ++i) x[i] = x[i] - fed[i];
  }

  double step[6];
  if (full_rank_step(tasks, x, secondary, step)) {
    for (int i = 0; i < 6; ++i) qd[i] = secondary[i] + step[i];
    return feed_and_limit(qd_d, qd);
  }

  // at or near a singularity: the SVD of J as SciPy's dgesvd wrapper makes it (a
  // column-major copy, thin U and V^T) and the Python controller's step
  ++svd_steps_;
  int m = tasks, n = 6, lda = tasks, ldu = tasks, ldvt = tasks, info = 0;
  int lwork = std::max({3 * tasks + 6, 5 * tasks, 1});
  double a[36], s[6], u[36], vt[36], work[64];
  for (int i = 0; i < tasks; ++i)
    for (int j = 0; j < 6; ++j) a[i + tasks * j] = J_(i, j);
  char jobs = 'S';
  blas_.dgesvd(&jobs, &jobs, &m, &n, a, &lda, s, u, &ldu, vt, &ldvt, work, &lwork, &info);
  if (info != 0) return info;

  // the targeted removal: 1/s_i above gamma, s_i / gamma^2 below
  const double gamma = gains_.gamma;
  double s_inv[6];
  const bool none_below = s[tasks - 1] >= gamma;
  for (int i = 0; i < tasks; ++i) {
    if (none_below) {
      s_inv[i] = 1.0 / s[i];
    } else {
      s_inv[i] = s[i] >= gamma ? 1.0 / std::max(s[i], gamma) : s[i] / libm_pow(gamma, 2.0);
    }
  }
  // qd = secondary + V (S# U^T x - S# S V^T secondary)
  double along[6], across[6], inner[6];
  gemv('T', tasks, tasks, u, tasks, x, along);
  gemv('N', tasks, 6, vt, tasks, secondary, across);
  for (int i = 0; i < tasks; ++i) inner[i] = s_inv[i] * along[i] - s_inv[i] * s[i] * across[i];
  gemv('T', tasks, 6, vt, tasks, inner, step);
  for (int i = 0; i < 6; ++i) qd[i] = secondary[i] + step[i];
  return feed_and_limit(qd_d, qd);
}

bool TrackingStep::full_rank_step(int tasks, const double* x, const double* secondary,
                                  double* step) const {
  const auto J = J_.topRows(tasks);
  // Eigen's LLT takes a NaN pivot for a positive one: a NaN Jacobian goes to the SVD (which
  // fails on it, as the Python step does)
  if (!J.allFinite()) return false;
  // every singular value above gamma by the margin: J J^T - gamma^2 (1 + margin) I is
  // positive definite
  const Small A = J * J.transpose();
  Small shifted = A;
  shifted.diagonal().array() -= gains_.gamma * gains_.gamma * (1.0 + kAboveThreshold);
  if (Eigen::LLT<Small>(shifted).info() != Eigen::Success) return false;
  const Eigen::LLT<Small> factor(A);
  if (factor.info() != Eigen::Success) return false;
  // the step J^T (J J^T)^-1 (x - J secondary)
  const Eigen::Map<const Eigen::Matrix<double, 6, 1>> s(secondary);
  const SmallVector r = Eigen::Map<const SmallVector>(x, tasks) - J * s;
  Eigen::Map<Eigen::Matrix<double, 6, 1>> out(step);
  out.noalias() = J.transpose() * factor.solve(r);
  return true;
}

int TrackingStep::feed_and_limit(const double* qd_d, double* qd) const {
  if (gains_.feedforward) {
    for (int i = 0; i < 6; ++i) qd[i] = qd_d[i] + qd[i];
  }

  // the limiter: scaled down uniformly onto the speed limits, never above them
  const Eigen::VectorXd& limit = gains_.speed_limit;
  if (limit.size() == 0) return 0;
  double ratio = 0.0;
  bool nan = false;
  for (int i = 0; i < 6; ++i) {
    const double r = std::abs(qd[i]) / limit[i];
    if (std::isnan(r)) nan = true;
    ratio = i == 0 ? r : std::max(ratio, r);
  }
  if (nan) ratio = std::nan("");
  if (ratio <= 1.0) return 0;
  for (int i = 0; i < 6; ++i) qd[i] = std::clamp(qd[i] / ratio, -limit[i], limit[i]);
  return 0;
}

}  // namespace flyswatter

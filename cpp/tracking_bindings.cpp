// The Python bindings of the tracking step: one control period's command per call.
#include "tracking_bindings.hpp"

#include <nanobind/ndarray.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "array_rows.hpp"
#include "capsules.hpp"
#include "dynamics.hpp"
#include "tracking.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

using Vector = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Matrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

void check_length(const Vector& array, std::size_t length, const char* name) {
  if (array.shape(0) != length) {
    throw std::invalid_argument(std::string(name) + " must have " + std::to_string(length) +
                                " values");
  }
}

// A placement (12,): the rotation row by row, then the translation.
pinocchio::SE3 placement_of(const Vector& array, const char* name) {
  check_length(array, 12, name);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(array.data());
  return pinocchio::SE3(Eigen::Matrix3d(R), Eigen::Map<const Eigen::Vector3d>(array.data() + 9));
}

}  // namespace

void bind_tracking(nb::module_& m) {
  nb::class_<TrackingStep>(m, "TrackingStep",
                           "The tracking controller's command of one control period.")
      .def(
          "__init__",
          [](TrackingStep* self, std::vector<int> parents, std::vector<std::string> joint_types,
             const Matrix& axes, const Matrix& placements, int tip_joint, const Vector& tip,
             int elbow_joint, const Vector& elbow, double task_gain, double gamma,
             double repulsion_gain, double repulsion_decay, double base_radius,
             double base_decay, bool feedforward, const Vector& speed_limit,
             const nb::object& dgemv, const nb::object& dgemm, const nb::object& dgesvd) {
            ModelNumbers numbers;
            const auto n = static_cast<Eigen::Index>(parents.size());
            numbers.parents = std::move(parents);
            numbers.joint_types = std::move(joint_types);
            numbers.axes = rows_of<decltype(numbers.axes)>(axes, "axes", 3);
            numbers.placements = rows_of<decltype(numbers.placements)>(placements, "placements", 12);
            // the kinematics needs no inertia: zero bodies, no armature, no gravity
            numbers.masses = Eigen::VectorXd::Zero(n);
            numbers.levers = decltype(numbers.levers)::Zero(n, 3);
            numbers.rotational = decltype(numbers.rotational)::Zero(n, 9);
            numbers.armature = Eigen::VectorXd::Zero(std::max<Eigen::Index>(n - 1, 0));
            numbers.gravity = Eigen::Vector3d::Zero();
            TrackingGains gains;
            gains.task_gain = task_gain;
            gains.gamma = gamma;
            gains.repulsion_gain = repulsion_gain;
            gains.repulsion_decay = repulsion_decay;
            gains.base_radius = base_radius;
            gains.base_exponential = !std::isnan(base_decay);
            gains.base_decay = base_decay;
            gains.feedforward = feedforward;
            gains.speed_limit = Eigen::Map<const Eigen::VectorXd>(
                speed_limit.data(), static_cast<Eigen::Index>(speed_limit.size()));
            LinearAlgebra routines;
            routines.dgemv = routine<Dgemv>(dgemv, "dgemv");
            routines.dgemm = routine<Dgemm>(dgemm, "dgemm");
            routines.dgesvd = routine<Dgesvd>(dgesvd, "dgesvd");
            new (self) TrackingStep(build_model(numbers), tip_joint, placement_of(tip, "tip"),
                                    elbow_joint, placement_of(elbow, "elbow"), std::move(gains),
                                    routines);
          },
          nb::arg("parents"), nb::arg("joint_types"), nb::arg("axes"), nb::arg("placements"),
          nb::arg("tip_joint"), nb::arg("tip"), nb::arg("elbow_joint"), nb::arg("elbow"),
          nb::arg("task_gain"), nb::arg("gamma"), nb::arg("repulsion_gain"),
          nb::arg("repulsion_decay"), nb::arg("base_radius"), nb::arg("base_decay"),
          nb::arg("feedforward"), nb::arg("speed_limit"), nb::arg("dgemv"), nb::arg("dgemm"),
          nb::arg("dgesvd"),
          "The arm's kinematic model from the numbers of each joint (as InverseDynamics "
          "takes them: parents, joint type names, axes (n, 3), placements (n, 12)); the tip "
          "and elbow frames as (parent joint, placement (12,)); the controller's gains "
          "(base_decay NaN: the report's 0.1 / d tip-base force); feed-forward or not; the "
          "speed limits (6,) or none (0,); and SciPy's dgemv, dgemm and dgesvd capsules.")
      .def(
          "command",
          [](TrackingStep& self, const Vector& q, int tasks, const Vector& qd_d,
             const Vector& position, const Matrix& rotation, const Vector& twist) {
            check_length(q, 6, "q");
            check_length(qd_d, 6, "qd_d");
            check_length(position, 3, "position");
            check_length(twist, 6, "twist");
            if (rotation.shape(0) != 3 || rotation.shape(1) != 3) {
              throw std::invalid_argument("rotation must be a (3, 3) array");
            }
            auto* qd = new double[6];
            nb::capsule owner(qd, [](void* p) noexcept { delete[] static_cast<double*>(p); });
            const int info = self.command(q.data(), tasks, qd_d.data(), position.data(),
                                          rotation.data(), twist.data(), qd);
            return std::make_pair(info, nb::ndarray<nb::numpy, double, nb::ndim<1>>(qd, {6}, owner));
          },
          nb::arg("q"), nb::arg("tasks"), nb::arg("qd_d"), nb::arg("position"),
          nb::arg("rotation"), nb::arg("twist"),
          "(info, qd): the command (6,) of the period from q toward the reference row (5 "
          "tasks in the hit, 6 otherwise); info is LAPACK's (non-zero: the SVD failed).")
      .def_prop_ro("svd_steps", &TrackingStep::svd_steps,
                   "How many commands took the SVD's step (a singular value of the task "
                   "Jacobian below gamma, or not proven above it); the others took the "
                   "Cholesky factor's.");
}

}  // namespace flyswatter

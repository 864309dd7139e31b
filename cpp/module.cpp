// The Python bindings of the compiled core (the `_flyswatter_core` extension module).
// Batches cross as NumPy arrays, once per call: the loops over samples run here.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "array_rows.hpp"
#include "clearance_bindings.hpp"
#include "command_torques.hpp"
#include "cubic_spline.hpp"
#include "distances.hpp"
#include "dynamics.hpp"
#include "filter_check_bindings.hpp"
#include "kinematics.hpp"
#include "motion_check.hpp"
#include "mujoco_bindings.hpp"
#include "proof.hpp"
#include "ruckig_bindings.hpp"
#include "separation_bindings.hpp"
#include "stretch_bindings.hpp"
#include "time_bounds.hpp"
#include "time_scaling_bindings.hpp"
#include "tip_acceleration.hpp"
#include "tracking_bindings.hpp"
#include "ur_inverse_bindings.hpp"
#include "trajectories.hpp"

namespace nb = nanobind;
using flyswatter::InverseDynamics;
using flyswatter::ModelNumbers;
using flyswatter::rows_of;

namespace {

using Matrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Vector = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

Eigen::VectorXd vector_of(const Vector& array) {
  return Eigen::Map<const Eigen::VectorXd>(array.data(), static_cast<Eigen::Index>(array.size()));
}

// A new NumPy array owning a row-major copy of an Eigen matrix: (rows,) for a column
// vector when `vector`, else (rows, cols).
template <typename M>
nb::ndarray<nb::numpy, double> numpy_of(const M& m, bool vector = false) {
  const auto rows = static_cast<std::size_t>(m.rows()), cols = static_cast<std::size_t>(m.cols());
  auto* data = new double[rows * cols];
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < cols; ++c) {
      data[r * cols + c] = m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
    }
  }
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  const std::size_t shape[2] = {rows, cols};
  return nb::ndarray<nb::numpy, double>(data, vector ? 1 : 2, shape, owner);
}

// The row count of three (n, nv) batches, which must agree.
std::size_t batch_rows(const InverseDynamics& dynamics, const Matrix& q, const Matrix& v,
                       const Matrix& a) {
  const auto nv = static_cast<std::size_t>(dynamics.nv());
  for (const Matrix* array : {&q, &v, &a}) {
    if (array->shape(1) != nv || array->shape(0) != q.shape(0)) {
      throw std::invalid_argument("q, v and a must be (n, " + std::to_string(nv) +
                                  ") arrays of one n");
    }
  }
  return q.shape(0);
}

}  // namespace

NB_MODULE(_flyswatter_core, m) {
  m.doc() =
      "flyswatter's compiled core: batched robot computations on Pinocchio's and coal's C++ "
      "APIs.";
  flyswatter::bind_kinematics(m);
  flyswatter::bind_distances(m);
  flyswatter::bind_trajectories(m);
  flyswatter::bind_ruckig(m);  // after RuckigPhases, a motion's phases
  flyswatter::bind_ur_inverse(m);
  flyswatter::bind_clearance(m);
  flyswatter::bind_proof(m);
  flyswatter::bind_tracking(m);
  flyswatter::bind_stretch(m);  // after TrackingStep, which its constructor takes
  flyswatter::bind_filter_check(m);  // after SelfBodies and HullDistances

  m.def(
      "natural_clamped_spline",
      [](const Vector& x, const Matrix& y, const Vector& end_slope) {
        const std::size_t n = x.shape(0), dofs = y.shape(1);
        if (n < 2 || y.shape(0) != n || dofs == 0 || end_slope.shape(0) != dofs) {
          throw std::invalid_argument(
              "x (n,) with n >= 2, y (n, dofs) and end_slope (dofs,) must agree");
        }
        for (std::size_t k = 0; k < n; ++k) {
          if (!std::isfinite(x.data()[k])) throw std::invalid_argument("`x` must contain only finite values.");
          if (k > 0 && !(x.data()[k] > x.data()[k - 1])) {
            throw std::invalid_argument("`x` must be strictly increasing sequence.");
          }
        }
        for (std::size_t k = 0; k < y.size(); ++k) {
          if (!std::isfinite(y.data()[k])) throw std::invalid_argument("`y` must contain only finite values.");
        }
        auto* c = new std::vector<double>(
            flyswatter::natural_clamped_spline(x.data(), n, y.data(), dofs, end_slope.data()));
        nb::capsule owner(c, [](void* p) noexcept { delete static_cast<std::vector<double>*>(p); });
        return nb::ndarray<nb::numpy, double, nb::ndim<3>>(c->data(), {4, n - 1, dofs}, owner);
      },
      nb::arg("x"), nb::arg("y"), nb::arg("end_slope"),
      "(4, n - 1, dofs): the coefficients (scipy's PPoly layout) of scipy's "
      "CubicSpline(x, y, bc_type=(\"natural\", (1, end_slope))), to the last bit: the knots "
      "x (n,), finite and increasing, the values y (n, dofs), finite.");

  m.def(
      "minimum_time_bounds",
      [](const Vector& q_start, const Matrix& q_target, const Matrix& qd_target,
         const Vector& velocity, const Vector& acceleration, std::optional<Vector> jerk) {
        const std::size_t dofs = q_start.shape(0), n = q_target.shape(0);
        const bool limits = velocity.shape(0) == dofs && acceleration.shape(0) == dofs &&
                            (!jerk || jerk->shape(0) == dofs);
        if (dofs == 0 || q_target.shape(1) != dofs || qd_target.shape(0) != n ||
            qd_target.shape(1) != dofs || !limits) {
          throw std::invalid_argument(
              "q_start (dofs,) with dofs >= 1, q_target and qd_target (n, dofs) and the "
              "limits (dofs,) must agree");
        }
        auto* out = new std::vector<double>(n);
        flyswatter::minimum_time_bounds(q_start.data(), q_target.data(), qd_target.data(), n,
                                        dofs, velocity.data(), acceleration.data(),
                                        jerk ? jerk->data() : nullptr, out->data());
        nb::capsule owner(out, [](void* p) noexcept { delete static_cast<std::vector<double>*>(p); });
        return nb::ndarray<nb::numpy, double, nb::ndim<1>>(out->data(), {n}, owner);
      },
      nb::arg("q_start"), nb::arg("q_target"), nb::arg("qd_target"), nb::arg("velocity"),
      nb::arg("acceleration"), nb::arg("jerk").none(),
      "(n,): time_bounds.minimum_time_bound of each row of q_target and qd_target (n, dofs) "
      "from rest at q_start (dofs,), under the limits (dofs,) (jerk None: none), to the last "
      "bit.");

  nb::class_<InverseDynamics>(m, "InverseDynamics",
                              "The motors' inverse dynamics of batches of samples.")
      .def(
          "__init__",
          [](InverseDynamics* self, std::vector<int> parents,
             std::vector<std::string> joint_types, const Matrix& axes, const Matrix& placements,
             const Vector& masses, const Matrix& levers, const Matrix& rotational,
             const Vector& armature, const Vector& gravity, const Vector& damping,
             const Vector& limits) {
            ModelNumbers numbers;
            numbers.parents = std::move(parents);
            numbers.joint_types = std::move(joint_types);
            numbers.axes = rows_of<decltype(numbers.axes)>(axes, "axes", 3);
            numbers.placements = rows_of<decltype(numbers.placements)>(placements, "placements", 12);
            numbers.masses = vector_of(masses);
            numbers.levers = rows_of<decltype(numbers.levers)>(levers, "levers", 3);
            numbers.rotational = rows_of<decltype(numbers.rotational)>(rotational, "rotational", 9);
            numbers.armature = vector_of(armature);
            if (gravity.size() != 3) throw std::invalid_argument("gravity must be a 3-vector");
            numbers.gravity = Eigen::Map<const Eigen::Vector3d>(gravity.data());
            new (self) InverseDynamics(flyswatter::build_model(numbers), vector_of(damping),
                                       vector_of(limits));
          },
          nb::arg("parents"), nb::arg("joint_types"), nb::arg("axes"), nb::arg("placements"),
          nb::arg("masses"), nb::arg("levers"), nb::arg("rotational"), nb::arg("armature"),
          nb::arg("gravity"), nb::arg("damping"), nb::arg("limits"),
          "A Pinocchio model built from the numbers of each joint (index 0, the universe, "
          "is skipped): parents, Pinocchio's joint type names, axes (n, 3), placements "
          "(n, 12: the rotation row by row, then the translation), body masses, levers "
          "(n, 3) and rotational inertias (n, 9, about the centre of mass); the armature, "
          "gravity (3,), the drives' viscous damping and the torque limits (nv,).")
      .def_prop_ro("nv", &InverseDynamics::nv, "The number of joints.")
      .def(
          "torques",
          [](InverseDynamics& self, const Matrix& q, const Matrix& v, const Matrix& a) {
            const std::size_t n = batch_rows(self, q, v, a);
            const auto nv = static_cast<std::size_t>(self.nv());
            auto* tau = new double[n * nv];
            nb::capsule owner(tau, [](void* p) noexcept { delete[] static_cast<double*>(p); });
            self.torques(q.data(), v.data(), a.data(), n, tau);
            return nb::ndarray<nb::numpy, double, nb::ndim<2>>(tau, {n, nv}, owner);
          },
          nb::arg("q"), nb::arg("v"), nb::arg("a"),
          "(n, nv) motor torques: RNEA plus damping * v, of each row of q, v, a.")
      .def(
          "peak",
          [](InverseDynamics& self, const Matrix& q, const Matrix& v, const Matrix& a) {
            const std::size_t n = batch_rows(self, q, v, a);
            const auto peak = self.peak(q.data(), v.data(), a.data(), n);
            return std::make_tuple(peak.ratio, static_cast<long>(peak.sample), peak.joint);
          },
          nb::arg("q"), nb::arg("v"), nb::arg("a"),
          "(ratio, sample, joint): the largest |tau_i| / limit_i over the batch and where "
          "(the first such sample; (0.0, -1, -1) for an empty batch).");
  nb::class_<flyswatter::TipAcceleration>(
      m, "TipAcceleration",
      "The swatter tip's acceleration terms and the hit's braking acceleration, on the model "
      "of an InverseDynamics with the tip frame added.")
      .def(
          "__init__",
          [](flyswatter::TipAcceleration* self, const InverseDynamics& dynamics, int parent,
             const Vector& placement) {
            if (placement.size() != 12) {
              throw std::invalid_argument("placement must be 12 values: R row by row, then p");
            }
            const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(
                placement.data());
            const Eigen::Map<const Eigen::Vector3d> p(placement.data() + 9);
            new (self) flyswatter::TipAcceleration(dynamics, parent,
                                                   pinocchio::SE3(Eigen::Matrix3d(R), p));
          },
          nb::arg("dynamics"), nb::arg("parent"), nb::arg("placement"),
          "The tip fixed to joint `parent` at `placement` (12: its rotation row by row, then "
          "its translation, in the joint's frame).")
      .def(
          "terms",
          [](flyswatter::TipAcceleration& self, const Vector& q, const Vector& qd) {
            const flyswatter::TipTerms t = self.terms(vector_of(q), vector_of(qd));
            return std::make_tuple(numpy_of(t.rotation), numpy_of(t.jacobian),
                                   numpy_of(t.linear, true), numpy_of(t.angular, true));
          },
          nb::arg("q"), nb::arg("qd"),
          "(R_world_tip, J_tip (6, nv) LOCAL_WORLD_ALIGNED, bias linear, bias angular): the "
          "tip's classical acceleration is J_tip qdd + [linear; angular].")
      .def(
          "hit_acceleration",
          [](flyswatter::TipAcceleration& self, const Vector& q, const Vector& qd,
             const Vector& tip, const Vector& limits, double margin) {
            if (tip.size() != 3) throw std::invalid_argument("tip must be a 3-vector");
            return numpy_of(self.hit_acceleration(vector_of(q), vector_of(qd),
                                                  Eigen::Map<const Eigen::Vector3d>(tip.data()),
                                                  vector_of(limits), margin),
                            true);
          },
          nb::arg("q"), nb::arg("qd"), nb::arg("tip"), nb::arg("limits"), nb::arg("margin"),
          "(nv,): the minimum-norm joint accelerations (numpy.linalg.pinv's) giving the tip "
          "the acceleration `tip` (3, world) with no tilt or roll acceleration, scaled by "
          "margin / r when their largest ratio r to `limits` is above `margin`.");
  // after InverseDynamics, which their constructors take
  flyswatter::bind_time_scaling(m);
  flyswatter::bind_separation(m);
  flyswatter::bind_command_torques(m);
  flyswatter::bind_motion_check(m);  // after MotionProof, InverseDynamics and SeparationProof
  flyswatter::bind_mujoco(m);
}

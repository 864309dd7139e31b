// The separation proof's bindings: every array's shape is checked here, so that a wrong one
// is a ValueError and never a read out of bounds.
#include "separation_bindings.hpp"

#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "dynamics.hpp"
#include "separation.hpp"
#include "trajectories.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

using Array = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Owned = nb::ndarray<nb::numpy, double>;
using Pieces = std::vector<std::shared_ptr<const Trajectory>>;

// The values of a 1-D array of `size` values (any size for -1).
std::vector<double> vector_of(const Array& array, const char* name, long size) {
  if (array.ndim() != 1 || (size >= 0 && array.shape(0) != static_cast<std::size_t>(size))) {
    throw std::invalid_argument(std::string(name) + " must be a (" +
                                (size >= 0 ? std::to_string(size) : std::string("n")) +
                                ",) array of floats");
  }
  return std::vector<double>(array.data(), array.data() + array.size());
}

Eigen::Vector3d point_of(const Array& array, const char* name) {
  const std::vector<double> values = vector_of(array, name, 3);
  return Eigen::Vector3d(values[0], values[1], values[2]);
}

Eigen::VectorXd joints_of(const Array& array, const char* name, int nv) {
  const std::vector<double> values = vector_of(array, name, nv);
  return Eigen::Map<const Eigen::VectorXd>(values.data(), nv);
}

Flight flight_of(const Array& fly, const Array& launch, double gravity) {
  Flight flight;
  flight.fly = point_of(fly, "fly");
  flight.launch = point_of(launch, "launch");
  flight.gravity = gravity;
  return flight;
}

// A new NumPy array of `shape` holding `values`.
Owned owned(const std::vector<double>& values, std::initializer_list<std::size_t> shape) {
  double* data = new double[values.size()];
  std::copy(values.begin(), values.end(), data);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return Owned(data, shape, owner);
}

}  // namespace

void bind_separation(nb::module_& m) {
  nb::class_<SeparationProof>(
      m, "SeparationProof",
      "The plate clear of the flying ball just after contact, proven to second order.")
      .def(
          "__init__",
          [](SeparationProof* self, const InverseDynamics& dynamics, int tip_joint,
             const Array& tip_rotation, const Array& tip_translation, const Array& reach,
             const Array& jerk, const Array& offset, const Array& first_samples,
             double rounding, double min_interval, int max_rounds, double opening) {
            if (tip_rotation.ndim() != 2 || tip_rotation.shape(0) != 3 ||
                tip_rotation.shape(1) != 3) {
              throw std::invalid_argument("tip_rotation must be a (3, 3) array of floats");
            }
            const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(
                tip_rotation.data());
            const pinocchio::SE3 placement(Eigen::Matrix3d(R),
                                           point_of(tip_translation, "tip_translation"));
            SeparationSettings settings;
            settings.first_samples = vector_of(first_samples, "first_samples", -1);
            settings.rounding = rounding;
            settings.min_interval = min_interval;
            settings.max_rounds = max_rounds;
            if (!(opening >= 0.0 && std::isfinite(opening))) {
              throw std::invalid_argument("opening must be a finite acceleration >= 0");
            }
            settings.opening = opening;
            const int nv = dynamics.nv();
            new (self) SeparationProof(dynamics, tip_joint, placement,
                                       joints_of(reach, "reach", nv), joints_of(jerk, "jerk", nv),
                                       point_of(offset, "offset"), std::move(settings));
          },
          nb::arg("dynamics"), nb::arg("tip_joint"), nb::arg("tip_rotation"),
          nb::arg("tip_translation"), nb::arg("reach"), nb::arg("jerk"), nb::arg("offset"),
          nb::arg("first_samples"), nb::arg("rounding"), nb::arg("min_interval"),
          nb::arg("max_rounds"), nb::arg("opening"),
          "On the model of ``dynamics``: the tip frame's joint and placement in it (rotation "
          "(3, 3), translation (3,)); the plate's reach from each joint's axis and the jerk "
          "limits after contact (nv,); the plate's half extents plus the ball's radius (3,); "
          "the first samples as shares of the span, the rounding allowed below zero [m], the "
          "shortest interval [s] and the rounds of splitting; the acceleration [m/s^2] at "
          "which the gap must at least open (proven at least opening u^2 / 2 at u after "
          "contact).")
      .def(
          "prove",
          [](SeparationProof& self, const Pieces& pieces, double contact, double until,
             const Array& fly, const Array& launch, double gravity) {
            return self.prove(pieces, contact, until, flight_of(fly, launch, gravity));
          },
          nb::arg("pieces"), nb::arg("contact"), nb::arg("until"), nb::arg("fly"),
          nb::arg("launch"), nb::arg("gravity"),
          "None if the ball stays clear of the plate over [contact, until], else a time [s]: "
          "the motion's pieces from the contact on, the ball's centre and velocity at contact "
          "(3,) and gravity along z.")
      .def(
          "values",
          [](SeparationProof& self, const Pieces& pieces, double contact, const Array& times,
             const Array& fly, const Array& launch, double gravity) {
            const std::vector<double> t = vector_of(times, "times", -1);
            SeparationSamples samples;
            self.values(pieces, contact, t.data(), t.size(), flight_of(fly, launch, gravity),
                        samples);
            const std::size_t n = t.size(), nv = static_cast<std::size_t>(self.nv());
            return std::make_tuple(owned(samples.qd, {n, nv}), owned(samples.qdd, {n, nv}),
                                   owned(samples.dot, {n, 3}), owned(samples.rate, {n, 3}),
                                   owned(samples.curvature, {n, 3}), owned(samples.d0, {n}),
                                   owned(samples.d1, {n}));
          },
          nb::arg("pieces"), nb::arg("contact"), nb::arg("times"), nb::arg("fly"),
          nb::arg("launch"), nb::arg("gravity"),
          "(qd, qdd, dot, rate, curvature, d0, d1) at the (n,) times: the joints' speeds and "
          "accelerations (n, nv), a_k . d and its two time derivatives per plate axis (n, 3), "
          "|d| and |d'| (n,), d the ball's centre from the tip.")
      .def(
          "third_derivative_bound",
          [](SeparationProof& self, const Pieces& pieces, double contact, double t0, double t1,
             const Array& fly, const Array& launch, double gravity) {
            const double times[2] = {t0, t1};
            SeparationSamples samples;
            self.values(pieces, contact, times, 2, flight_of(fly, launch, gravity), samples);
            return self.third_derivative_bound(samples, 0, 1, t1 - t0);
          },
          nb::arg("pieces"), nb::arg("contact"), nb::arg("t0"), nb::arg("t1"), nb::arg("fly"),
          nb::arg("launch"), nb::arg("gravity"),
          "The proof's bound on every |h_k'''| over [t0, t1], from the samples at its ends "
          "[m/s^3].");

  m.def(
      "cubic_minimum",
      [](const Array& g, const Array& rate, const Array& curvature, const Array& L,
         const Array& span) {
        const std::vector<double> values = vector_of(g, "g", -1);
        const auto n = static_cast<long>(values.size());
        const std::vector<double> r = vector_of(rate, "rate", n);
        const std::vector<double> c = vector_of(curvature, "curvature", n);
        const std::vector<double> l = vector_of(L, "L", n);
        const std::vector<double> s = vector_of(span, "span", n);
        std::vector<double> out(values.size());
        for (std::size_t k = 0; k < out.size(); ++k) {
          out[k] = cubic_minimum(values[k], r[k], c[k], l[k], s[k]);
        }
        return owned(out, {out.size()});
      },
      nb::arg("g"), nb::arg("rate"), nb::arg("curvature"), nb::arg("L"), nb::arg("span"),
      "Elementwise over (n,) arrays: min over u in [0, span] of g + rate u + curvature u^2 / "
      "2 - L u^3 / 6 (L > 0).");
}

}  // namespace flyswatter

// The time scaling's bindings: every array's shape is checked here, so that no path or grid
// that toppra would refuse is read out of its bounds or timed.
#include "time_scaling_bindings.hpp"

#include <nanobind/ndarray.h>

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "dynamics.hpp"
#include "time_scaling.hpp"

namespace nb = nanobind;

namespace flyswatter {

namespace {

using Array = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;

bool finite(const Array& array) {
  for (std::size_t k = 0; k < array.size(); ++k) {
    if (!std::isfinite(array.data()[k])) return false;
  }
  return true;
}

// (nv, 2) limits, lower then upper, of each joint.
Eigen::MatrixX2d limits(const Array& array, std::size_t nv, const char* name) {
  if (array.ndim() != 2 || array.shape(0) != nv || array.shape(1) != 2) {
    throw std::invalid_argument(std::string(name) + " must be an (" + std::to_string(nv) +
                                ", 2) array");
  }
  Eigen::MatrixX2d out(static_cast<Eigen::Index>(nv), 2);
  for (std::size_t i = 0; i < nv; ++i) {
    out(static_cast<Eigen::Index>(i), 0) = array.data()[2 * i];
    out(static_cast<Eigen::Index>(i), 1) = array.data()[2 * i + 1];
  }
  return out;
}

}  // namespace

void bind_time_scaling(nb::module_& m) {
  nb::class_<TimeScaling>(
      m, "TimeScaling",
      "TOPP-RA's time-optimal path speeds under joint speed and torque limits, as toppra "
      "computes them (its Seidel LP solver, the torques in its interpolation scheme).")
      .def(
          "__init__",
          [](TimeScaling* self, const InverseDynamics& dynamics, const Array& velocity,
             const Array& torque) {
            const auto nv = static_cast<std::size_t>(dynamics.nv());
            new (self) TimeScaling(dynamics, limits(velocity, nv, "velocity"),
                                   limits(torque, nv, "torque"));
          },
          nb::arg("dynamics"), nb::arg("velocity"), nb::arg("torque"),
          "The limits, (nv, 2) each, lower then upper: the joint speeds, and the torques of "
          "the inverse dynamics (a copy of it is kept).")
      .def_prop_ro("nv", &TimeScaling::nv, "The number of joints.")
      .def(
          "speeds",
          [](TimeScaling& self, const Array& p, const Array& dp, const Array& ddp,
             const Array& grid, double x_end) -> nb::object {
            const auto nv = static_cast<std::size_t>(self.nv());
            if (grid.ndim() != 1 || grid.shape(0) < 2) {
              throw std::invalid_argument("gridpoints must be a 1-D array of at least 2 points");
            }
            const std::size_t n = grid.shape(0);
            for (const Array* array : {&p, &dp, &ddp}) {
              if (array->ndim() != 2 || array->shape(0) != n || array->shape(1) != nv) {
                throw std::invalid_argument("p, dp and ddp must be (" + std::to_string(n) +
                                            ", " + std::to_string(nv) +
                                            ") arrays: one row per grid point");
              }
            }
            for (std::size_t i = 0; i + 1 < n; ++i) {
              if (!(grid.data()[i + 1] > grid.data()[i])) {
                throw std::invalid_argument("gridpoints must be increasing");
              }
            }
            if (!finite(grid) || !finite(p) || !finite(dp) || !finite(ddp)) {
              throw std::invalid_argument("the path and its grid must be finite");
            }
            if (!(x_end >= 0.0) || !std::isfinite(x_end)) {
              throw std::invalid_argument("the squared end speed must be finite and >= 0");
            }
            auto* speeds = new double[n];
            nb::capsule owner(speeds, [](void* q) noexcept { delete[] static_cast<double*>(q); });
            bool found;
            try {
              found = self.speeds(p.data(), dp.data(), ddp.data(), grid.data(), n, x_end, speeds);
            } catch (const std::domain_error& error) {
              PyErr_SetString(PyExc_ZeroDivisionError, error.what());
              throw nb::python_error();
            }
            if (!found) return nb::none();
            return nb::cast(nb::ndarray<nb::numpy, double, nb::ndim<1>>(speeds, {n}, owner));
          },
          nb::arg("p"), nb::arg("dp"), nb::arg("ddp"), nb::arg("gridpoints"), nb::arg("x_end"),
          "(n,) path speeds s' from rest to sqrt(x_end) at the n increasing gridpoints of the "
          "path whose configurations and first and second derivatives there are p, dp, ddp "
          "(n, nv); None where toppra finds none (the path is not controllable, or its "
          "forward pass fails).");
}

}  // namespace flyswatter

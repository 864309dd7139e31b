// Ruckig's motions for Python: the states and limits cross as (dofs,) float64 arrays, the
// motion as a RuckigMotion (its duration, Ruckig's own state at a time, its phases and its
// exact peak rates). Ruckig's failures are RuckigFailure, a RuntimeError.
#include "ruckig_bindings.hpp"

#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <cstddef>
#include <memory>
#include <optional>
#include <tuple>
#include <vector>

#include "ruckig_motion.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

using Vector = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Owned = nb::ndarray<nb::numpy, double>;

std::vector<double> values(const Vector& array) {
  return std::vector<double>(array.data(), array.data() + array.size());
}

Owned owned(const std::vector<double>& values) {
  auto* data = new double[values.size()];
  std::copy(values.begin(), values.end(), data);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  const std::size_t shape[1] = {values.size()};
  return Owned(data, 1, shape, owner);
}

JerkLimits limits_of(const Vector& velocity, const Vector& acceleration, const Vector& jerk) {
  return JerkLimits{values(velocity), values(acceleration), values(jerk)};
}

}  // namespace

void bind_ruckig(nb::module_& m) {
  nb::exception<RuckigFailure>(m, "RuckigFailure", PyExc_RuntimeError);

  nb::class_<RuckigMotion>(m, "RuckigMotion",
                           "A time-optimal, jerk-limited motion of Ruckig's (one section).")
      .def_prop_ro("duration", &RuckigMotion::duration, "Length [s] (Ruckig's).")
      .def_prop_ro("dofs", &RuckigMotion::dofs, "Number of joints.")
      .def(
          "at_time",
          [](const RuckigMotion& self, double t) {
            std::vector<double> q(self.dofs()), qd(self.dofs()), qdd(self.dofs());
            self.at_time(t, q.data(), qd.data(), qdd.data());
            return std::make_tuple(owned(q), owned(qd), owned(qdd));
          },
          nb::arg("t"),
          "(q, qd, qdd) at t [s], clamped to [0, duration]: Ruckig's Trajectory.at_time.")
      .def_prop_ro("phases", &RuckigMotion::phases,
                   "The phases (a RuckigPhases), as the proofs sample them.")
      .def(
          "peak_rates",
          [](const RuckigMotion& self) {
            const auto [speed, acceleration] = self.peak_rates();
            return std::make_tuple(owned(speed), owned(acceleration));
          },
          "(dofs,) max |qd| and (dofs,) max |qdd| over the whole motion, exact.");

  m.def(
      "ruckig_reach",
      [](const Vector& q, const Vector& qd, const Vector& qdd, const Vector& q_target,
         const Vector& qd_target, const Vector& qdd_target, const Vector& velocity,
         const Vector& acceleration, const Vector& jerk, std::optional<double> minimum_duration) {
        return ruckig_reach(JointState{values(q), values(qd), values(qdd)},
                            JointState{values(q_target), values(qd_target), values(qdd_target)},
                            limits_of(velocity, acceleration, jerk), minimum_duration);
      },
      nb::arg("q"), nb::arg("qd"), nb::arg("qdd"), nb::arg("q_target"), nb::arg("qd_target"),
      nb::arg("qdd_target"), nb::arg("velocity"), nb::arg("acceleration"), nb::arg("jerk"),
      nb::arg("minimum_duration") = nb::none(),
      "Ruckig's time-optimal motion from a state to a target state within the limits, at "
      "least ``minimum_duration`` [s] long if given; RuckigFailure if it finds none.");

  m.def(
      "ruckig_aligned",
      [](const Vector& q, const Vector& qd, const Vector& qdd, const Vector& q_target,
         const Vector& qd_target, const Vector& qdd_target, const Vector& velocity,
         const Vector& acceleration, const Vector& jerk, double period, double offset,
         double tolerance, int tries, std::optional<double> least) {
        return aligned_reach(JointState{values(q), values(qd), values(qdd)},
                             JointState{values(q_target), values(qd_target), values(qdd_target)},
                             limits_of(velocity, acceleration, jerk),
                             Alignment{period, offset, tolerance, tries, least});
      },
      nb::arg("q"), nb::arg("qd"), nb::arg("qdd"), nb::arg("q_target"), nb::arg("qd_target"),
      nb::arg("qdd_target"), nb::arg("velocity"), nb::arg("acceleration"), nb::arg("jerk"),
      nb::arg("period"), nb::arg("offset"), nb::arg("tolerance"), nb::arg("tries"),
      nb::arg("least") = nb::none(),
      "Ruckig's time-optimal motion to the target, its end (after ``offset`` [s]) moved to "
      "the middle of a control period, at least ``least`` [s] long if given; RuckigFailure "
      "if none ends there.");

  m.def(
      "hit_approach",
      [](const Vector& q_start, const Vector& q, const Vector& qd, const Vector& braking,
         const std::vector<double>& scales, const Vector& velocity, const Vector& acceleration,
         const Vector& jerk, double period, double tolerance, int tries) {
        auto [motion, qdd] = hit_approach(values(q_start), values(q), values(qd),
                                          values(braking), scales,
                                          limits_of(velocity, acceleration, jerk),
                                          Alignment{period, 0.0, tolerance, tries, std::nullopt});
        return std::make_tuple(motion, owned(qdd));
      },
      nb::arg("q_start"), nb::arg("q"), nb::arg("qd"), nb::arg("braking"), nb::arg("scales"),
      nb::arg("velocity"), nb::arg("acceleration"), nb::arg("jerk"), nb::arg("period"),
      nb::arg("tolerance"), nb::arg("tries"),
      "(motion, its final acceleration): a hit's aligned approach from rest, braking at the "
      "first of ``scales`` times ``braking`` Ruckig can end on, else at none.");

  m.def(
      "brake_and_return",
      [](const Vector& q, const Vector& qd, const Vector& qdd, const Vector& q_start,
         const Vector& velocity, const Vector& acceleration, const Vector& jerk) {
        auto [brake, back] = brake_and_return(JointState{values(q), values(qd), values(qdd)},
                                              values(q_start),
                                              limits_of(velocity, acceleration, jerk));
        return std::make_tuple(brake, back);
      },
      nb::arg("q"), nb::arg("qd"), nb::arg("qdd"), nb::arg("q_start"), nb::arg("velocity"),
      nb::arg("acceleration"), nb::arg("jerk"),
      "(brake, return): the time-optimal brake to rest from the hit state, then the return "
      "from where it stops to rest at ``q_start``.");

  m.def(
      "ruckig_stop",
      [](const Vector& q, const Vector& qd, const Vector& qdd, const Vector& velocity,
         const Vector& acceleration, const Vector& jerk) {
        return ruckig_stop(JointState{values(q), values(qd), values(qdd)},
                           limits_of(velocity, acceleration, jerk));
      },
      nb::arg("q"), nb::arg("qd"), nb::arg("qdd"), nb::arg("velocity"),
      nb::arg("acceleration"), nb::arg("jerk"),
      "Ruckig's time-optimal brake from a state to rest (its velocity interface); "
      "RuckigFailure if it finds none.");
}

}  // namespace flyswatter

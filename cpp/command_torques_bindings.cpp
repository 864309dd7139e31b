// The torque check's bindings: every array's shape and every index is checked here, so that
// a wrong one is a ValueError and never a read out of bounds.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "command_torques.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

using Array = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Owned = nb::ndarray<nb::numpy, double>;

// A new NumPy array of `shape` holding `values`.
Owned owned(std::vector<double> values, std::initializer_list<std::size_t> shape) {
  auto* data = new std::vector<double>(std::move(values));
  nb::capsule owner(data, [](void* p) noexcept { delete static_cast<std::vector<double>*>(p); });
  return Owned(data->data(), shape, owner);
}

// The row count of three (n, nv) batches, which must agree.
std::size_t batch_rows(const CommandTorques& torques, const Array& q, const Array& qd,
                       const Array& qdd) {
  const auto nv = static_cast<std::size_t>(torques.nv());
  for (const Array* array : {&q, &qd, &qdd}) {
    if (array->ndim() != 2 || array->shape(1) != nv || array->shape(0) != q.shape(0)) {
      throw std::invalid_argument("q, qd and qdd must be (n, " + std::to_string(nv) +
                                  ") arrays of one n");
    }
  }
  return q.shape(0);
}

// The commands of a timeline, its arguments checked.
CommandStates commands_of(const CommandTorques& torques, const Timeline& timeline,
                          double period, long periods, long contact, const Array& qd_hit) {
  const int nv = torques.nv();
  if (timeline.dofs() != nv) {
    throw std::invalid_argument("the timeline must have " + std::to_string(nv) + " joints");
  }
  if (qd_hit.ndim() != 1 || qd_hit.shape(0) != static_cast<std::size_t>(nv)) {
    throw std::invalid_argument("qd_hit must be a (" + std::to_string(nv) + ",) array");
  }
  if (!(std::isfinite(period) && period > 0.0)) {
    throw std::invalid_argument("the control period must be positive");
  }
  if (periods < 1 || contact < 0 || contact >= periods) {
    throw std::invalid_argument("the contact must be one of the periods (0 <= contact < periods)");
  }
  return command_states(timeline, period, static_cast<std::size_t>(periods),
                        static_cast<std::size_t>(contact), qd_hit.data());
}

}  // namespace

void bind_command_torques(nb::module_& m) {
  nb::class_<CommandTorques>(
      m, "CommandTorques",
      "The torque check of a planned motion's velocity commands: the exact peak of |tau| over "
      "the limits, with Pinocchio's RNEA only where a span's proven bound can reach it.")
      .def(nb::init<const InverseDynamics&>(), nb::arg("dynamics"),
           "The inverse dynamics (model, damping, torque limits) whose peaks are computed.")
      .def(
          "commands",
          [](const CommandTorques& self, const Timeline& timeline, double period, long periods,
             long contact, const Array& qd_hit) {
            CommandStates states = commands_of(self, timeline, period, periods, contact, qd_hit);
            const auto rows = static_cast<std::size_t>(periods);
            const auto nv = static_cast<std::size_t>(self.nv());
            return std::make_tuple(owned(std::move(states.q), {rows, nv}),
                                   owned(std::move(states.qd), {rows, nv}),
                                   owned(std::move(states.qdd), {rows, nv}));
          },
          nb::arg("timeline"), nb::arg("period"), nb::arg("periods"), nb::arg("contact"),
          nb::arg("qd_hit"),
          "(q, qd, qdd), (periods, nv) each: the states the torques of a timeline's commands "
          "are measured at, one per control period (see peak).")
      .def(
          "peak",
          [](CommandTorques& self, const Timeline& timeline, double period, long periods,
             long contact, const Array& qd_hit, double above) {
            const CommandStates states =
                commands_of(self, timeline, period, periods, contact, qd_hit);
            const CommandPeak peak =
                self.peak(states.q.data(), states.qd.data(), states.qdd.data(),
                          static_cast<std::size_t>(periods), above);
            return std::make_tuple(peak.ratio, peak.evaluated, peak.bounded);
          },
          nb::arg("timeline"), nb::arg("period"), nb::arg("periods"), nb::arg("contact"),
          nb::arg("qd_hit"), nb::arg("above") = std::numeric_limits<double>::infinity(),
          "(ratio, evaluated, bounded): the largest |tau_i| / limit_i of the timeline's commands, one "
          "per control period [s] at t_k = k period (k = 0..periods): the average velocity "
          "over each period, qd_hit (nv,) in the period `contact`, at rest after the last; "
          "the torques at t_1..t_periods with each period's change of command as the "
          "acceleration. `evaluated`: the states RNEA was run on; `bounded`: the spans of "
          "states bounded. The search stops at the first ratio found above `above`, which is "
          "then returned (a ratio the commands reach, not their peak).")
      .def(
          "peak_of",
          [](CommandTorques& self, const Array& q, const Array& qd, const Array& qdd) {
            const std::size_t n = batch_rows(self, q, qd, qdd);
            const CommandPeak peak = self.peak(q.data(), qd.data(), qdd.data(), n);
            return std::make_tuple(peak.ratio, peak.evaluated, peak.bounded);
          },
          nb::arg("q"), nb::arg("qd"), nb::arg("qdd"),
          "(ratio, evaluated, bounded): InverseDynamics.peak's ratio of the (n, nv) states, "
          "found best first by their spans' bounds; `evaluated`: the states RNEA was run on; "
          "`bounded`: the spans bounded.")
      .def(
          "bound",
          [](const CommandTorques& self, const Array& q, const Array& qd, const Array& qdd) {
            const std::size_t n = batch_rows(self, q, qd, qdd);
            const auto nv = static_cast<std::size_t>(self.nv());
            std::vector<double> ratios(nv);
            self.bound(q.data(), qd.data(), qdd.data(), n, ratios.data());
            return owned(std::move(ratios), {nv});
          },
          nb::arg("q"), nb::arg("qd"), nb::arg("qdd"),
          "(nv,): per joint, an upper bound on |tau_i| / limit_i at every state of the box the "
          "(n, nv) states span (inf where none is proven).");
}

}  // namespace flyswatter

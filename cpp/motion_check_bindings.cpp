// The Python class of the motion checks (motion_check.hpp). Every array's shape and every
// index is checked here, so that no input is read out of its bounds.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "motion_check.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

using Array = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Pieces = std::vector<std::shared_ptr<const Trajectory>>;
// a piece of a moving fly's incoming path: (position at the span's start, velocity then,
// vertical acceleration, the span's start and end, the bound on the fly's distance from
// it), as AimedScenario.before_contact gives them
using Incoming = std::tuple<Array, Array, double, double, double, double>;

std::vector<double> values(const Array& array, const char* name, long size) {
  if (array.ndim() != 1 || (size >= 0 && array.shape(0) != static_cast<std::size_t>(size))) {
    throw std::invalid_argument(std::string(name) + " must be a (" +
                                (size >= 0 ? std::to_string(size) : std::string("n")) +
                                ",) array");
  }
  return std::vector<double>(array.data(), array.data() + array.size());
}

Eigen::Vector3d point(const Array& array, const char* name) {
  const std::vector<double> v = values(array, name, 3);
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

}  // namespace

void bind_motion_check(nb::module_& m) {
  nb::class_<MotionChecks>(m, "MotionChecks",
                           "The checks of a planned motion, in MotionCheck's order, in one "
                           "call: the waiting ball, the joint limits (a callback), the ground "
                           "and base, the torques, the self clearance and the flying ball.")
      .def(
          "__init__",
          [](MotionChecks* self, MotionProof& proof, const InverseDynamics& dynamics,
             SeparationProof& separation, long plate) {
            if (plate < 0) throw std::invalid_argument("plate must be an object in [0, K)");
            new (self) MotionChecks(proof, dynamics, separation, static_cast<std::size_t>(plate));
          },
          nb::keep_alive<1, 2>(), nb::keep_alive<1, 4>(), nb::arg("proof"),
          nb::arg("dynamics"), nb::arg("separation"), nb::arg("plate"),
          "The proofs (MotionProof) and the separation proof (SeparationProof), kept alive "
          "with this, the inverse dynamics (InverseDynamics, copied) of the torques and the "
          "plate's object.")
      .def(
          "check",
          [](MotionChecks& self, const ProofTimeline& timeline, const Array& times,
             double contact, double end, double final_start, double plate_until,
             double separated, double landing, std::optional<double> repeats_from,
             const Array& fly, const std::optional<std::vector<Incoming>>& incoming,
             double waiting_margin, double tolerance, double ground_margin, double base_margin, double self_margin,
             double flying_margin, const Array& launch, double gravity, double period,
             long periods, long contact_period, const Array& qd_hit, double torque_limit,
             const Pieces& after, const std::function<std::string()>& limits) {
            CheckInput input;
            input.times = values(times, "times", -1);
            for (std::size_t i = 1; i < input.times.size(); ++i) {
              if (!(input.times[i - 1] <= input.times[i])) {
                throw std::invalid_argument("times must be sorted");
              }
            }
            input.contact = contact;
            input.end = end;
            input.final_start = final_start;
            input.plate_until = plate_until;
            input.separated = separated;
            input.landing = landing;
            input.repeats_from = repeats_from;
            input.fly = point(fly, "fly");
            if (incoming) {
              if (incoming->empty()) {
                throw std::invalid_argument("incoming must hold a piece (None: a waiting ball)");
              }
              for (const auto& [start, velocity, g, t0, t1, bound] : *incoming) {
                if (!(t0 <= t1) || !(bound >= 0.0)) {
                  throw std::invalid_argument(
                      "an incoming piece's span must be ordered and its bound not negative");
                }
                input.incoming.push_back(
                    {BallPath{point(start, "the incoming ball's start"),
                              point(velocity, "the incoming ball's velocity"), g, t0, t1},
                     bound});
              }
            }
            input.waiting_margin = waiting_margin;
            input.tolerance = tolerance;
            input.ground_margin = ground_margin;
            input.base_margin = base_margin;
            input.self_margin = self_margin;
            input.flying_margin = flying_margin;
            input.flight = BallPath{input.fly, point(launch, "launch"), gravity, contact, landing};
            if (!(std::isfinite(period) && period > 0.0)) {
              throw std::invalid_argument("the control period must be positive");
            }
            if (periods < 1 || contact_period < 0 || contact_period >= periods) {
              throw std::invalid_argument(
                  "the contact must be one of the periods (0 <= contact_period < periods)");
            }
            if (timeline.timeline->dofs() != 6) {
              throw std::invalid_argument("the timeline must have 6 joints");
            }
            input.period = period;
            input.periods = static_cast<std::size_t>(periods);
            input.contact_period = static_cast<std::size_t>(contact_period);
            input.qd_hit = values(qd_hit, "qd_hit", 6);
            input.torque_limit = torque_limit;
            for (const auto& piece : after) {
              if (!piece || piece->dofs() != 6) {
                throw std::invalid_argument("after must be trajectories of 6 joints");
              }
            }
            input.after = after;
            const CheckOutcome out = self.check(timeline, input, limits);
            return std::make_tuple(out.failure, out.at, out.min_ground, out.min_base,
                                   out.min_self, out.torque_ratio);
          },
          nb::arg("timeline"), nb::arg("times"), nb::arg("contact"), nb::arg("end"),
          nb::arg("final_start"), nb::arg("plate_until"), nb::arg("separated"),
          nb::arg("landing"), nb::arg("repeats_from").none(), nb::arg("fly"),
          nb::arg("incoming").none(), nb::arg("waiting_margin"), nb::arg("tolerance"),
          nb::arg("ground_margin"), nb::arg("base_margin"), nb::arg("self_margin"),
          nb::arg("flying_margin"), nb::arg("launch"), nb::arg("gravity"), nb::arg("period"),
          nb::arg("periods"), nb::arg("contact_period"), nb::arg("qd_hit"),
          nb::arg("torque_limit"), nb::arg("after"), nb::arg("limits"),
          "(failure, at, min_ground, min_base, min_self, torque_ratio): the checks of the "
          "ProofTimeline's motion from the first samples at the sorted times (n,) [s]; "
          "failure is CheckFailure's name ('' if every check passes; GROUND for either "
          "ground failure, whose time is `at`), the values are NaN where their check was "
          "not reached. The instants [s]: the contact, the motion's end, the final "
          "approach's start, the plate's last instant clear of the waiting ball, the plate's "
          "gap proven from `separated` on, the landing, the self clearance proven before "
          "repeats_from (None: all). The waiting ball at fly (3,) [m], or incoming (a moving "
          "fly's path: pieces (start, velocity, gravity, t0, t1, bound), each proven over "
          "its span [t0, t1], whose ends must be among the times, with its margins widened "
          "by its bound); the margins [m]; the flying ball "
          "from fly with launch (3,) [m/s] under gravity [m/s^2]. The torques of the "
          "commands one per control period [s] (periods, the contact's period, qd_hit (6,)), "
          "refused above torque_limit. `after`: the brake and the return; `limits`: called "
          "once the waiting ball passes, the joint limits' failure name or ''.");
}

}  // namespace flyswatter

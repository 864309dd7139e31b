// The Python classes of the interval proofs (proof.hpp). Every array's shape and every
// index is checked here, so that an input the Python reference refuses is a ValueError and
// no input is read out of its bounds.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "proof.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

// Any C-contiguous float64 array: its shape is checked against what each argument must be.
using Array = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;

constexpr long kAny = -1;  // any extent along that axis

void require(const Array& array, std::initializer_list<long> shape, const std::string& what) {
  bool fits = array.ndim() == shape.size();
  std::size_t axis = 0;
  for (const long extent : shape) {
    if (fits && extent >= 0 && array.shape(axis) != static_cast<std::size_t>(extent)) {
      fits = false;
    }
    ++axis;
  }
  if (!fits) throw std::invalid_argument(what);
}

std::vector<double> values(const Array& array) {
  return std::vector<double>(array.data(), array.data() + array.size());
}

RateRows rate_rows(const Array& rates, const char* name) {
  require(rates, {kAny, 6}, std::string(name) + " must be a (rows, 6) array");
  RateRows out(static_cast<Eigen::Index>(rates.shape(0)), 6);
  std::copy(rates.data(), rates.data() + rates.size(), out.data());
  return out;
}

Eigen::Vector3d vector3(const Array& array, const char* name) {
  require(array, {3}, std::string(name) + " must be a 3-vector");
  return Eigen::Vector3d(array.data()[0], array.data()[1], array.data()[2]);
}

// The samples a proof starts from: times (n,), joint velocities (n, 6), link frames
// (n, 7, 4, 4) and the objects' placements (n, K, 4, 4).
ProofSamples samples_of(const MotionProof& proof, const Array& t, const Array& qd,
                        const Array& links, const Array& placements) {
  require(t, {kAny}, "t must be an (n,) array");
  const auto n = static_cast<long>(t.shape(0));
  const auto k = static_cast<long>(proof.objects());
  require(qd, {n, 6}, "qd must be an (n, 6) array of the times' n");
  require(links, {n, static_cast<long>(kLinkCount), 4, 4},
          "links must be an (n, " + std::to_string(kLinkCount) + ", 4, 4) array of the times' n");
  require(placements, {n, k, 4, 4},
          "placements must be an (n, " + std::to_string(k) + ", 4, 4) array of the times' n");
  ProofSamples samples;
  samples.t = values(t);
  samples.speed = values(qd);
  for (double& v : samples.speed) v = std::abs(v);
  // read in place: the arrays outlive the proof, which runs within the call
  samples.first_links = links.data();
  samples.first_placements = placements.data();
  samples.first = static_cast<std::size_t>(n);
  samples.objects = proof.objects();
  return samples;
}

// The columns proven: all `total` if none are given.
std::vector<std::size_t> columns_of(const std::optional<std::vector<long>>& columns,
                                    std::size_t total) {
  std::vector<std::size_t> out;
  if (!columns) {
    for (std::size_t c = 0; c < total; ++c) out.push_back(c);
    return out;
  }
  for (const long c : *columns) {
    if (c < 0 || static_cast<std::size_t>(c) >= total) {
      throw std::invalid_argument("column " + std::to_string(c) + " is out of range [0, " +
                                  std::to_string(total) + ")");
    }
    out.push_back(static_cast<std::size_t>(c));
  }
  return out;
}

std::tuple<std::optional<double>, double> verdict(const ProofResult& result) {
  return {result.failure, result.minimum};
}

// the end of every prove method's docstring
#define FLYSWATTER_SAMPLES_DOC                                                            \
  " from the samples t (n,) [s], in time order, with their joint velocities qd (n, 6), " \
    "link frames (n, 7, 4, 4) and objects' placements (n, K, 4, 4); columns: the " \
    "clearance's columns to prove (None: all); margin [m]. Returns (None, or the time [s] " \
    "where it fails; the smallest gap of those columns at the samples)."

}  // namespace

void bind_proof(nb::module_& m) {
  nb::class_<ProofTimeline>(m, "ProofTimeline",
                            "A planned motion as a proof samples it: a Timeline and its "
                            "pieces' bounds on |qdd|.")
      .def(
          "__init__",
          [](ProofTimeline* self, std::shared_ptr<const Timeline> timeline, const Array& starts,
             const Array& ends, const Array& bounds, double end) {
            if (!timeline) throw std::invalid_argument("timeline must be a Timeline");
            if (timeline->dofs() != 6) {
              throw std::invalid_argument("the timeline must have 6 joints");
            }
            require(bounds, {kAny, 6}, "bounds must be a (pieces, 6) array");
            const auto pieces = static_cast<long>(bounds.shape(0));
            require(starts, {pieces}, "starts must be a (pieces,) array");
            require(ends, {pieces}, "ends must be a (pieces,) array");
            new (self) ProofTimeline{std::move(timeline), values(starts), values(ends),
                                     values(bounds), end};
          },
          nb::arg("timeline"), nb::arg("starts"), nb::arg("ends"), nb::arg("bounds"),
          nb::arg("end"),
          "The compiled Timeline, its pieces' spans [starts, ends] (pieces,) [s] and bounds "
          "on |qdd| (pieces, 6) [rad/s^2], and the end of its motion [s].");

  nb::class_<MotionProof>(m, "MotionProof",
                          "The motion checks' interval proofs of the ground, base, self and "
                          "ball clearances, the refinement loop included.")
      .def(
          "__init__",
          [](MotionProof* self, const SelfBodies& bodies, const HullDistances& hulls,
             const GroundClearance& ground, const BallClearance& balls,
             const Array& ground_rates, const Array& base_rates, const Array& self_rates,
             const Array& reach, double exact_below, double ball_radius, long plate,
             long anchor_stride) {
            if (plate < 0) throw std::invalid_argument("plate must be an object in [0, K)");
            if (anchor_stride <= 0) throw std::invalid_argument("anchor_stride must be positive");
            new (self) MotionProof(bodies, hulls, ground, balls,
                                   rate_rows(ground_rates, "ground_rates"),
                                   rate_rows(base_rates, "base_rates"),
                                   rate_rows(self_rates, "self_rates"), rate_rows(reach, "reach"),
                                   exact_below, ball_radius, static_cast<std::size_t>(plate),
                                   static_cast<std::size_t>(anchor_stride));
          },
          nb::arg("bodies"), nb::arg("hulls"), nb::arg("ground"), nb::arg("balls"),
          nb::arg("ground_rates"), nb::arg("base_rates"), nb::arg("self_rates"),
          nb::arg("reach"), nb::arg("exact_below"), nb::arg("ball_radius"), nb::arg("plate"),
          nb::arg("anchor_stride"),
          "Copies of the compiled kernels (SelfBodies, HullDistances of the same pairs, "
          "GroundClearance, BallClearance), each clearance's rates per joint speed [m/rad] "
          "(ground columns, the plate and handle, the pairs, the objects: (rows, 6)), "
          "ground_heights' exact_below [m], the ball's radius [m], the plate's object and "
          "the samples between the self clearance's anchors.")
      .def_prop_ro("objects", &MotionProof::objects, "K, the collision objects.")
      .def(
          "ground",
          [](MotionProof& self, const ProofTimeline& timeline, const Array& t, const Array& qd,
             const Array& links, const Array& placements,
             const std::optional<std::vector<long>>& columns, double margin) {
            auto samples = samples_of(self, t, qd, links, placements);
            return verdict(self.ground(timeline, std::move(samples),
                                       columns_of(columns, self.ground_columns()), margin));
          },
          nb::arg("timeline"), nb::arg("t"), nb::arg("qd"), nb::arg("links"),
          nb::arg("placements"), nb::arg("columns").none(), nb::arg("margin"),
          "Proves every object's lowest point (ground_heights)" FLYSWATTER_SAMPLES_DOC)
      .def(
          "base",
          [](MotionProof& self, const ProofTimeline& timeline, const Array& t, const Array& qd,
             const Array& links, const Array& placements,
             const std::optional<std::vector<long>>& columns, double margin) {
            auto samples = samples_of(self, t, qd, links, placements);
            return verdict(
                self.base(timeline, std::move(samples), columns_of(columns, 2), margin));
          },
          nb::arg("timeline"), nb::arg("t"), nb::arg("qd"), nb::arg("links"),
          nb::arg("placements"), nb::arg("columns").none(), nb::arg("margin"),
          "Proves the plate's and the handle's distance to the base sphere"
          FLYSWATTER_SAMPLES_DOC)
      .def(
          "self_distance",
          [](MotionProof& self, const ProofTimeline& timeline, const Array& t, const Array& qd,
             const Array& links, const Array& placements,
             const std::optional<std::vector<long>>& columns, double margin) {
            auto samples = samples_of(self, t, qd, links, placements);
            return verdict(self.self_distance(timeline, std::move(samples),
                                              columns_of(columns, self.pairs()), margin));
          },
          nb::arg("timeline"), nb::arg("t"), nb::arg("qd"), nb::arg("links"),
          nb::arg("placements"), nb::arg("columns").none(), nb::arg("margin"),
          "Proves every pair's distance (capsules, separating directions, exact "
          "distances)" FLYSWATTER_SAMPLES_DOC)
      .def(
          "waiting_ball",
          [](MotionProof& self, const ProofTimeline& timeline, const Array& t, const Array& qd,
             const Array& links, const Array& placements,
             const std::optional<std::vector<long>>& columns, double margin, const Array& fly) {
            auto samples = samples_of(self, t, qd, links, placements);
            return verdict(self.waiting_ball(timeline, std::move(samples),
                                             columns_of(columns, self.objects()), margin,
                                             vector3(fly, "fly")));
          },
          nb::arg("timeline"), nb::arg("t"), nb::arg("qd"), nb::arg("links"),
          nb::arg("placements"), nb::arg("columns").none(), nb::arg("margin"), nb::arg("fly"),
          "Proves the clearance of a ball waiting at fly (3,) [m] to every object"
          FLYSWATTER_SAMPLES_DOC)
      .def(
          "flying_ball",
          [](MotionProof& self, const ProofTimeline& timeline, const Array& t, const Array& qd,
             const Array& links, const Array& placements,
             const std::optional<std::vector<long>>& columns, double margin, const Array& fly,
             const Array& launch, double gravity, double contact, double landing) {
            auto samples = samples_of(self, t, qd, links, placements);
            const BallPath flight{vector3(fly, "fly"), vector3(launch, "launch"), gravity, contact,
                                landing};
            return verdict(self.flying_ball(timeline, std::move(samples),
                                            columns_of(columns, self.objects()), margin, flight));
          },
          nb::arg("timeline"), nb::arg("t"), nb::arg("qd"), nb::arg("links"),
          nb::arg("placements"), nb::arg("columns").none(), nb::arg("margin"), nb::arg("fly"),
          nb::arg("launch"), nb::arg("gravity"), nb::arg("contact"), nb::arg("landing"),
          "Proves the clearance of the ball flying from fly (3,) [m] at contact [s] with "
          "launch (3,) [m/s] under vertical gravity [m/s^2] until landing [s] to every "
          "object (1e3 m outside that span)" FLYSWATTER_SAMPLES_DOC);
}

}  // namespace flyswatter

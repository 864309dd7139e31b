// The Python bindings of DHChain and SelfBodies. Every array's shape is checked here, at
// the boundary: a wrong one is a ValueError naming the shape expected.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "hit_velocities.hpp"
#include "kinematics.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

using Array = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Indices = nb::ndarray<const std::int64_t, nb::c_contig, nb::device::cpu>;
using Owned = nb::ndarray<nb::numpy, double>;

template <typename A>
std::string shape_of(const A& array) {
  std::string out = "(";
  for (std::size_t i = 0; i < array.ndim(); ++i) {
    out += (i ? ", " : "") + std::to_string(array.shape(i));
  }
  return out + (array.ndim() == 1 ? ",)" : ")");
}

// The length n of an array of shape (n, *tail); a ValueError otherwise. `expected` names
// the shape in the message, e.g. "(n, 6)".
template <typename A>
std::size_t leading(const A& array, const char* name, std::initializer_list<std::size_t> tail,
                    const std::string& expected) {
  bool fits = array.ndim() == tail.size() + 1;
  std::size_t axis = 1;
  for (const std::size_t size : tail) fits = fits && array.shape(axis++) == size;
  if (!fits) {
    throw std::invalid_argument(std::string(name) + " must have shape " + expected + ", got " +
                                shape_of(array));
  }
  return array.shape(0);
}

// A new NumPy array of the given shape, owning its buffer.
Owned owned(std::initializer_list<std::size_t> shape) {
  std::size_t size = 1;
  for (const std::size_t s : shape) size *= s;
  auto* data = new double[size];
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return Owned(data, shape.size(), shape.begin(), owner);
}

template <std::size_t N>
std::array<double, N> fixed(const Array& array, const char* name,
                            std::initializer_list<std::size_t> shape, const std::string& expected) {
  bool fits = array.ndim() == shape.size();
  std::size_t axis = 0;
  for (const std::size_t size : shape) fits = fits && array.shape(axis++) == size;
  if (!fits) {
    throw std::invalid_argument(std::string(name) + " must have shape " + expected + ", got " +
                                shape_of(array));
  }
  std::array<double, N> out;
  std::copy(array.data(), array.data() + N, out.begin());
  return out;
}

DHChain make_chain(const Array& a, const Array& d, const Array& cos_alpha,
                   const Array& sin_alpha, const Array& world_dh0, const Array& dh_link,
                   const Indices& link_dh_index) {
  constexpr std::size_t J = DHChain::kJoints, L = DHChain::kLinks;
  const auto links = fixed<L * 16>(dh_link, "dh_link", {L, 4, 4}, "(7, 4, 4)");
  std::array<Transform, L> offsets;
  for (std::size_t l = 0; l < L; ++l) {
    std::copy(links.begin() + 16 * l, links.begin() + 16 * (l + 1), offsets[l].begin());
  }
  if (leading(link_dh_index, "link_dh_index", {}, "(7,)") != L) {
    throw std::invalid_argument("link_dh_index must have shape (7,), got " +
                                shape_of(link_dh_index));
  }
  std::array<int, L> index;
  for (std::size_t l = 0; l < L; ++l) {
    const std::int64_t i = link_dh_index.data()[l];
    index[l] = i < 0 || i >= DHChain::kFrames ? -1 : static_cast<int>(i);
  }
  return DHChain(fixed<J>(a, "a", {J}, "(6,)"), fixed<J>(d, "d", {J}, "(6,)"),
                 fixed<J>(cos_alpha, "cos_alpha", {J}, "(6,)"),
                 fixed<J>(sin_alpha, "sin_alpha", {J}, "(6,)"),
                 fixed<16>(world_dh0, "world_dh0", {4, 4}, "(4, 4)"), offsets, index);
}

SelfBodies make_bodies(const DHChain& chain, const Indices& link, const Array& link_object,
                       const Array& capsules, const Array& radii, const Indices& pairs,
                       const std::vector<Array>& vertices) {
  const std::size_t K = leading(link, "link", {}, "(K,)");
  const std::string k = std::to_string(K);
  if (leading(link_object, "link_object", {4, 4}, "(" + k + ", 4, 4)") != K ||
      leading(capsules, "capsules", {2, 3}, "(" + k + ", 2, 3)") != K ||
      leading(radii, "radii", {}, "(" + k + ",)") != K || vertices.size() != K) {
    throw std::invalid_argument("link_object, capsules, radii and vertices must have one entry "
                                "per object (" + k + ")");
  }
  std::vector<int> links(K);
  std::vector<Transform> placed(K);
  std::vector<std::array<double, 6>> ends(K);
  std::vector<std::vector<double>> hulls(K);
  for (std::size_t i = 0; i < K; ++i) {
    const std::int64_t l = link.data()[i];
    links[i] = l < SelfBodies::kBase || l >= DHChain::kLinks ? DHChain::kLinks
                                                             : static_cast<int>(l);
    std::copy(link_object.data() + 16 * i, link_object.data() + 16 * (i + 1), placed[i].begin());
    std::copy(capsules.data() + 6 * i, capsules.data() + 6 * (i + 1), ends[i].begin());
    const std::size_t V = leading(vertices[i], "each object's vertices", {3}, "(V, 3)");
    hulls[i].assign(vertices[i].data(), vertices[i].data() + 3 * V);
  }
  const std::size_t P = leading(pairs, "pairs", {2}, "(P, 2)");
  std::vector<std::array<std::int64_t, 2>> checked(P);
  for (std::size_t p = 0; p < P; ++p) checked[p] = {pairs.data()[2 * p], pairs.data()[2 * p + 1]};
  return SelfBodies(chain, std::move(links), std::move(placed), std::move(ends),
                    std::vector<double>(radii.data(), radii.data() + K), std::move(checked),
                    std::move(hulls));
}

// The batch length n of the (n, K, 4, 4) placements of `bodies`.
std::size_t placements_rows(const SelfBodies& bodies, const Array& placements) {
  const std::size_t K = bodies.objects();
  return leading(placements, "placements", {K, 4, 4}, "(n, " + std::to_string(K) + ", 4, 4)");
}

}  // namespace

void bind_kinematics(nb::module_& m) {
  constexpr std::size_t F = DHChain::kFrames, L = DHChain::kLinks;
  nb::class_<DHChain>(m, "DHChain",
                      "The closed-form kinematics of a UR arm over batches of configurations.")
      .def("__init__",
           [](DHChain* self, const Array& a, const Array& d, const Array& cos_alpha,
              const Array& sin_alpha, const Array& world_dh0, const Array& dh_link,
              const Indices& link_dh_index) {
             new (self)
                 DHChain(make_chain(a, d, cos_alpha, sin_alpha, world_dh0, dh_link, link_dh_index));
           },
           nb::arg("a"), nb::arg("d"), nb::arg("cos_alpha"), nb::arg("sin_alpha"),
           nb::arg("world_dh0"), nb::arg("dh_link"), nb::arg("link_dh_index"),
           "The DH table (a, d and the twists' cosines and sines, each (6,)), DH frame 0 in the "
           "world (4, 4), and the 7 link frames: each one's offset from its DH frame (7, 4, 4) "
           "and that frame's index (7,).")
      .def(
          "frames",
          [](const DHChain& self, const Array& q) {
            const std::size_t n = leading(q, "q", {DHChain::kJoints}, "(n, 6)");
            Owned out = owned({n, F, 4, 4});
            self.frames(q.data(), n, out.data());
            return out;
          },
          nb::arg("q"), "(n, 7, 4, 4) the DH frames 0..6 in the world, of q (n, 6) [rad].")
      .def(
          "links",
          [](const DHChain& self, const Array& q) {
            const std::size_t n = leading(q, "q", {DHChain::kJoints}, "(n, 6)");
            Owned out = owned({n, L, 4, 4});
            self.links(q.data(), n, out.data());
            return out;
          },
          nb::arg("q"), "(n, 7, 4, 4) the link frames in the world, of q (n, 6) [rad].")
      .def(
          "links_of_frames",
          [](const DHChain& self, const Array& frames) {
            const std::size_t n = leading(frames, "frames", {F, 4, 4}, "(n, 7, 4, 4)");
            Owned out = owned({n, L, 4, 4});
            self.links_of_frames(frames.data(), n, out.data());
            return out;
          },
          nb::arg("frames"), "(n, 7, 4, 4) the link frames, of the DH frames (n, 7, 4, 4).")
      .def(
          "point_velocities",
          [](const DHChain& self, const Array& q, const Array& qd, const Array& point) {
            const std::size_t n = leading(q, "q", {DHChain::kJoints}, "(n, 6)");
            const std::string expected = "(" + std::to_string(n) + ", 6)";
            if (leading(qd, "qd", {DHChain::kJoints}, expected) != n) {
              throw std::invalid_argument("qd must have shape " + expected + ", got " +
                                          shape_of(qd));
            }
            if (point.ndim() != 1 || point.shape(0) != 3) {
              throw std::invalid_argument("point must have shape (3,), got " + shape_of(point));
            }
            Owned out = owned({n, 6});
            self.point_velocities(q.data(), qd.data(), n, point.data(), out.data());
            return out;
          },
          nb::arg("q"), nb::arg("qd"), nb::arg("point"),
          "(n, 6) [v; w] = J(q) qd: the velocity of a point (3,) fixed in tool0 [m/s] and the "
          "tool's angular velocity [rad/s], world axes, of q and qd (n, 6).")
      .def(
          "hit_velocities",
          [](const DHChain& self, const Array& q, const Array& R, const Array& v,
             const Array& point, const Array& limit, const Array& probe,
             std::tuple<int, int> tilt_roll, double rank_tolerance, bool least_demanding) {
            const std::size_t n = leading(q, "q", {DHChain::kJoints}, "(n, 6)");
            const std::string rows = "(" + std::to_string(n);
            if (leading(R, "R", {3, 3}, rows + ", 3, 3)") != n) {
              throw std::invalid_argument("R must have shape " + rows + ", 3, 3), got " +
                                          shape_of(R));
            }
            if (leading(v, "v", {3}, rows + ", 3)") != n) {
              throw std::invalid_argument("v must have shape " + rows + ", 3), got " +
                                          shape_of(v));
            }
            HitTasks tasks{};
            tasks.point = fixed<3>(point, "point", {3}, "(3,)");
            tasks.limit = fixed<6>(limit, "limit", {6}, "(6,)");
            tasks.probe = fixed<6>(probe, "probe", {6}, "(6,)");
            tasks.tilt_roll = {std::get<0>(tilt_roll), std::get<1>(tilt_roll)};
            for (const int axis : tasks.tilt_roll) {
              if (axis < 0 || axis > 2) throw std::invalid_argument("tilt_roll axes are 0, 1 or 2");
            }
            tasks.rank_tolerance = rank_tolerance;
            Owned qd = owned({n, 6}), ratio = owned({n}), b = owned({n, 6});
            Owned range = owned({n, 2});
            auto* posed = new bool[n];
            nb::capsule owner(posed, [](void* p) noexcept { delete[] static_cast<bool*>(p); });
            hit_velocities(self, tasks, q.data(), R.data(), v.data(), n, least_demanding,
                           qd.data(), ratio.data(), b.data(), range.data(), posed);
            return std::make_tuple(qd, ratio, b, range,
                                   nb::ndarray<nb::numpy, bool, nb::ndim<1>>(posed, {n}, owner));
          },
          nb::arg("q"), nb::arg("R"), nb::arg("v"), nb::arg("point"), nb::arg("limit"),
          nb::arg("probe"), nb::arg("tilt_roll"), nb::arg("rank_tolerance"),
          nb::arg("least_demanding"),
          "(qd (n, 6), ratio (n,), b (n, 6), null_range (n, 2), well_posed (n,)): the five hit "
          "tasks' joint velocities of poses q (n, 6) whose tip (`point` (3,) in tool0) has "
          "orientation R (n, 3, 3) and velocity v (n, 3) [m/s], completed by the row `probe` "
          "(6,), the rotation rates about the tip axes `tilt_roll` held at zero, within the "
          "speed limits `limit` (6,) (see flyswatter.planning.precise.hit_states).");

  m.def(
      "representatives",
      [](const Array& steps, double spread) {
        const std::size_t count = leading(steps, "steps", {}, "(n - 1,)");
        std::vector<std::int64_t> indices;
        std::vector<double> spreads;
        representatives(steps.data(), count, spread, indices, spreads);
        Owned sums = owned({spreads.size()});
        std::copy(spreads.begin(), spreads.end(), sums.data());
        auto* kept = new std::vector<std::int64_t>(std::move(indices));
        nb::capsule owner(kept, [](void* p) noexcept {
          delete static_cast<std::vector<std::int64_t>*>(p);
        });
        return std::make_tuple(
            nb::ndarray<nb::numpy, std::int64_t, nb::ndim<1>>(kept->data(), {kept->size()}, owner),
            sums);
      },
      nb::arg("steps"), nb::arg("spread"),
      "(indices (m,), spreads (m,)): the representatives of n configurations whose "
      "consecutive steps (n - 1,) move any two bodies by at most so much [m], each "
      "standing for the following ones until the steps summed from it pass `spread` [m], "
      "and the sum each stands for.");

  nb::class_<SelfBodies>(m, "SelfBodies",
                         "The arm's collision objects for the self-collision broad phase.")
      .def("__init__",
           [](SelfBodies* self, const DHChain& chain, const Indices& link,
              const Array& link_object, const Array& capsules, const Array& radii,
              const Indices& pairs, const std::vector<Array>& vertices) {
             new (self)
                 SelfBodies(make_bodies(chain, link, link_object, capsules, radii, pairs, vertices));
           },
           nb::arg("chain"), nb::arg("link"), nb::arg("link_object"), nb::arg("capsules"),
           nb::arg("radii"), nb::arg("pairs"), nb::arg("vertices"),
           "K objects on the chain's links: each one's link (K,: an index of the chain's link "
           "frames, or -1 for the base), its placement there (K, 4, 4), its capsule's segment "
           "ends (K, 2, 3) in its own frame and radius (K,), and its hull's vertices (a list "
           "of K (V, 3) arrays); the pairs checked (P, 2).")
      .def_prop_ro("objects", &SelfBodies::objects, "The number of objects, K.")
      .def_prop_ro("pairs", &SelfBodies::pairs, "The number of pairs, P.")
      .def(
          "placements",
          [](const SelfBodies& self, const Array& links) {
            const std::size_t n = leading(links, "links", {L, 4, 4}, "(n, 7, 4, 4)");
            Owned out = owned({n, self.objects(), 4, 4});
            self.placements(links.data(), n, out.data());
            return out;
          },
          nb::arg("links"), "(n, K, 4, 4) the objects in the world, of the link frames.")
      .def(
          "placements_of_q",
          [](const SelfBodies& self, const Array& q) {
            const std::size_t n = leading(q, "q", {DHChain::kJoints}, "(n, 6)");
            Owned links = owned({n, L, 4, 4});
            Owned out = owned({n, self.objects(), 4, 4});
            self.placements_of_q(q.data(), n, links.data(), out.data());
            return std::make_tuple(links, out);
          },
          nb::arg("q"),
          "(links (n, 7, 4, 4), placements (n, K, 4, 4)): the link frames and the objects in "
          "the world, of q (n, 6) [rad].")
      .def(
          "capsule_distances",
          [](const SelfBodies& self, const Array& placements) {
            const std::size_t n = placements_rows(self, placements);
            Owned out = owned({n, self.pairs()});
            self.capsule_distances(placements.data(), n, out.data());
            return out;
          },
          nb::arg("placements"),
          "(n, P) each pair's capsule-to-capsule distance [m], of the placements (n, K, 4, 4).")
      .def(
          "separating_bounds",
          [](const SelfBodies& self, const Array& placements, const Indices& which,
             const Array& directions) {
            const std::size_t n = placements_rows(self, placements);
            const std::size_t J = leading(which, "pairs", {}, "(J,)");
            const std::string expected =
                "(" + std::to_string(n) + ", " + std::to_string(J) + ", 3)";
            if (leading(directions, "directions", {J, 3}, expected) != n) {
              throw std::invalid_argument("directions must have shape " + expected + ", got " +
                                          shape_of(directions));
            }
            Owned out = owned({n, J});
            self.separating_bounds(placements.data(), n, which.data(), J, directions.data(),
                                   out.data());
            return out;
          },
          nb::arg("placements"), nb::arg("pairs"), nb::arg("directions"),
          "(n, J) lower bounds on the distances of the pairs (J,) [m] from the directions "
          "(n, J, 3), each in its pair's first object's frame: the hulls' extents along it.");
}

}  // namespace flyswatter

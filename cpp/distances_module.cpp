// The Python bindings of the hull distances (distances.hpp): batches cross as NumPy arrays,
// once per call, and their shapes are checked here.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <coal/config.hh>

#include "distances.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

// Arrays of any shape: their shapes are checked below, so that a wrong one is a ValueError
using Doubles = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Indices = nb::ndarray<const std::int64_t, nb::c_contig, nb::device::cpu>;

constexpr std::size_t kAny = static_cast<std::size_t>(-1);  // any length along that axis

// Throws std::invalid_argument (ValueError) unless `array` has `shape` (kAny: any length);
// `expected` spells the shape for the message.
template <typename Array>
void check_shape(const Array& array, const std::string& name,
                 std::initializer_list<std::size_t> shape, const std::string& expected) {
  bool fits = array.ndim() == shape.size();
  std::size_t axis = 0;
  for (const std::size_t length : shape) {
    if (fits && length != kAny && array.shape(axis) != length) fits = false;
    ++axis;
  }
  if (!fits) throw std::invalid_argument(name + " must be an " + expected + " array");
}

// A fresh NumPy array of the given shape, which owns `data` (allocated with new[]).
template <std::size_t N>
nb::ndarray<nb::numpy, double> owned(double* data, const std::array<std::size_t, N>& shape) {
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return nb::ndarray<nb::numpy, double>(data, N, shape.data(), owner);
}

// The row count m of placements (m, K, 4, 4), checked with the (m,) indices that go with them.
std::size_t batch_rows(const HullDistances& hulls, const Doubles& placements,
                       const Indices& indices, const char* name) {
  const std::size_t k = hulls.objects();
  check_shape(placements, "placements", {kAny, k, 4, 4}, "(m, " + std::to_string(k) + ", 4, 4)");
  check_shape(indices, name, {placements.shape(0)}, "(m,)");
  return placements.shape(0);
}

}  // namespace

void bind_distances(nb::module_& m) {
  // the coal release whose headers the module was compiled with: its library must match
  m.attr("coal_version") = COAL_VERSION;
  nb::class_<HullShape>(m, "HullShape", "One collision object as coal measures it.")
      .def_static(
          "convex",
          [](const Doubles& points, const Indices& triangles) {
            check_shape(points, "points", {kAny, 3}, "(n, 3)");
            check_shape(triangles, "triangles", {kAny, 3}, "(m, 3)");
            return HullShape::convex(points.data(), points.shape(0), triangles.data(),
                                     triangles.shape(0));
          },
          nb::arg("points"), nb::arg("triangles"),
          "A convex polytope: its vertices (n, 3) [m] and its triangles (m, 3), indices "
          "into the vertices (those of coal's convex hull of a mesh).")
      .def_static(
          "box",
          [](const Doubles& half_sides) {
            check_shape(half_sides, "half_sides", {3}, "(3,)");
            return HullShape::box(Eigen::Map<const Eigen::Vector3d>(half_sides.data()));
          },
          nb::arg("half_sides"), "A box centred on its origin, of half sides (3,) [m].")
      .def_static("cylinder", &HullShape::cylinder, nb::arg("radius"), nb::arg("half_length"),
                  "A cylinder along its z axis, centred on its origin [m].");

  nb::class_<HullDistances>(m, "HullDistances",
                            "Exact (coal) distances between collision objects' hulls.")
      .def(
          "__init__",
          [](HullDistances* self, std::vector<HullShape> shapes, const Indices& pairs) {
            check_shape(pairs, "pairs", {kAny, 2}, "(P, 2)");
            std::vector<std::array<std::int64_t, 2>> rows(pairs.shape(0));
            for (std::size_t p = 0; p < rows.size(); ++p) {
              rows[p] = {pairs.data()[2 * p], pairs.data()[2 * p + 1]};
            }
            new (self) HullDistances(std::move(shapes), std::move(rows));
          },
          nb::arg("shapes"), nb::arg("pairs"),
          "The objects' shapes (K) and the pairs checked (P, 2), indices into the shapes.")
      .def_prop_ro("objects", &HullDistances::objects, "The number of objects, K.")
      .def_prop_ro("pairs", &HullDistances::pairs, "The number of pairs, P.")
      .def(
          "pair_distances",
          [](HullDistances& self, const Doubles& placements, const Indices& pairs) {
            const std::size_t n = batch_rows(self, placements, pairs, "pairs");
            auto* out = new double[n];
            auto array = owned<1>(out, {n});
            self.pair_distances(placements.data(), pairs.data(), n, out);
            return array;
          },
          nb::arg("placements"), nb::arg("pairs"),
          "(m,) the distance of pair pairs[i] with the objects at placements[i] "
          "(m, K, 4, 4) [m], negative for penetration.")
      .def(
          "witness_directions",
          [](HullDistances& self, const Doubles& placements, const Indices& pairs) {
            const std::size_t n = batch_rows(self, placements, pairs, "pairs");
            auto* distances = new double[n];
            auto first = owned<1>(distances, {n});
            auto* directions = new double[3 * n];
            auto second = owned<2>(directions, {n, 3});
            self.witness_directions(placements.data(), pairs.data(), n, distances, directions);
            return std::make_tuple(first, second);
          },
          nb::arg("placements"), nb::arg("pairs"),
          "(distances (m,), directions (m, 3)): each pair's distance and the unit direction "
          "from its second body to its first, in the first body's frame (between the "
          "bodies' origins where the nearest points coincide).")
      .def(
          "point_distances",
          [](HullDistances& self, const Doubles& placements, const Indices& objects,
             const Doubles& centres) {
            check_shape(placements, "placements", {kAny, 4, 4}, "(m, 4, 4)");
            const std::size_t n = placements.shape(0);
            check_shape(objects, "objects", {n}, "(m,)");
            check_shape(centres, "centres", {n, 3}, "(m, 3)");
            auto* out = new double[n];
            auto array = owned<1>(out, {n});
            self.point_distances(placements.data(), objects.data(), centres.data(), n, out);
            return array;
          },
          nb::arg("placements"), nb::arg("objects"), nb::arg("centres"),
          "(m,) the distance from centres[i] to object objects[i] placed at placements[i] "
          "[m], negative inside its hull.")
      .def(
          "nearest",
          [](HullDistances& self, const Doubles& placements, const Doubles& bounds,
             const Indices& order, const Doubles& offsets, double below) {
            const std::size_t k = self.objects(), p = self.pairs();
            check_shape(placements, "placements", {kAny, k, 4, 4},
                        "(n, " + std::to_string(k) + ", 4, 4)");
            const std::size_t n = placements.shape(0);
            check_shape(bounds, "bounds", {n, p}, "(n, " + std::to_string(p) + ")");
            check_shape(order, "order", {kAny}, "(L,)");
            check_shape(offsets, "offsets", {n}, "(n,)");
            const NearestPair best = self.nearest(placements.data(), n, bounds.data(),
                                                  order.data(), order.shape(0), offsets.data(),
                                                  below);
            auto* witnesses = new double[6];
            for (int w = 0; w < 2; ++w) {
              for (int c = 0; c < 3; ++c) witnesses[3 * w + c] = best.witnesses[w][c];
            }
            return std::make_tuple(best.distance, static_cast<std::int64_t>(best.candidate),
                                   owned<2>(witnesses, {2, 3}));
          },
          nb::arg("placements"), nb::arg("bounds"), nb::arg("order"), nb::arg("offsets"),
          nb::arg("below"),
          "(distance, candidate, witnesses (2, 3)): branch and bound over the candidates "
          "row * P + pair of placements (n, K, 4, 4), taken in `order`, each bounded from "
          "below by bounds (n, P) and its distance lowered by offsets[row]; the nearest "
          "below `below`, stopping at the first bound no nearer than it (candidate -1 if "
          "none is nearer than `below`).")
      .def(
          "nearest_distance",
          [](HullDistances& self, const SelfBodies& bodies, const Doubles& placements,
             const Doubles& bounds, const Indices& order, const Doubles& offsets,
             double margin, const std::optional<Doubles>& q,
             const std::optional<Doubles>& rates) {
            const std::size_t k = self.objects(), p = self.pairs();
            check_shape(placements, "placements", {kAny, k, 4, 4},
                        "(n, " + std::to_string(k) + ", 4, 4)");
            const std::size_t n = placements.shape(0);
            check_shape(bounds, "bounds", {n, p}, "(n, " + std::to_string(p) + ")");
            check_shape(order, "order", {kAny}, "(L,)");
            check_shape(offsets, "offsets", {n}, "(n,)");
            if (!(margin >= 0.0)) throw std::invalid_argument("the margin must be >= 0");
            if (q.has_value() != rates.has_value()) {
              throw std::invalid_argument("q and rates go together: both or neither");
            }
            if (q.has_value()) {
              check_shape(*q, "q", {n, 6}, "(n, 6)");
              check_shape(*rates, "rates", {p, 6}, "(" + std::to_string(p) + ", 6)");
              for (std::size_t i = 0; i < p * 6; ++i) {
                if (!(rates->data()[i] >= 0.0)) {
                  throw std::invalid_argument("the pairs' rates must be >= 0");
                }
              }
            }
            return self.nearest_distance(bodies, placements.data(), n, bounds.data(),
                                         order.data(), order.shape(0), offsets.data(), margin,
                                         q ? q->data() : nullptr,
                                         rates ? rates->data() : nullptr);
          },
          nb::arg("bodies"), nb::arg("placements"), nb::arg("bounds"), nb::arg("order"),
          nb::arg("offsets"), nb::arg("margin"), nb::arg("q").none() = nb::none(),
          nb::arg("rates").none() = nb::none(),
          "nearest's smallest distance (below infinity), with each candidate bounded first "
          "by the separating directions of its pair's last exact distances (bodies: the "
          "SelfBodies of the same objects and pairs): one they prove no nearer than the "
          "nearest found, by `margin` [m] more, is passed over.");
}

}  // namespace flyswatter

// The clearances' bindings: every array's shape is checked here, so that no batch the
// NumPy code would refuse is read out of its bounds.
#include "clearance_bindings.hpp"

#include <nanobind/ndarray.h>
#include <nanobind/stl/vector.h>

#include <cstddef>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

#include "clearance.hpp"

namespace nb = nanobind;

namespace flyswatter {

namespace {

// Any shape: the shape is checked against what each argument must be.
using Array = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Result = nb::ndarray<nb::numpy, double>;

// Does the array have exactly this shape (-1: any extent)?
bool shaped(const Array& array, std::initializer_list<long> shape) {
  if (array.ndim() != shape.size()) return false;
  std::size_t axis = 0;
  for (long extent : shape) {
    if (extent >= 0 && array.shape(axis) != static_cast<std::size_t>(extent)) return false;
    ++axis;
  }
  return true;
}

void require(const Array& array, std::initializer_list<long> shape, const std::string& what) {
  if (!shaped(array, shape)) throw std::invalid_argument(what);
}

Eigen::Vector3d vector3(const Array& array, const char* name) {
  require(array, {3}, std::string(name) + " must be a 3-vector");
  return Eigen::Vector3d(array.data()[0], array.data()[1], array.data()[2]);
}

Placement placement(const Array& array, const char* name) {
  require(array, {4, 4}, std::string(name) + " must be a (4, 4) placement");
  return Eigen::Map<const Placement>(array.data());
}

std::size_t link_index(long link) {
  if (link < 0 || link >= static_cast<long>(kLinkCount)) {
    throw std::invalid_argument("a link index must be in [0, " + std::to_string(kLinkCount) +
                                ")");
  }
  return static_cast<std::size_t>(link);
}

// A C-ordered array of doubles of this shape, owned by NumPy, filled by fill(data).
template <typename Fill>
Result owned(std::initializer_list<std::size_t> shape, Fill fill) {
  std::size_t size = 1;
  for (std::size_t extent : shape) size *= extent;
  auto* data = new double[size];
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  fill(data);
  return Result(data, shape, owner);
}

// The row count of a batch of link placements.
std::size_t link_rows(const Array& links) {
  require(links, {-1, static_cast<long>(kLinkCount), 4, 4},
          "links must be an (n, " + std::to_string(kLinkCount) + ", 4, 4) array");
  return links.shape(0);
}

}  // namespace

void bind_clearance(nb::module_& m) {
  nb::class_<GroundClearance>(
      m, "GroundClearance",
      "The ground and base clearances of batches of link placements (ClearanceGeometry).")
      .def(
          "__init__",
          [](GroundClearance* self, const std::vector<long>& mesh_links,
             const std::vector<Array>& mesh_vertices, const Array& mesh_centres,
             const Array& mesh_radii, const std::vector<long>& inner_links,
             const Array& inner_centres, const Array& inner_radii, const Array& tool0_plate,
             const Array& tool0_handle, const Array& plate_half_extents,
             double handle_half_length, double handle_radius, double base_radius) {
            const auto meshes = static_cast<long>(mesh_links.size());
            if (mesh_vertices.size() != mesh_links.size()) {
              throw std::invalid_argument("one vertex array per mesh");
            }
            require(mesh_centres, {meshes, 3}, "mesh_centres must be (meshes, 3)");
            require(mesh_radii, {meshes}, "mesh_radii must be (meshes,)");
            const auto balls = static_cast<long>(inner_links.size());
            require(inner_centres, {balls, 3}, "inner_centres must be (balls, 3)");
            require(inner_radii, {balls}, "inner_radii must be (balls,)");
            ClearanceShapes geometry;
            for (long k = 0; k < meshes; ++k) {
              const Array& vertices = mesh_vertices[static_cast<std::size_t>(k)];
              if (!shaped(vertices, {-1, 3}) || vertices.shape(0) == 0) {
                throw std::invalid_argument("a mesh's vertices must be a (V, 3) array, V > 0");
              }
              const double* c = mesh_centres.data() + 3 * k;
              geometry.meshes.push_back(
                  {link_index(mesh_links[static_cast<std::size_t>(k)]),
                   Eigen::Map<const Points>(vertices.data(),
                                            static_cast<Eigen::Index>(vertices.shape(0)), 3)
                       .transpose(),
                   Eigen::Vector3d(c[0], c[1], c[2]), mesh_radii.data()[k]});
            }
            for (long k = 0; k < balls; ++k) {
              const double* c = inner_centres.data() + 3 * k;
              geometry.inner_balls.push_back({link_index(inner_links[static_cast<std::size_t>(k)]),
                                              Eigen::Vector3d(c[0], c[1], c[2]),
                                              inner_radii.data()[k]});
            }
            geometry.tool0_plate = placement(tool0_plate, "tool0_plate");
            geometry.tool0_handle = placement(tool0_handle, "tool0_handle");
            geometry.plate_half_extents = vector3(plate_half_extents, "plate_half_extents");
            geometry.handle_half_length = handle_half_length;
            geometry.handle_radius = handle_radius;
            geometry.base_radius = base_radius;
            new (self) GroundClearance(std::move(geometry));
          },
          nb::arg("mesh_links"), nb::arg("mesh_vertices"), nb::arg("mesh_centres"),
          nb::arg("mesh_radii"), nb::arg("inner_links"), nb::arg("inner_centres"),
          nb::arg("inner_radii"), nb::arg("tool0_plate"), nb::arg("tool0_handle"),
          nb::arg("plate_half_extents"), nb::arg("handle_half_length"),
          nb::arg("handle_radius"), nb::arg("base_radius"),
          "Each mesh's link (an index into the link placements), hull vertices (V, 3), "
          "bounding-sphere centre and radius in its link frame; each inner ball's link, "
          "centre and radius; the plate's and the handle's placements on tool0 (4, 4), the "
          "plate's half sizes, the handle's half length and radius and the base sphere's "
          "radius [m].")
      .def_prop_ro("columns", &GroundClearance::columns,
                   "The columns of ground_heights: the meshes, the plate, the handle.")
      .def(
          "ground_heights",
          [](const GroundClearance& self, const Array& links, double exact_below) {
            const std::size_t n = link_rows(links);
            return owned({n, self.columns()}, [&](double* out) {
              self.ground_heights(links.data(), n, exact_below, out);
            });
          },
          nb::arg("links"), nb::arg("exact_below"),
          "(n, columns) each object's lowest point [m] of links (n, 7, 4, 4); a mesh whose "
          "bounding sphere's bottom is not below exact_below reports that bottom.")
      .def(
          "base_clearances",
          [](const GroundClearance& self, const Array& links) {
            const std::size_t n = link_rows(links);
            return owned({n, 2}, [&](double* out) { self.base_clearances(links.data(), n, out); });
          },
          nb::arg("links"), "(n, 2) the plate's and the handle's distance to the base sphere [m].")
      .def(
          "ground_upper_bound",
          [](const GroundClearance& self, const Array& links) {
            const std::size_t n = link_rows(links);
            return owned({n}, [&](double* out) { self.ground_upper_bound(links.data(), n, out); });
          },
          nb::arg("links"),
          "(n,) the lowest inner-ball bottom or plate corner [m], an upper bound on the "
          "ground clearance.");

  nb::class_<BallClearance>(m, "BallClearance",
                            "A ball's clearance to every collision object of SelfCollision.")
      .def(
          "__init__",
          [](BallClearance* self, const Array& capsules, const Array& radii, long plate,
             const Array& plate_half_extents, double ball_radius) {
            require(capsules, {-1, 2, 3}, "capsules must be a (K, 2, 3) array");
            const auto objects = static_cast<long>(capsules.shape(0));
            require(radii, {objects}, "radii must be (K,)");
            if (plate < 0 || plate >= objects) {
              throw std::invalid_argument("plate must be a column in [0, K)");
            }
            new (self) BallClearance(
                Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>>(
                    capsules.data(), objects, 6),
                Eigen::Map<const Eigen::VectorXd>(radii.data(), objects),
                static_cast<std::size_t>(plate), vector3(plate_half_extents, "plate_half_extents"),
                ball_radius);
          },
          nb::arg("capsules"), nb::arg("radii"), nb::arg("plate"), nb::arg("plate_half_extents"),
          nb::arg("ball_radius"),
          "Each object's capsule (K, 2, 3: segment ends in its frame) and radius (K,), the "
          "plate's column and half sizes, the ball's radius [m].")
      .def_prop_ro("objects", &BallClearance::objects, "K, the collision objects.")
      .def(
          "gaps",
          [](const BallClearance& self, const Array& balls, const Array& placements) {
            require(balls, {-1, 3}, "balls must be an (n, 3) array");
            const std::size_t n = balls.shape(0);
            const auto objects = static_cast<long>(self.objects());
            require(placements, {static_cast<long>(n), objects, 4, 4},
                    "placements must be an (n, " + std::to_string(objects) +
                        ", 4, 4) array of the balls' n");
            return owned({n, self.objects()}, [&](double* out) {
              self.gaps(balls.data(), placements.data(), n, out);
            });
          },
          nb::arg("balls"), nb::arg("placements"),
          "(n, K) each ball's clearance to every object [m], ball radius included: to the "
          "object's capsule, to the plate's box exactly.");
}

}  // namespace flyswatter

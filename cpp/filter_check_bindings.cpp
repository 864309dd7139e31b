// The Python bindings of the safety filter's exact check (filter_check.hpp): its numbers
// cross once, at construction, their shapes checked; each check takes q and returns its
// measurements as NumPy arrays.
#include "filter_check_bindings.hpp"

#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "array_rows.hpp"
#include "capsules.hpp"
#include "dynamics.hpp"
#include "filter_check.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

using Vector = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Matrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Indices = nb::ndarray<const std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Array = nb::ndarray<nb::numpy, double>;

std::vector<std::size_t> objects_of(const Indices& array) {
  std::vector<std::size_t> out(array.shape(0));
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (array.data()[i] < 0) throw std::invalid_argument("an object index is negative");
    out[i] = static_cast<std::size_t>(array.data()[i]);
  }
  return out;
}

// A pin.SE3 from its (12,) numbers: the rotation row by row, then the translation.
pinocchio::SE3 placement_of(const double* numbers) {
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(numbers);
  return pinocchio::SE3(Eigen::Matrix3d(R), Eigen::Map<const Eigen::Vector3d>(numbers + 9));
}

// A fresh NumPy array of the given shape.
Array fresh(std::size_t n, std::vector<std::size_t> shape, double** data) {
  *data = new double[n > 0 ? n : 1];
  nb::capsule owner(*data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return Array(*data, shape.size(), shape.data(), owner);
}

}  // namespace

void bind_filter_check(nb::module_& m) {
  nb::class_<FilterCheck>(m, "FilterCheck", "The safety filter's exact check of one configuration.")
      .def(
          "__init__",
          [](FilterCheck* self, std::vector<int> parents, std::vector<std::string> joint_types,
             const Matrix& axes, const Matrix& joint_placements, std::vector<int> object_joints,
             const Matrix& object_placements, const Indices& meshes,
             const std::vector<Matrix>& vertices, std::size_t plate, std::size_t handle,
             const Matrix& plate_corners, const Vector& plate_half_extents,
             double handle_half_length, double handle_radius, double base_radius,
             double segment_epsilon, const Indices& bodies, double certified,
             const SelfBodies& self_bodies, HullDistances& hulls,
             std::vector<HullShape> revolved_shapes, const Indices& revolved_pairs,
             const Indices& revolved_others, const Vector& cylinder, const nb::object& dgemv) {
            ModelNumbers numbers;
            const auto n = static_cast<Eigen::Index>(parents.size());
            numbers.parents = std::move(parents);
            numbers.joint_types = std::move(joint_types);
            numbers.axes = rows_of<decltype(numbers.axes)>(axes, "axes", 3);
            numbers.placements =
                rows_of<decltype(numbers.placements)>(joint_placements, "joint_placements", 12);
            // the kinematics needs no inertia: zero bodies, no armature, no gravity
            numbers.masses = Eigen::VectorXd::Zero(n);
            numbers.levers = decltype(numbers.levers)::Zero(n, 3);
            numbers.rotational = decltype(numbers.rotational)::Zero(n, 9);
            numbers.armature = Eigen::VectorXd::Zero(std::max<Eigen::Index>(n - 1, 0));
            numbers.gravity = Eigen::Vector3d::Zero();
            if (object_placements.shape(1) != 12 ||
                object_placements.shape(0) != object_joints.size()) {
              throw std::invalid_argument("object_placements must be (O, 12), one per object");
            }
            std::vector<pinocchio::SE3> placed;
            for (std::size_t k = 0; k < object_joints.size(); ++k) {
              placed.push_back(placement_of(object_placements.data() + 12 * k));
            }
            ClearanceNumbers clearance;
            clearance.meshes = objects_of(meshes);
            for (const Matrix& v : vertices) {
              clearance.vertices.push_back(rows_of<VertexRows>(v, "vertices", 3));
            }
            if (plate_corners.shape(0) != 8 || plate_corners.shape(1) != 3 ||
                plate_half_extents.shape(0) != 3 || cylinder.shape(0) != 12) {
              throw std::invalid_argument(
                  "plate_corners must be (8, 3), plate_half_extents (3,) and cylinder (12,)");
            }
            std::copy(plate_corners.data(), plate_corners.data() + 24,
                      clearance.plate_corners.data());
            clearance.plate = plate;
            clearance.handle = handle;
            clearance.plate_half_extents = Eigen::Map<const Eigen::Vector3d>(plate_half_extents.data());
            clearance.handle_half_length = handle_half_length;
            clearance.handle_radius = handle_radius;
            clearance.base_radius = base_radius;
            clearance.segment_epsilon = segment_epsilon;
            PairNumbers pairs;
            pairs.bodies = objects_of(bodies);
            pairs.certified = certified;
            pairs.revolved_pairs.assign(revolved_pairs.data(),
                                        revolved_pairs.data() + revolved_pairs.shape(0));
            pairs.cylinder = placement_of(cylinder.data());
            if (revolved_others.shape(0) != revolved_pairs.shape(0)) {
              throw std::invalid_argument("every revolved pair needs its other body");
            }
            std::vector<std::array<std::int64_t, 2>> around;
            for (std::size_t j = 0; j < revolved_others.shape(0); ++j) {
              around.push_back({0, revolved_others.data()[j] + 1});
            }
            new (self) FilterCheck(build_model(numbers), std::move(object_joints),
                                   std::move(placed), std::move(clearance), std::move(pairs),
                                   self_bodies, hulls,
                                   HullDistances(std::move(revolved_shapes), std::move(around)),
                                   routine<Dgemv>(dgemv, "dgemv"));
          },
          nb::keep_alive<1, 20>(), nb::keep_alive<1, 21>(), nb::arg("parents"),
          nb::arg("joint_types"), nb::arg("axes"), nb::arg("joint_placements"),
          nb::arg("object_joints"), nb::arg("object_placements"), nb::arg("meshes"),
          nb::arg("vertices"), nb::arg("plate"), nb::arg("handle"), nb::arg("plate_corners"),
          nb::arg("plate_half_extents"), nb::arg("handle_half_length"),
          nb::arg("handle_radius"), nb::arg("base_radius"), nb::arg("segment_epsilon"),
          nb::arg("bodies"), nb::arg("certified"), nb::arg("self_bodies"), nb::arg("hulls"),
          nb::arg("revolved_shapes"), nb::arg("revolved_pairs"), nb::arg("revolved_others"),
          nb::arg("cylinder"), nb::arg("dgemv"),
          "The robot's model (as TrackingStep takes it) and its collision objects (each "
          "one's joint and placement (O, 12)); the clearances' meshes (object indices and "
          "vertices (V, 3) each), plate and handle objects, plate corners (8, 3), half "
          "extents (3,), the handle's half length and radius, the base sphere's radius and "
          "the segment epsilon [m]; SelfCollision's bodies (K,) object indices, the "
          "certified distance [m], its SelfBodies and HullDistances; the revolved base: the "
          "cylinder and the K bodies' shapes, the base pairs (R,), their other bodies (R,) "
          "and the cylinder's placement (12,); SciPy's dgemv.")
      .def(
          "measure",
          [](FilterCheck& self, const Vector& q) {
            if (q.shape(0) != 6) throw std::invalid_argument("q must have 6 values");
            double *ground, *base, *pairs, *revolved, *placements;
            const std::size_t G = self.ground_objects(), P = self.pairs(),
                              R = self.revolved_pairs(), K = self.bodies();
            Array a = fresh(G, {G}, &ground), b = fresh(2, {2}, &base),
                  c = fresh(P, {P}, &pairs), d = fresh(R, {R}, &revolved),
                  e = fresh(16 * K, {K, 4, 4}, &placements);
            self.measure(q.data(), ground, base, pairs, revolved, placements);
            return nb::make_tuple(a, b, c, d, e);
          },
          nb::arg("q"),
          "(ground (G,), base (2,), pairs (P,), revolved (R,), placements (K, 4, 4)): "
          "SafetyFilter._after's measurements at q (6,).");
}

}  // namespace flyswatter

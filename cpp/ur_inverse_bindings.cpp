// The UR arm's inverse kinematics for Python (ur_inverse.hpp): built once from the DH
// table's lengths, the tolerances and the fixed frames, then called with whole batches.
#include "ur_inverse_bindings.hpp"

#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "ur_inverse.hpp"

namespace nb = nanobind;

namespace flyswatter {
namespace {

using Array = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;

template <typename T>
nb::ndarray<nb::numpy, T> owned(const std::vector<T>& values, std::vector<std::size_t> shape) {
  auto* data = new T[std::max<std::size_t>(values.size(), 1)];
  std::copy(values.begin(), values.end(), data);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<T*>(p); });
  return nb::ndarray<nb::numpy, T>(data, shape.size(), shape.data(), owner);
}

// The array's values if its trailing dimensions are `tail` (the leading ones are the
// batch: their product is returned in `rows`).
const double* rows_of(const Array& array, std::initializer_list<std::size_t> tail,
                      const char* name, std::size_t* rows) {
  const std::size_t extra = tail.size();
  if (array.ndim() < extra) throw std::invalid_argument(std::string(name) + " has too few axes");
  std::size_t k = array.ndim() - extra;
  for (const std::size_t size : tail) {
    if (array.shape(k++) != size) {
      throw std::invalid_argument(std::string(name) + " has the wrong trailing shape");
    }
  }
  *rows = 1;
  for (std::size_t i = 0; i + extra < array.ndim(); ++i) *rows *= array.shape(i);
  return array.data();
}

class UrInverse {
 public:
  UrInverse(UrArm arm, const Array& world_dh0, const Array& dh6_tool0_inverse)
      : arm_(arm) {
    std::size_t one;
    const double* a = rows_of(world_dh0, {4, 4}, "world_dh0", &one);
    const double* b = rows_of(dh6_tool0_inverse, {4, 4}, "dh6_tool0_inverse", &one);
    std::copy(a, a + 16, world_dh0_.begin());
    std::copy(b, b + 16, dh6_tool0_inverse_.begin());
  }

  // (q (n, 8, 6), valid (n, 8)) of the (n, 4, 4) tool0 placements.
  std::tuple<nb::ndarray<nb::numpy, double>, nb::ndarray<nb::numpy, bool>> solve(
      const Array& T) const {
    std::size_t n;
    const double* data = rows_of(T, {4, 4}, "T", &n);
    std::vector<double> q(48 * n);
    auto* valid = new bool[std::max<std::size_t>(8 * n, 1)];
    nb::capsule owner(valid, [](void* p) noexcept { delete[] static_cast<bool*>(p); });
    ur_inverse_kinematics(arm_, world_dh0_.data(), dh6_tool0_inverse_.data(), data, n, q.data(),
                          valid);
    const std::size_t shape[2] = {n, 8};
    return {owned(q, {n, 8, 6}), nb::ndarray<nb::numpy, bool>(valid, 2, shape, owner)};
  }

  auto poses(const Array& tip_tool0, const Array& tips, const Array& normals, const Array& pans,
             const Array& reference, const Array& lower, const Array& upper) const {
    std::size_t one, contacts, normal_rows;
    const double* tool = rows_of(tip_tool0, {4, 4}, "tip_tool0", &one);
    const double* tip = rows_of(tips, {3}, "tips", &contacts);
    const double* normal = rows_of(normals, {3}, "normals", &normal_rows);
    if (normal_rows != contacts) throw std::invalid_argument("one normal per tip");
    if (pans.ndim() != 1) throw std::invalid_argument("pans must be a 1-D array");
    const std::size_t pan_count = pans.shape(0);
    for (const Array* limit : {&reference, &lower, &upper}) {
      if (limit->ndim() != 1 || limit->shape(0) != 6) {
        throw std::invalid_argument("the reference and the limits must be (6,) arrays");
      }
    }
    const HitPoseRows rows =
        hit_poses(arm_, world_dh0_.data(), dh6_tool0_inverse_.data(), tool, tip, normal,
                  contacts, pans.data(), pan_count, reference.data(), lower.data(), upper.data());
    const std::size_t k = rows.pan.size();
    return std::make_tuple(owned(rows.q, {k, 6}), owned(rows.pan, {k}),
                           owned(rows.branch, {k}), owned(rows.rotation, {k, 3, 3}),
                           owned(rows.contact, {k}));
  }

 private:
  UrArm arm_;
  std::array<double, 16> world_dh0_{}, dh6_tool0_inverse_{};
};

}  // namespace

void bind_ur_inverse(nb::module_& m) {
  nb::class_<UrInverse>(m, "UrInverse", "The closed-form inverse kinematics of a UR arm.")
      .def(
          "__init__",
          [](UrInverse* self, double d1, double a2, double a3, double d4, double d5, double d6,
             double acos_tolerance, double wrist_tolerance, const Array& world_dh0,
             const Array& dh6_tool0_inverse) {
            new (self) UrInverse(UrArm{d1, a2, a3, d4, d5, d6, acos_tolerance, wrist_tolerance},
                                 world_dh0, dh6_tool0_inverse);
          },
          nb::arg("d1"), nb::arg("a2"), nb::arg("a3"), nb::arg("d4"), nb::arg("d5"),
          nb::arg("d6"), nb::arg("acos_tolerance"), nb::arg("wrist_tolerance"),
          nb::arg("world_dh0"), nb::arg("dh6_tool0_inverse"),
          "The DH table's lengths [m], the tolerances of ur_inverse, DH frame 0 in the world "
          "and the inverse of tool0 in DH frame 6 (4x4 each).")
      .def("solve", &UrInverse::solve, nb::arg("T"),
           "(q (..., 8, 6), valid (..., 8)) of the tool0 placements T (..., 4, 4), flattened "
           "to (n, ...): the eight branches, wrapped to (-pi, pi], NaN where invalid.")
      .def("hit_poses", &UrInverse::poses, nb::arg("tip_tool0"), nb::arg("tips"),
           nb::arg("normals"), nb::arg("pans"), nb::arg("reference"), nb::arg("lower"),
           nb::arg("upper"),
           "(q (K, 6), pan (K,), branch (K,), R_world_tip (K, 3, 3), contact (K,)): every "
           "valid (contact, pan, branch) hit pose, unwrapped towards the reference.");
}

}  // namespace flyswatter

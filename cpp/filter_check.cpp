#include "filter_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <pinocchio/algorithm/kinematics.hpp>

namespace flyswatter {
namespace {

// The placement's row-major 4x4 homogeneous matrix (pin.SE3.homogeneous).
void homogeneous(const pinocchio::SE3& M, double* out) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out[4 * i + j] = M.rotation()(i, j);
    out[4 * i + 3] = M.translation()[i];
  }
  out[12] = out[13] = out[14] = 0.0;
  out[15] = 1.0;
}

// clearance._origin_box_distance: the origin's distance to the box of `half` about the
// placement, Pinocchio's column-major rotation summed as NumPy's einsum sums it (the first
// and third products, then the second). A NaN stays a NaN.
double origin_box_distance(const pinocchio::SE3& M, const Eigen::Vector3d& half) {
  const Eigen::Matrix3d& R = M.rotation();
  const double d0 = 0.0 - M.translation()[0], d1 = 0.0 - M.translation()[1],
               d2 = 0.0 - M.translation()[2];
  double excess[3];
  for (int i = 0; i < 3; ++i) {
    const double local = (R(0, i) * d0 + R(2, i) * d2) + R(1, i) * d1;
    excess[i] = std::abs(local) - half[i];
  }
  if (std::isnan(excess[0]) || std::isnan(excess[1]) || std::isnan(excess[2])) return NAN;
  const double e0 = std::max(excess[0], 0.0), e1 = std::max(excess[1], 0.0),
               e2 = std::max(excess[2], 0.0);
  const double outside = std::sqrt(e0 * e0 + e1 * e1 + e2 * e2);
  const double largest = std::max(std::max(excess[0], excess[1]), excess[2]);  // Python's max
  return outside + std::min(largest, 0.0);
}

// clearance._origin_segment_distance: the origin's distance to the segment a-b.
double origin_segment_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               double epsilon) {
  const double u0 = b[0] - a[0], u1 = b[1] - a[1], u2 = b[2] - a[2];
  const double p0 = 0.0 - a[0], p1 = 0.0 - a[1], p2 = 0.0 - a[2];
  const double along = (p0 * u0 + p2 * u2) + p1 * u1;
  const double squared = (u0 * u0 + u2 * u2) + u1 * u1;
  double s = along / (epsilon > squared ? epsilon : squared);  // Python's max(squared, eps)
  if (std::isnan(s)) return NAN;
  s = std::min(std::max(s, 0.0), 1.0);
  const double r0 = p0 - s * u0, r1 = p1 - s * u1, r2 = p2 - s * u2;
  return std::sqrt(r0 * r0 + r1 * r1 + r2 * r2);
}

}  // namespace

FilterCheck::FilterCheck(pinocchio::Model model, std::vector<int> object_joints,
                         std::vector<pinocchio::SE3> object_placements,
                         ClearanceNumbers clearance, PairNumbers pairs,
                         const SelfBodies& self_bodies, HullDistances& hulls,
                         HullDistances revolved, Dgemv* dgemv)
    : model_(std::move(model)),
      data_(model_),
      joints_(std::move(object_joints)),
      objects_(std::move(object_placements)),
      clearance_(std::move(clearance)),
      pairs_(std::move(pairs)),
      self_bodies_(self_bodies),
      hulls_(hulls),
      revolved_(std::move(revolved)),
      dgemv_(dgemv) {
  const std::size_t n = objects_.size();
  if (model_.nq != 6) throw std::invalid_argument("the model must have 6 joints");
  if (joints_.size() != n) throw std::invalid_argument("every object needs its joint");
  for (const int joint : joints_) {
    if (joint < 0 || joint >= model_.njoints) {
      throw std::invalid_argument("an object's joint is not one of the model's");
    }
  }
  const auto in_range = [n](std::size_t k) { return k < n; };
  if (!std::all_of(clearance_.meshes.begin(), clearance_.meshes.end(), in_range) ||
      !in_range(clearance_.plate) || !in_range(clearance_.handle) ||
      !std::all_of(pairs_.bodies.begin(), pairs_.bodies.end(), in_range)) {
    throw std::invalid_argument("an object index is out of range");
  }
  if (clearance_.vertices.size() != clearance_.meshes.size()) {
    throw std::invalid_argument("every ground mesh needs its vertices");
  }
  for (const VertexRows& v : clearance_.vertices) {
    if (v.rows() == 0) throw std::invalid_argument("a ground mesh has no vertices");
  }
  if (pairs_.bodies.size() != self_bodies_.objects() ||
      pairs_.bodies.size() != hulls_.objects() || self_bodies_.pairs() != hulls_.pairs()) {
    throw std::invalid_argument("the bodies' bounds and distances must be of the same bodies");
  }
  if (revolved_.objects() != pairs_.bodies.size() + 1 ||
      revolved_.pairs() != pairs_.revolved_pairs.size()) {
    throw std::invalid_argument("the revolved distances need the cylinder, the bodies and "
                                "one pair per base pair");
  }
  for (const std::int64_t p : pairs_.revolved_pairs) {
    if (p < 0 || static_cast<std::size_t>(p) >= hulls_.pairs()) {
      throw std::invalid_argument("a revolved pair is not one of the pairs");
    }
  }
  if (dgemv_ == nullptr) throw std::invalid_argument("the BLAS dgemv must be given");
  placed_.resize(n);
  block_.resize(16 * (pairs_.bodies.size() + 1));
  homogeneous(pairs_.cylinder, block_.data());
}

double FilterCheck::lowest(const VertexRows& vertices, const pinocchio::SE3& placed) {
  // NumPy's (V, 3) @ (3,) is dgemv on the row-major matrix's column-major transpose
  int m = 3, rows = static_cast<int>(vertices.rows()), inc = 1;
  char trans = 'T';
  double one = 1.0, zero = 0.0;
  double row[3] = {placed.rotation()(2, 0), placed.rotation()(2, 1), placed.rotation()(2, 2)};
  heights_.resize(static_cast<std::size_t>(rows));
  dgemv_(&trans, &m, &rows, &one, const_cast<double*>(vertices.data()), &m, row, &inc, &zero,
         heights_.data(), &inc);
  const double z = placed.translation()[2];
  double low = heights_[0] + z;
  for (int v = 1; v < rows; ++v) {
    const double h = heights_[static_cast<std::size_t>(v)] + z;
    low = std::isnan(low) || std::isnan(h) ? NAN : std::min(low, h);  // NumPy's min
  }
  return low;
}

void FilterCheck::measure(const double* q, double* ground, double* base, double* pairs,
                          double* revolved, double* placements) {
  // pin.updateGeometryPlacements: each object at its joint's placement (the world's: its own)
  pinocchio::forwardKinematics(model_, data_, Eigen::Map<const Eigen::Matrix<double, 6, 1>>(q));
  for (std::size_t k = 0; k < objects_.size(); ++k) {
    const int joint = joints_[k];
    placed_[k] = joint > 0 ? data_.oMi[static_cast<std::size_t>(joint)] * objects_[k]
                           : objects_[k];
  }
  // ClearanceMonitor.object_clearances: the meshes', the plate's and the handle's lowest points
  const ClearanceNumbers& c = clearance_;
  const std::size_t meshes = c.meshes.size();
  for (std::size_t m = 0; m < meshes; ++m) ground[m] = lowest(c.vertices[m], placed_[c.meshes[m]]);
  const pinocchio::SE3& plate = placed_[c.plate];
  const pinocchio::SE3& handle = placed_[c.handle];
  ground[meshes] = lowest(c.plate_corners, plate);
  const double tilt = handle.rotation()(2, 2);
  const double flat = 1.0 - tilt * tilt;
  ground[meshes + 1] = handle.translation()[2] - c.handle_half_length * std::abs(tilt) -
                       c.handle_radius * std::sqrt(flat > 0.0 ? flat : 0.0);
  // _swatter_base_clearances: the plate's box and the handle's axis from the origin
  const Eigen::Vector3d axis = handle.rotation().col(2) * c.handle_half_length;
  const double handle_distance = origin_segment_distance(
      handle.translation() - axis, handle.translation() + axis, c.segment_epsilon);
  base[0] = origin_box_distance(plate, c.plate_half_extents) - c.base_radius;
  base[1] = (handle_distance - c.handle_radius) - c.base_radius;
  // the pairs: capsule bounds, and the exact distances of those that come close
  const std::size_t K = pairs_.bodies.size();
  for (std::size_t k = 0; k < K; ++k) homogeneous(placed_[pairs_.bodies[k]], placements + 16 * k);
  self_bodies_.capsule_distances(placements, 1, pairs);
  for (std::int64_t p = 0; p < static_cast<std::int64_t>(hulls_.pairs()); ++p) {
    if (pairs[p] < pairs_.certified) hulls_.pair_distances(placements, &p, 1, pairs + p);
  }
  // RevolvedBase.distances: the base pairs measured exactly, against the cylinder
  std::copy(placements, placements + 16 * K, block_.begin() + 16);
  for (std::size_t j = 0; j < pairs_.revolved_pairs.size(); ++j) {
    revolved[j] = -std::numeric_limits<double>::infinity();
    if (!(pairs[pairs_.revolved_pairs[j]] < pairs_.certified)) continue;
    const auto which = static_cast<std::int64_t>(j);
    revolved_.pair_distances(block_.data(), &which, 1, revolved + j);
  }
}

}  // namespace flyswatter

// Exact distances between the convex hulls of the arm's collision objects, and from points
// to them, on coal's C++ API: the narrow phase of the self-collision and ball checks.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <coal/collision_data.h>
#include <coal/shape/geometric_shapes.h>

#include "kinematics.hpp"

namespace nanobind {
class module_;
}

namespace flyswatter {

// One collision object as coal measures it, built from the numbers of the Python side's
// shape so that both compute with the same hull.
struct HullShape {
  std::shared_ptr<const coal::ShapeBase> geometry;

  // The convex hull of a mesh: its vertices (n, 3) and its triangles (m, 3), row-major.
  static HullShape convex(const double* points, std::size_t n, const std::int64_t* triangles,
                          std::size_t m);
  static HullShape box(const Eigen::Vector3d& half_sides);
  static HullShape cylinder(double radius, double half_length);
};

// The nearest candidate of a branch and bound over (configuration, pair) candidates.
struct NearestPair {
  double distance = 0.0;
  std::ptrdiff_t candidate = -1;  // -1: no candidate nearer than the bound given
  // its nearest points [m, world]
  std::array<Eigen::Vector3d, 2> witnesses{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
};

// The objects' hulls and the pairs checked. Placements are row-major 4x4 homogeneous
// matrices, K per configuration, in the order of the objects.
class HullDistances {
 public:
  HullDistances(std::vector<HullShape> shapes, std::vector<std::array<std::int64_t, 2>> pairs);

  std::size_t objects() const { return shapes_.size(); }
  std::size_t pairs() const { return pairs_.size(); }

  // out[i]: the distance of pair pairs[i] with the objects at placements[i] (m, K, 4, 4).
  void pair_distances(const double* placements, const std::int64_t* pairs, std::size_t m,
                      double* out);

  // distances[i] as pair_distances, and directions[i] (3,): the unit direction from the
  // second body to the first, in the first body's frame (SelfCollision.witness_direction).
  void witness_directions(const double* placements, const std::int64_t* pairs, std::size_t m,
                          double* distances, double* directions);

  // out[i]: the distance from centres[i] (3,) to object objects[i] placed at
  // placements[i] (m, 4, 4); negative inside its hull.
  void point_distances(const double* placements, const std::int64_t* objects,
                       const double* centres, std::size_t m, double* out);

  // Branch and bound over n configurations' placements (n, K, 4, 4): candidates c = row * P
  // + pair in the given order, each with its lower bound bounds[c] (n * P); a candidate's
  // distance is lowered by offsets[row]. The nearest below `below`, stopping at the first
  // candidate whose bound is no nearer than the nearest found.
  NearestPair nearest(const double* placements, std::size_t n, const double* bounds,
                      const std::int64_t* order, std::size_t length, const double* offsets,
                      double below);

  // nearest's smallest distance (below infinity), each candidate first bounded by the
  // separating directions (bodies.separating_bounds; the same objects and pairs) of its
  // pair's last few exact distances, their nearest points' directions: a candidate they
  // prove no nearer than the nearest found, by `margin` more (for the rounding of coal's
  // distances and of the bound), is passed over, as the order's bounds pass over the rest.
  // With the configurations q (n, 6) and each pair's rates (P, 6) (how far its bodies can
  // move one against the other per radian of each joint), a candidate is first bounded by
  // its pair's last bound or exact distance, at another configuration, less how far the
  // joints between have moved its bodies: one that proves it no nearer is passed over
  // before its separating directions are measured.
  double nearest_distance(const SelfBodies& bodies, const double* placements, std::size_t n,
                          const double* bounds, const std::int64_t* order, std::size_t length,
                          const double* offsets, double margin, const double* q = nullptr,
                          const double* rates = nullptr);

 private:
  // coal's distance of pair p with K placements at `placements`; leaves its result in result_.
  double distance(const double* placements, std::int64_t pair);

  std::vector<HullShape> shapes_;
  std::vector<std::array<std::int64_t, 2>> pairs_;
  coal::Sphere point_;  // a point as coal measures it: a sphere of 1 nm
  coal::DistanceRequest request_;
  coal::DistanceResult result_;
};

// The Python bindings of the classes above (cpp/distances_module.cpp).
void bind_distances(nanobind::module_& m);

}  // namespace flyswatter

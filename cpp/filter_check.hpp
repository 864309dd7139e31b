// The safety filter's exact check of one configuration, natively
// (flyswatter.safety.safety_filter.SafetyFilter._after): every ground object's lowest point
// and the swatter's distances to the base sphere (ClearanceMonitor.object_clearances), each
// pair's capsule bound and, where it comes close, its exact hull distance, and the base
// pairs' distances to the revolved base (flyswatter.safety.pair_bounds.RevolvedBase).
//
// What it measures becomes the filter's certificate, which decides the later commands it
// lets through, so every number is the Python code's to the bit: Pinocchio's forward
// kinematics and geometry placements, the heights by the BLAS dgemv NumPy's matmul calls,
// the swatter's base distances in flyswatter.safety.clearance's scalar order, and the
// distances by the core's own SelfBodies and HullDistances (coal) on the same hulls.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/spatial/se3.hpp>

#include "distances.hpp"
#include "kinematics.hpp"
#include "tracking.hpp"

namespace flyswatter {

using VertexRows = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

// The clearances' numbers (flyswatter.safety.clearance_geometry.ClearanceGeometry), with the
// collision objects by their index in the robot's collision model.
struct ClearanceNumbers {
  std::vector<std::size_t> meshes;  // each ground mesh's object
  std::vector<VertexRows> vertices;  // (V, 3) each mesh's, in its object's frame
  std::size_t plate = 0, handle = 0;
  Eigen::Matrix<double, 8, 3, Eigen::RowMajor> plate_corners;
  Eigen::Vector3d plate_half_extents;
  double handle_half_length = 0.0, handle_radius = 0.0, base_radius = 0.0;
  double segment_epsilon = 0.0;  // geometry.SEGMENT_EPSILON: a shorter segment is a point
};

// The pairs' numbers: SelfCollision's objects (by their collision-model index), its pairs'
// bounds and distances, and the revolved base.
struct PairNumbers {
  std::vector<std::size_t> bodies;  // (K,)
  double certified = 0.0;  // [m]: a pair whose capsules come nearer is measured exactly
  // the base pairs: their index in the pairs (R,), and their distances to the cylinder
  // (HullDistances over the cylinder and then the K bodies, its pairs (0, 1 + body) in order)
  std::vector<std::int64_t> revolved_pairs;
  pinocchio::SE3 cylinder = pinocchio::SE3::Identity();
};

class FilterCheck {
 public:
  // The robot's model and its collision objects (each a joint, 0 the world, and its
  // placement there); `self_bodies` and `hulls` are SelfCollision's, kept by the caller.
  FilterCheck(pinocchio::Model model, std::vector<int> object_joints,
              std::vector<pinocchio::SE3> object_placements, ClearanceNumbers clearance,
              PairNumbers pairs, const SelfBodies& self_bodies, HullDistances& hulls,
              HullDistances revolved, Dgemv* dgemv);

  std::size_t ground_objects() const { return clearance_.meshes.size() + 2; }
  std::size_t pairs() const { return hulls_.pairs(); }
  std::size_t revolved_pairs() const { return pairs_.revolved_pairs.size(); }
  std::size_t bodies() const { return pairs_.bodies.size(); }

  // SafetyFilter._after's measurements at q (6,): ground (G,), base (2,), pairs (P,),
  // revolved (R,; -inf where not measured) and the bodies' placements (K, 4, 4) row-major.
  void measure(const double* q, double* ground, double* base, double* pairs, double* revolved,
               double* placements);

 private:
  // heights[v] = (vertices @ R[2])[v] + t[2], the product by BLAS's dgemv as NumPy's
  double lowest(const VertexRows& vertices, const pinocchio::SE3& placed);

  pinocchio::Model model_;
  pinocchio::Data data_;
  std::vector<int> joints_;
  std::vector<pinocchio::SE3> objects_;
  ClearanceNumbers clearance_;
  PairNumbers pairs_;
  const SelfBodies& self_bodies_;
  HullDistances& hulls_;
  HullDistances revolved_;
  Dgemv* dgemv_;
  std::vector<pinocchio::SE3> placed_;  // every object's world placement at the last q
  std::vector<double> heights_, block_;  // scratch: a mesh's heights; cylinder and bodies
};

}  // namespace flyswatter

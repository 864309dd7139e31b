// The ground, base and ball clearances of batches of sampled configurations: the gaps that
// the motion checks' interval proofs start from (flyswatter.safety.clearance_geometry and
// flyswatter.planning.precise.motion_check).
//
// Placements cross as row-major 4x4 homogeneous matrices. The arithmetic follows the
// NumPy expressions it replaces term by term, and NaN propagates through every minimum,
// maximum and clamp as it does through NumPy's, so that a sample NumPy cannot measure is
// not measured here either.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace flyswatter {

// The number of link frames of a batch of link placements (ur_dh.LINK_NAMES: shoulder_link
// ... wrist_3_link, tool0); tool0 is the last.
constexpr std::size_t kLinkCount = 7;
constexpr std::size_t kTool0 = kLinkCount - 1;

using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Placement = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;

// One collision mesh for the ground: its convex hull's vertices and bounding sphere in its
// link frame [m].
struct GroundMesh {
  std::size_t link;  // index into the link placements
  // (3, V): every vertex's x, then every y, then every z, so that the heights of all of
  // them are one pass over three contiguous rows
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> vertices;
  Eigen::Vector3d centre;
  double radius;
  double extent = 0.0;  // the largest |coordinate| of a vertex (set by GroundClearance)
};

// A ball inside a mesh's hull, in its link frame [m]: its bottom bounds the mesh's lowest
// point from above.
struct InnerBall {
  std::size_t link;
  Eigen::Vector3d centre;
  double radius;
};

// The numbers of ClearanceGeometry: the meshes and the swatter's shapes (the plate, a box;
// the handle, a cylinder along its z) on tool0, and the base sphere about the origin.
struct ClearanceShapes {
  std::vector<GroundMesh> meshes;
  std::vector<InnerBall> inner_balls;
  Placement tool0_plate;
  Placement tool0_handle;
  Eigen::Vector3d plate_half_extents;
  double handle_half_length;
  double handle_radius;
  double base_radius;
};

// The ground and base clearances of batches of link placements: ClearanceGeometry's batch
// queries, built once from its numbers.
class GroundClearance {
 public:
  explicit GroundClearance(ClearanceShapes geometry);

  // The columns of ground_heights: the meshes, then the plate and the handle.
  std::size_t columns() const { return geometry_.meshes.size() + 2; }

  // heights (n, columns()): each object's lowest point [m]. A mesh whose bounding sphere's
  // bottom is not below exact_below reports that bottom instead of its lowest vertex.
  // links: (n, kLinkCount, 4, 4).
  void ground_heights(const double* links, std::size_t n, double exact_below,
                      double* heights) const;

  // out (n, 2): the plate's and the handle's distance to the base sphere [m].
  void base_clearances(const double* links, std::size_t n, double* out) const;

  // out (n,): the lowest inner-ball bottom or plate corner, an upper bound on the ground
  // clearance [m].
  void ground_upper_bound(const double* links, std::size_t n, double* out) const;

 private:
  ClearanceShapes geometry_;
};

// The clearance of a ball to every collision object of SelfCollision: to the object's
// bounding capsule, except the plate's, which is exact (the box).
class BallClearance {
 public:
  // capsules: (K, 2, 3) segment ends in each object's frame, radii (K,) [m]; plate: the
  // column of the plate; ball_radius [m].
  BallClearance(Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> capsules,
                Eigen::VectorXd radii, std::size_t plate, Eigen::Vector3d plate_half_extents,
                double ball_radius);

  std::size_t objects() const { return static_cast<std::size_t>(radii_.size()); }

  // gaps (n, K) [m] of balls (n, 3) against placements (n, K, 4, 4).
  void gaps(const double* balls, const double* placements, std::size_t n, double* gaps) const;

 private:
  Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> capsules_;
  Eigen::VectorXd radii_;
  std::size_t plate_;
  Eigen::Vector3d plate_half_extents_;
  double ball_radius_;
};

}  // namespace flyswatter

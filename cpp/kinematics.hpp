// The closed-form kinematics of a UR arm over batches of configurations, and the broad
// phase of its self-collision check: the bodies' placements, their bounding capsules'
// distances and the separating-direction bounds of their hulls.
//
// Plain loops on row-major arrays, in the order of the numpy code they replace (the
// reference the tests compare with); no Pinocchio here.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace nanobind {
class module_;
}

namespace flyswatter {

// A homogeneous transform, row by row.
using Transform = std::array<double, 16>;

// The UR DH chain, T_{i-1,i} = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i), from DH frame 0 placed
// in the world, and the URDF link frames, each a DH frame times a constant offset.
class DHChain {
 public:
  static constexpr int kJoints = 6;
  static constexpr int kFrames = kJoints + 1;  // DH frames 0 (base) .. 6 (flange)
  static constexpr int kLinks = 7;             // shoulder_link .. wrist_3_link, tool0

  // The twists by their exact cosines and sines (multiples of pi/2: 0 or +-1).
  DHChain(const std::array<double, kJoints>& a, const std::array<double, kJoints>& d,
          const std::array<double, kJoints>& cos_alpha,
          const std::array<double, kJoints>& sin_alpha, const Transform& world_dh0,
          const std::array<Transform, kLinks>& dh_link,
          const std::array<int, kLinks>& link_dh_index);

  // (n, 7, 4, 4) the DH frames 0..6 in the world of the (n, 6) configurations q.
  void frames(const double* q, std::size_t n, double* out) const;

  // (n, 7, 4, 4) the link frames in the world, of the (n, 6) configurations q.
  void links(const double* q, std::size_t n, double* out) const;

  // (n, 7, 4, 4) the link frames in the world, of the (n, 7, 4, 4) DH frames.
  void links_of_frames(const double* frames, std::size_t n, double* out) const;

  // (n, 6) [v; w] = J(q) qd of the (n, 6) configurations q and joint speeds qd: v the
  // velocity of the point `point` (3,) fixed in tool0, w the tool's angular velocity, both
  // in world axes (the geometric Jacobian's product, without forming it).
  void point_velocities(const double* q, const double* qd, std::size_t n, const double* point,
                        double* out) const;

 private:
  // The 7 DH frames of one configuration.
  void frames_of(const double* q, double* out) const;

  std::array<double, kJoints> a_, d_, cos_alpha_, sin_alpha_;
  Transform world_dh0_;
  std::array<Transform, kLinks> dh_link_;
  std::array<int, kLinks> link_dh_index_;
};

// The arm's collision objects, each fixed to a link frame (or the base, the world), with a
// capsule around each (a segment and a radius in the object's frame) and its hull's
// vertices, and the pairs of objects checked against each other.
class SelfBodies {
 public:
  static constexpr int kBase = -1;  // an object on the base: its link frame is the world

  // link: (K,) each object's link frame (index into the chain's links, or kBase);
  // link_object: (K,) each object in its link frame; capsules: (K,) the segments' ends
  // (a, b) in the object's frame; radii: (K,); pairs: (P,) indices of two objects;
  // vertices: (K,) each hull's vertices (V_k, 3), row by row, none empty.
  SelfBodies(DHChain chain, std::vector<int> link, std::vector<Transform> link_object,
             std::vector<std::array<double, 6>> capsules, std::vector<double> radii,
             std::vector<std::array<std::int64_t, 2>> pairs,
             std::vector<std::vector<double>> vertices);

  std::size_t objects() const { return link_.size(); }
  std::size_t pairs() const { return pairs_.size(); }

  // (n, K, 4, 4) the objects' world placements, of the (n, 7, 4, 4) link frames.
  void placements(const double* links, std::size_t n, double* out) const;

  // The link frames (n, 7, 4, 4) and the objects' placements (n, K, 4, 4) of the (n, 6)
  // configurations q.
  void placements_of_q(const double* q, std::size_t n, double* links, double* out) const;

  // (n, P) each pair's capsule-to-capsule distance, of the (n, K, 4, 4) placements: a
  // lower bound on the distance between the objects.
  void capsule_distances(const double* placements, std::size_t n, double* out) const;

  // (n, J) lower bounds on the distances of the pairs `which` (J,) from unit directions
  // (n, J, 3), each in the frame of its pair's first object: min_{x in a} u.x -
  // max_{y in b} u.y over the hulls' vertices.
  void separating_bounds(const double* placements, std::size_t n, const std::int64_t* which,
                         std::size_t count, const double* directions, double* out) const;

 private:
  DHChain chain_;
  std::vector<int> link_;
  std::vector<Transform> link_object_;
  std::vector<std::array<double, 6>> capsules_;
  std::vector<double> radii_;
  std::vector<std::array<std::int64_t, 2>> pairs_;
  std::vector<std::vector<double>> vertices_;  // each hull's x, then y, then z coordinates
};

// The distance between the segments p1-q1 and p2-q2 [m]: Ericson's clamped closest points
// (Real-Time Collision Detection, 5.1.9), a segment shorter than 1e-6 m being a point.
double segment_segment_distance(const double* p1, const double* q1, const double* p2,
                                const double* q2);

// The representatives of a sequence of n configurations whose consecutive steps can move
// any two bodies by at most steps[m - 1] (m = 1 .. n - 1) against one another: the first,
// and after it each configuration the steps since the last representative, summed, take
// beyond `spread`. Appends each representative's index to `indices` and the sum of the
// steps it stands for (0 for one that stands for itself only) to `spreads`. A NaN step
// starts a new representative.
void representatives(const double* steps, std::size_t count, double spread,
                     std::vector<std::int64_t>& indices, std::vector<double>& spreads);

// The bindings of DHChain and SelfBodies, called from the module's definition.
void bind_kinematics(nanobind::module_& m);

}  // namespace flyswatter

// The interval proofs of a planned motion's clearances (conservative advancement), run
// whole in the compiled core: flyswatter.planning.precise.motion_check's checks of the
// ground, the base, the arm against itself and the waiting and flying ball.
//
// A clearance g(t), measured at samples of the motion, cannot fall below
// min(g0, g1, (g0 + g1 - r h) / 2) between two samples h apart, r bounding its rate there;
// an interval whose bound is below the margin is split at its middle, sampled there (the
// timeline and the placements computed here) and looked at again, until every interval is
// proven, a sample breaks the margin, or an interval shorter than kMinInterval is still not
// proven. The refinement is the one of the Python reference (tests/reference/), step by
// step: the same samples in the same order, so that the same failure time is reported.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "clearance.hpp"
#include "distances.hpp"
#include "kinematics.hpp"
#include "trajectories.hpp"

namespace flyswatter {

constexpr double kMinInterval = 1e-6;  // [s]: an interval this short still unproven fails

// The rates of a proof are sums of six products, which NumPy's matrix product may add in
// another order than the loop here; each is raised by this factor (far more than the
// rounding of such a sum, 6 ulp), so that no interval the reference cannot prove is proven
// here.
constexpr double kRateSlack = 1.0 + 1e-14;

using RateRows = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

// A planned motion as a proof samples it: the compiled timeline, and its pieces' spans and
// bounds on |qdd| (row-major (pieces, 6)), with the end of its motion [s].
struct ProofTimeline {
  std::shared_ptr<const Timeline> timeline;
  std::vector<double> starts, ends, bounds;
  double end = 0.0;
};

// The samples a proof grows: times, joint speeds |qd| (n, 6), link frames (n, 7, 4, 4)
// and the collision objects' placements (n, K, 4, 4). The first samples' frames and
// placements are read where the caller holds them, for the length of the proof (they are
// most of its numbers, and copying them cost as much as a short proof); those of the
// samples it adds are held here. A proof looks at the first samples together and at each
// batch of added samples together, so no run of rows it reads is split between the two.
struct ProofSamples {
  std::vector<double> t, speed;
  const double* first_links = nullptr;       // (first, 7, 4, 4)
  const double* first_placements = nullptr;  // (first, K, 4, 4)
  std::size_t first = 0, objects = 0;
  std::vector<double> added_links, added_placements;  // the samples after the first

  std::size_t size() const { return t.size(); }
  // The link frames and the placements from sample `row` on.
  const double* links(std::size_t row) const;
  const double* placements(std::size_t row) const;
};

// The ballistic flight of the ball after contact: from `fly` at `contact` [s] with
// `launch` [m/s], vertical gravity [m/s^2], until `landing` [s].
struct BallPath {
  Eigen::Vector3d fly, launch;
  double gravity = 0.0, contact = 0.0, landing = 0.0;
};

// A proof's verdict: the failure time [s] (none: proven), and the smallest clearance at
// the first samples (NaN if one cannot be measured, +inf without samples).
struct ProofResult {
  std::optional<double> failure;
  double minimum;
};

// The clearances of MotionCheck, proven over a motion's samples: built once per checker
// from the numbers of its compiled kernels.
class MotionProof {
 public:
  // ground_rates (G, 6), base_rates (2, 6), self_rates (P, 6), reach (K, 6): each
  // clearance column's speed per joint speed [m/rad]; exact_below: ground_heights' height
  // [m] below which meshes are measured vertex by vertex; plate: the plate's object;
  // anchor_stride: samples between the anchors of the self clearance's directions.
  MotionProof(SelfBodies bodies, HullDistances hulls, GroundClearance ground,
              BallClearance balls, RateRows ground_rates, RateRows base_rates,
              RateRows self_rates, RateRows reach, double exact_below, double ball_radius,
              std::size_t plate, std::size_t anchor_stride);

  std::size_t objects() const { return bodies_.objects(); }
  std::size_t pairs() const { return bodies_.pairs(); }
  std::size_t ground_columns() const { return ground_.columns(); }

  // Each proves the columns `columns` (indices into the clearance's columns) of one
  // clearance from the samples, margin in [m].

  // Every object's lowest point (GroundClearance::ground_heights).
  ProofResult ground(const ProofTimeline& timeline, ProofSamples samples,
                     const std::vector<std::size_t>& columns, double margin);
  // The plate's and the handle's distance to the base sphere.
  ProofResult base(const ProofTimeline& timeline, ProofSamples samples,
                   const std::vector<std::size_t>& columns, double margin);
  // Every pair's distance: capsules, sharpened by separating directions anchored every
  // anchor_stride samples for the pairs whose capsules come within the margin, and coal's
  // exact distances where those cannot prove an interval.
  ProofResult self_distance(const ProofTimeline& timeline, ProofSamples samples,
                            const std::vector<std::size_t>& columns, double margin);
  // The ball waiting at `fly` against every object (BallClearance, exact where needed).
  ProofResult waiting_ball(const ProofTimeline& timeline, ProofSamples samples,
                           const std::vector<std::size_t>& columns, double margin,
                           const Eigen::Vector3d& fly);
  // The flying ball against every object, from contact to landing (far from it otherwise).
  ProofResult flying_ball(const ProofTimeline& timeline, ProofSamples samples,
                          const std::vector<std::size_t>& columns, double margin,
                          const BallPath& flight);

  // The ball's position at a time after contact (ballistics.position_at).
  static Eigen::Vector3d ball_position(const BallPath& flight, double elapsed);

  // The timeline at m times [s]: the joint speeds |qd| (m, 6), the link frames (m, 7, 4, 4)
  // and the objects' placements (m, K, 4, 4), into the row-major arrays given.
  void place(const ProofTimeline& timeline, const double* times, std::size_t m, double* speed,
             double* links, double* placements) const;

  class Clearance;

 private:
  // The refinement loop, on one clearance's columns.
  ProofResult prove(const ProofTimeline& timeline, Clearance& clearance, ProofSamples samples,
                    double margin);
  // Appends the timeline's samples at `times`.
  void sample(const ProofTimeline& timeline, const std::vector<double>& times,
              ProofSamples& into) const;

  SelfBodies bodies_;
  HullDistances hulls_;
  GroundClearance ground_;
  BallClearance balls_;
  RateRows ground_rates_, base_rates_, self_rates_, reach_;
  double exact_below_, ball_radius_;
  std::size_t plate_, anchor_stride_;

  class Ground;
  class Base;
  class SelfDistance;
  class WaitingBall;
  class FlyingBall;
};

}  // namespace flyswatter

namespace nanobind {
class module_;
}

namespace flyswatter {

// The Python class of the proofs (proof_bindings.cpp).
void bind_proof(nanobind::module_& m);

}  // namespace flyswatter

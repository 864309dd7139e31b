// The checks of a planned motion, in the order MotionCheck runs them, in one call: the
// waiting ball, the joint limits (the caller's), the ground and the base, the torques, the
// arm against itself, the plate clear of the flying ball just after contact and the flying
// ball. flyswatter.planning.precise.motion_check says what each proves; this runs them on
// the compiled proofs (MotionProof, CommandTorques, SeparationProof) exactly as the Python
// form of the check did (tests/reference/motion_check.py): the same samples, taken run by
// run as the checks reach them, the same proofs with the same margins, the same verdict.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "command_torques.hpp"
#include "proof.hpp"
#include "separation.hpp"
#include "trajectories.hpp"

namespace flyswatter {

// One piece of a moving fly's path before contact: a ball path over [contact, landing] of
// `path` (its span), and the bound [m] on the fly's distance from it there, by which every
// margin against it is widened.
struct IncomingPiece {
  BallPath path;
  double bound = 0.0;
};

// What one check is given beside its timeline; times in [s] from the motion's start,
// margins and tolerances in [m].
struct CheckInput {
  std::vector<double> times;  // the first samples of every proof, sorted, none below zero
  double contact = 0.0;       // the end of the approach: the contact
  double end = 0.0;           // the end of the motion (at rest after it)
  double final_start = 0.0;   // the final approach's start
  double plate_until = 0.0;   // the plate may not touch the waiting ball until then
  double separated = 0.0;     // the plate's gap to the flying ball proven from then on
  double landing = 0.0;       // the ball lands
  std::optional<double> repeats_from;  // the self clearance is proven only before
  // the waiting ball: at `fly`, or (a moving fly's) on its way in along `incoming`'s pieces
  Eigen::Vector3d fly = Eigen::Vector3d::Zero();
  std::vector<IncomingPiece> incoming;
  double waiting_margin = 0.0, tolerance = 0.0;  // the waiting ball's and the touch's
  double ground_margin = 0.0, base_margin = 0.0, self_margin = 0.0, flying_margin = 0.0;
  BallPath flight;  // the ball after contact
  // the torques' commands (CommandTorques::peak): the control period [s], the periods, the
  // one that holds the contact, the hit velocity (6,) and the limit of the ratio
  double period = 0.0;
  std::size_t periods = 0, contact_period = 0;
  std::vector<double> qd_hit;
  double torque_limit = 0.0;
  // the motion after contact (the brake, the return), for the separation proof
  std::vector<std::shared_ptr<const Trajectory>> after;
};

// A check's verdict: the failure's name in CheckFailure (empty: every check passed; GROUND
// for either of the ground's), the time the ground's proof fails at, and the values
// measured so far (NaN where a check was not reached).
struct CheckOutcome {
  std::string failure;
  std::optional<double> at;
  double min_ground, min_base, min_self, torque_ratio;
};

class MotionChecks {
 public:
  // The proofs and the separation proof are the caller's and must outlive this; the
  // torques' check is built here from the inverse dynamics.
  MotionChecks(MotionProof& proof, const InverseDynamics& dynamics, SeparationProof& separation,
               std::size_t plate);

  // The checks of one motion. `limits` is called once the waiting ball's checks pass: the
  // joint limits' failure name, or empty if they hold.
  CheckOutcome check(const ProofTimeline& timeline, const CheckInput& input,
                     const std::function<std::string()>& limits);

 private:
  MotionProof& proof_;
  CommandTorques torques_;
  SeparationProof& separation_;
  std::size_t plate_;
  std::vector<std::size_t> plate_column_, others_, ground_columns_, base_columns_, pairs_;
};

}  // namespace flyswatter

namespace nanobind {
class module_;
}

namespace flyswatter {

// The Python class of the checks (motion_check_bindings.cpp), bound after MotionProof,
// InverseDynamics and SeparationProof, which its constructor takes.
void bind_motion_check(nanobind::module_& m);

}  // namespace flyswatter

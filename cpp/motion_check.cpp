#include "motion_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace flyswatter {

namespace {

constexpr std::size_t kDofs = 6;
constexpr std::size_t kMatrix = 16;                       // a 4x4 placement
constexpr std::size_t kLinkStride = kLinkCount * kMatrix;  // one sample's link frames
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// NumPy's order of sorted floats: NaN after every number.
bool numpy_less(double a, double b) { return a < b || (std::isnan(b) && !std::isnan(a)); }

// A motion's samples at sorted times, taken run by run as the checks need them (each
// sample is of its own instant: a check that fails on its first run samples no more). A
// check's span of times (t <= bound, t >= bound) is a run of consecutive samples.
class SampleRuns {
 public:
  SampleRuns(const MotionProof& proof, const ProofTimeline& timeline,
             const std::vector<double>& times)
      : proof_(proof), timeline_(timeline), times_(times), objects_(proof.objects()) {
    // room for every sample at once: the views of earlier runs stay where they are
    speed_.reserve(times.size() * kDofs);
    links_.reserve(times.size() * kLinkStride);
    placements_.reserve(times.size() * objects_ * kMatrix);
  }

  // How many samples are at t <= bound (numpy.searchsorted, side "right").
  std::size_t upto(double bound) const {
    return static_cast<std::size_t>(
        std::upper_bound(times_.begin(), times_.end(), bound, numpy_less) - times_.begin());
  }

  // The index of the first sample at t >= bound (numpy.searchsorted, side "left").
  std::size_t since(double bound) const {
    return static_cast<std::size_t>(
        std::lower_bound(times_.begin(), times_.end(), bound, numpy_less) - times_.begin());
  }

  // Samples the times up to `stop` (excluded) not yet taken; the run's end, at most all.
  std::size_t take(std::size_t stop) {
    stop = std::min(stop, times_.size());
    if (stop > taken_) {
      const std::size_t m = stop - taken_, stride = objects_ * kMatrix;
      speed_.resize(stop * kDofs);
      links_.resize(stop * kLinkStride);
      placements_.resize(stop * stride);
      proof_.place(timeline_, times_.data() + taken_, m, speed_.data() + taken_ * kDofs,
                   links_.data() + taken_ * kLinkStride, placements_.data() + taken_ * stride);
      taken_ = stop;
    }
    return stop;
  }

  // The taken samples `start` to `stop` (excluded; none if start >= stop), as a proof
  // starts from them: their frames and placements read where they are held here.
  ProofSamples view(std::size_t start, std::size_t stop) const {
    ProofSamples samples;
    samples.objects = objects_;
    if (start >= stop) return samples;
    samples.t.assign(times_.begin() + start, times_.begin() + stop);
    samples.speed.assign(speed_.begin() + start * kDofs, speed_.begin() + stop * kDofs);
    samples.first_links = links_.data() + start * kLinkStride;
    samples.first_placements = placements_.data() + start * objects_ * kMatrix;
    samples.first = stop - start;
    return samples;
  }

 private:
  const MotionProof& proof_;
  const ProofTimeline& timeline_;
  const std::vector<double>& times_;
  std::size_t objects_, taken_ = 0;
  std::vector<double> speed_, links_, placements_;
};

}  // namespace

MotionChecks::MotionChecks(MotionProof& proof, const InverseDynamics& dynamics,
                           SeparationProof& separation, std::size_t plate)
    : proof_(proof), torques_(dynamics), separation_(separation), plate_(plate) {
  if (plate >= proof.objects()) throw std::invalid_argument("plate must be an object in [0, K)");
  if (dynamics.nv() != static_cast<int>(kDofs) || separation.nv() != static_cast<int>(kDofs)) {
    throw std::invalid_argument("the dynamics and the separation proof must have 6 joints");
  }
  plate_column_ = {plate};
  for (std::size_t k = 0; k < proof.objects(); ++k) {
    if (k != plate) others_.push_back(k);
  }
  for (std::size_t c = 0; c < proof.ground_columns(); ++c) ground_columns_.push_back(c);
  base_columns_ = {0, 1};
  for (std::size_t p = 0; p < proof.pairs(); ++p) pairs_.push_back(p);
}

CheckOutcome MotionChecks::check(const ProofTimeline& timeline, const CheckInput& input,
                                 const std::function<std::string()>& limits) {
  CheckOutcome out{"", std::nullopt, kNaN, kNaN, kNaN, kNaN};
  SampleRuns runs(proof_, timeline, input.times);
  // 1. the waiting ball: every body by its margin until the final approach, then the plate
  // until shortly before contact, the rest until contact (a moving fly's: on its way in)
  const auto touches = [&](std::size_t start, std::size_t stop, double margin,
                           const std::vector<std::size_t>& columns) {
    if (input.incoming.empty()) {
      return proof_.waiting_ball(timeline, runs.view(start, stop), columns, margin, input.fly)
          .failure.has_value();
    }
    // each piece proves the samples of its span, its margin widened by its bound: the
    // spans' ends are among the samples, so every interval is within one piece's span (the
    // whole run would give the same verdict: the ball is far from the arm outside a span)
    for (const IncomingPiece& piece : input.incoming) {
      const std::size_t from = std::max(start, runs.since(piece.path.contact));
      const std::size_t to = std::min(stop, runs.upto(piece.path.landing));
      if (from < to && proof_.flying_ball(timeline, runs.view(from, to), columns,
                                          margin + piece.bound, piece.path)
                           .failure.has_value()) {
        return true;
      }
    }
    return false;
  };
  const std::size_t before = runs.take(runs.upto(input.final_start));
  // Python's max(tolerance, margin): the margin unless it is not above the tolerance
  const double wide =
      input.waiting_margin > input.tolerance ? input.waiting_margin : input.tolerance;
  const std::pair<const char*, const std::vector<std::size_t>*> bodies[2] = {
      {"PLATE", &plate_column_}, {"ARM", &others_}};
  const double ends[2] = {input.plate_until, input.contact};
  for (int b = 0; b < 2; ++b) {
    const auto& [body, columns] = bodies[b];
    if (touches(0, before, wide, *columns)) {
      const bool touched = touches(0, before, input.tolerance, *columns);
      out.failure = std::string(body) + (touched ? "_EARLY" : "_NEAR");
      return out;
    }
    const std::size_t start = runs.since(input.final_start);
    const std::size_t stop = runs.take(runs.upto(ends[b]));
    if (touches(start, stop, input.tolerance, *columns)) {
      out.failure = std::string(body) + "_EARLY";
      return out;
    }
  }
  // 2. the joint limits, the caller's
  out.failure = limits();
  if (!out.failure.empty()) return out;
  // 3. the ground and the base
  const std::size_t arm = runs.take(runs.upto(input.end));
  const ProofResult ground =
      proof_.ground(timeline, runs.view(0, arm), ground_columns_, input.ground_margin);
  out.min_ground = ground.minimum;
  if (ground.failure) {
    out.failure = "GROUND";
    out.at = ground.failure;
    return out;
  }
  const ProofResult base =
      proof_.base(timeline, runs.view(0, arm), base_columns_, input.base_margin);
  out.min_base = base.minimum;
  if (base.failure) {
    out.failure = "BASE";
    return out;
  }
  // 4. the torques of the commands the simulator executes
  const CommandStates states = command_states(*timeline.timeline, input.period, input.periods,
                                              input.contact_period, input.qd_hit.data());
  out.torque_ratio = torques_
                         .peak(states.q.data(), states.qd.data(), states.qdd.data(),
                               input.periods, input.torque_limit)
                         .ratio;
  if (!(out.torque_ratio <= input.torque_limit)) {  // NaN too
    out.failure = "TORQUE";
    return out;
  }
  // 5. the arm against itself, up to the first sample past repeats_from
  std::size_t own = arm;
  if (input.repeats_from) own = std::min(runs.upto(*input.repeats_from) + 1, arm);
  const ProofResult self =
      proof_.self_distance(timeline, runs.view(0, own), pairs_, input.self_margin);
  out.min_self = self.minimum;
  if (self.failure) {
    out.failure = "SELF";
    return out;
  }
  // 6. the flying ball: the plate just after contact to second order, then by its margin;
  // the handle and the links from contact
  const BallPath& flight = input.flight;
  const double until = input.landing < input.separated ? input.landing : input.separated;
  if (separation_.prove(input.after, input.contact, until,
                        Flight{flight.fly, flight.launch, flight.gravity})) {
    out.failure = "CATCHES_UP";
    return out;
  }
  const std::size_t later = runs.since(input.separated);
  const std::size_t landed = runs.take(runs.upto(input.landing));
  if (proof_.flying_ball(timeline, runs.view(later, landed), plate_column_, input.flying_margin,
                         flight)
          .failure) {
    out.failure = "CATCHES_UP";
    return out;
  }
  if (proof_.flying_ball(timeline, runs.view(runs.since(input.contact), landed), others_,
                         input.flying_margin, flight)
          .failure) {
    out.failure = "FLIGHT_CROSSES_ARM";
  }
  return out;
}

}  // namespace flyswatter

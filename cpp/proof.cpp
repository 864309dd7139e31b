#include "proof.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace flyswatter {

namespace {

constexpr std::size_t kDofs = 6;
constexpr std::size_t kMatrix = 16;                       // a 4x4 placement
constexpr std::size_t kLinkStride = kLinkCount * kMatrix;  // one sample's link frames
constexpr double kFar = 1e3;  // [m]: the flying ball's clearance where it is not flying
constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// NumPy's minimum and maximum: NaN if either argument is NaN.
double nan_min(double a, double b) { return (a < b || std::isnan(a)) ? a : b; }
double nan_max(double a, double b) { return (a > b || std::isnan(a)) ? a : b; }

// NumPy's argmin: the first smallest value's index, or the first NaN's.
template <typename Value>
std::size_t argmin(std::size_t n, Value value) {
  std::size_t best = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double v = value(i);
    if (std::isnan(v)) return i;
    if (v < value(best)) best = i;
  }
  return best;
}

// The nearest anchor time to t (the first of equally near ones).
std::size_t nearest_anchor(const std::vector<double>& anchors, double t) {
  return argmin(anchors.size(), [&](std::size_t a) { return std::abs(t - anchors[a]); });
}

}  // namespace

const double* ProofSamples::links(std::size_t row) const {
  return row < first ? first_links + row * kLinkStride
                     : added_links.data() + (row - first) * kLinkStride;
}

const double* ProofSamples::placements(std::size_t row) const {
  const std::size_t stride = objects * kMatrix;
  return row < first ? first_placements + row * stride
                     : added_placements.data() + (row - first) * stride;
}

// One clearance's columns as a proof sees them: their gaps at samples, their rates, which
// of them are bounds that exact values can sharpen, and a moving obstacle's speed.
class MotionProof::Clearance {
 public:
  Clearance(const RateRows& rates, std::vector<std::size_t> columns)
      : columns_(std::move(columns)), rates_(static_cast<Eigen::Index>(columns_.size()), 6) {
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      if (columns_[c] >= static_cast<std::size_t>(rates.rows())) {
        throw std::invalid_argument("column " + std::to_string(columns_[c]) +
                                    " is out of range: the clearance has " +
                                    std::to_string(rates.rows()) + " columns");
      }
      rates_.row(static_cast<Eigen::Index>(c)) = rates.row(static_cast<Eigen::Index>(columns_[c]));
    }
    total_ = static_cast<std::size_t>(rates.rows());
  }
  virtual ~Clearance() = default;

  std::size_t width() const { return columns_.size(); }
  std::size_t column(std::size_t c) const { return columns_[c]; }
  const double* rates(std::size_t c) const { return rates_.data() + kDofs * c; }

  // Appends the gaps of the proven columns at the samples from `from` on to g, row by row.
  void gaps(const ProofSamples& samples, std::size_t from, std::vector<double>& g) {
    const std::size_t count = samples.size() - from;
    std::vector<double> all(count * total_);
    every_gap(samples, from, count, all.data());
    for (std::size_t i = 0; i < count; ++i) {
      for (const std::size_t column : columns_) g.push_back(all[i * total_ + column]);
    }
  }

  // Every column's gaps (count, total) at the samples from `from` on.
  virtual void every_gap(const ProofSamples& samples, std::size_t from, std::size_t count,
                         double* out) = 0;
  // Is this column's gap a bound that `exact` sharpens?
  virtual bool loose(std::size_t /*column*/) const { return false; }
  // The exact clearance of the column at sample `row`.
  virtual double exact(const ProofSamples& /*samples*/, std::size_t /*row*/,
                       std::size_t /*column*/) {
    throw std::logic_error("a clearance without exact values has no bounds to sharpen");
  }
  // Does the obstacle move (ball_speed then bounds its speed)?
  virtual bool moves() const { return false; }
  virtual double ball_speed(double /*t0*/, double /*t1*/) const { return 0.0; }

 private:
  std::vector<std::size_t> columns_;
  RateRows rates_;
  std::size_t total_;
};

class MotionProof::Ground final : public MotionProof::Clearance {
 public:
  Ground(const MotionProof& proof, std::vector<std::size_t> columns)
      : Clearance(proof.ground_rates_, std::move(columns)), proof_(proof) {}

  void every_gap(const ProofSamples& samples, std::size_t from, std::size_t count,
                 double* out) override {
    proof_.ground_.ground_heights(samples.links(from), count, proof_.exact_below_, out);
  }

 private:
  const MotionProof& proof_;
};

class MotionProof::Base final : public MotionProof::Clearance {
 public:
  Base(const MotionProof& proof, std::vector<std::size_t> columns)
      : Clearance(proof.base_rates_, std::move(columns)), proof_(proof) {}

  void every_gap(const ProofSamples& samples, std::size_t from, std::size_t count,
                 double* out) override {
    proof_.ground_.base_clearances(samples.links(from), count, out);
  }

 private:
  const MotionProof& proof_;
};

// Capsule distances, raised by the bodies' extents along the direction between their
// nearest points at the nearest anchor sample, for the pairs whose capsules come within
// the margin at the first samples; coal's exact distances sharpen every column.
class MotionProof::SelfDistance final : public MotionProof::Clearance {
 public:
  SelfDistance(MotionProof& proof, std::vector<std::size_t> columns, const ProofSamples& first,
               double margin)
      : Clearance(proof.self_rates_, std::move(columns)), proof_(proof) {
    const std::size_t n = first.size(), pairs = proof.pairs();
    // kept for the first samples' gaps, which the proof asks for next
    std::vector<double>& capsules = first_capsules_;
    capsules.resize(n * pairs);
    proof.bodies_.capsule_distances(first.placements(0), n, capsules.data());
    for (std::size_t p = 0; p < pairs; ++p) {
      for (std::size_t i = 0; i < n; ++i) {
        if (capsules[i * pairs + p] < margin) {
          close_.push_back(static_cast<std::int64_t>(p));
          break;
        }
      }
    }
    std::vector<std::size_t> rows;
    for (std::size_t i = 0; i < n; i += proof.anchor_stride_) {
      rows.push_back(i);
      anchors_.push_back(first.t[i]);
    }
    // an anchor's direction serves the samples nearer to it than to any other: computed
    // only where one of them has the pair's capsules within the margin (elsewhere the
    // capsules bound the pair already, and no direction is needed)
    const std::size_t close = close_.size();
    needed_.assign(rows.size() * close, 0);
    for (std::size_t i = 0; i < n && close; ++i) {
      const std::size_t a = nearest_anchor(anchors_, first.t[i]);
      for (std::size_t j = 0; j < close; ++j) {
        if (capsules[i * pairs + static_cast<std::size_t>(close_[j])] < margin) {
          needed_[a * close + j] = 1;
        }
      }
    }
    // only the pairs proven need their directions and bounds
    std::vector<char> asked(pairs, 0);
    for (std::size_t c = 0; c < width(); ++c) asked[column(c)] = 1;
    for (const std::int64_t pair : close_) proven_.push_back(asked[static_cast<std::size_t>(pair)]);
    directions_.assign(rows.size() * close * 3, 0.0);
    anchor_distances_.assign(rows.size() * close, kNaN);
    close_of_.assign(pairs, close);
    for (std::size_t j = 0; j < close; ++j) close_of_[static_cast<std::size_t>(close_[j])] = j;
    first_ = n;
    for (std::size_t a = 0; a < rows.size(); ++a) {
      for (std::size_t j = 0; j < close; ++j) {
        if (!needed_[a * close + j] || !proven_[j]) continue;
        // coal's distance there, the exact gap of that sample, is kept for sharpening
        proof.hulls_.witness_directions(first.placements(rows[a]), &close_[j], 1,
                                        &anchor_distances_[a * close + j],
                                        &directions_[3 * (a * close + j)]);
      }
    }
  }

  void every_gap(const ProofSamples& samples, std::size_t from, std::size_t count,
                 double* out) override {
    const std::size_t pairs = proof_.pairs(), close = close_.size();
    const std::size_t stride = proof_.objects() * kMatrix;
    const double* placed = samples.placements(from);
    if (from == 0 && count * pairs == first_capsules_.size()) {
      // the first samples: their capsules were measured to find the close pairs
      std::copy(first_capsules_.begin(), first_capsules_.end(), out);
      first_capsules_.clear();
    } else {
      proof_.bodies_.capsule_distances(placed, count, out);
    }
    // the bounds of a sample: of the proven close pairs whose anchor has a direction (the
    // others keep their capsules; computing them too would raise no gap)
    std::vector<std::int64_t> which;
    std::vector<double> directions, bounds;
    std::vector<std::size_t> cells;
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t a = nearest_anchor(anchors_, samples.t[from + i]);
      which.clear();
      directions.clear();
      cells.clear();
      for (std::size_t j = 0; j < close; ++j) {
        if (!needed_[a * close + j] || !proven_[j]) continue;
        which.push_back(close_[j]);
        directions.insert(directions.end(), &directions_[3 * (a * close + j)],
                          &directions_[3 * (a * close + j)] + 3);
        cells.push_back(i * pairs + static_cast<std::size_t>(close_[j]));
      }
      if (which.empty()) continue;
      bounds.resize(which.size());
      proof_.bodies_.separating_bounds(placed + i * stride, 1, which.data(), which.size(),
                                       directions.data(), bounds.data());
      for (std::size_t m = 0; m < which.size(); ++m) {
        double& gap = out[cells[m]];
        gap = nan_max(gap, bounds[m]);
      }
    }
  }

  bool loose(std::size_t /*column*/) const override { return true; }

  // Coal's distance; at an anchor whose direction was computed (the column is proven), the
  // one computed with it.
  double exact(const ProofSamples& samples, std::size_t row, std::size_t column) override {
    const std::size_t stride = proof_.anchor_stride_, j = close_of_[column];
    if (row < first_ && row % stride == 0 && j < close_.size()) {
      const std::size_t a = row / stride;
      if (needed_[a * close_.size() + j]) return anchor_distances_[a * close_.size() + j];
    }
    const auto pair = static_cast<std::int64_t>(column);
    double distance;
    proof_.hulls_.pair_distances(samples.placements(row), &pair, 1, &distance);
    return distance;
  }

 private:
  MotionProof& proof_;
  std::vector<std::int64_t> close_;  // the pairs with directions
  std::vector<double> anchors_;      // the anchors' times [s]
  std::vector<char> needed_;         // (anchors, close): a direction there
  std::vector<double> directions_;   // (anchors, close, 3), in each pair's first body
  std::vector<char> proven_;         // (close,): whether the proof asks for the pair
  std::vector<double> anchor_distances_;  // (anchors, close): coal's, where a direction is
  std::vector<std::size_t> close_of_;     // (pairs,): each pair's index in close_, or its size
  std::size_t first_ = 0;                 // the first samples, whose every stride-th is an anchor
  std::vector<double> first_capsules_;  // (first samples, pairs) until their gaps are taken
};

// A ball against every object: its capsule (the plate's box exactly), sharpened by the
// exact hull distance for every object but the plate.
class BallGaps : public MotionProof::Clearance {
 public:
  BallGaps(const RateRows& reach, std::vector<std::size_t> columns, const BallClearance& balls,
           HullDistances& hulls, std::size_t plate, double ball_radius)
      : Clearance(reach, std::move(columns)),
        balls_(balls),
        hulls_(hulls),
        plate_(plate),
        ball_radius_(ball_radius) {}

  bool loose(std::size_t column) const override { return column != plate_; }

 protected:
  // The gaps (count, K) of the balls (count, 3) to the objects placed from sample `from` on.
  void ball_gaps(const ProofSamples& samples, std::size_t from, std::size_t count,
                 const double* balls, double* out) const {
    balls_.gaps(balls, samples.placements(from), count, out);
  }

  // The exact clearance of object `column` at sample `row` to a ball at `centre`.
  double exact_gap(const ProofSamples& samples, std::size_t row, std::size_t column,
                   const Eigen::Vector3d& centre) {
    const auto object = static_cast<std::int64_t>(column);
    const double* placed = samples.placements(row) + column * kMatrix;
    double distance;
    hulls_.point_distances(placed, &object, centre.data(), 1, &distance);
    return distance - ball_radius_;
  }

 private:
  const BallClearance& balls_;
  HullDistances& hulls_;
  std::size_t plate_;
  double ball_radius_;
};

class MotionProof::WaitingBall final : public BallGaps {
 public:
  WaitingBall(MotionProof& proof, std::vector<std::size_t> columns, const Eigen::Vector3d& fly)
      : BallGaps(proof.reach_, std::move(columns), proof.balls_, proof.hulls_, proof.plate_,
                 proof.ball_radius_),
        fly_(fly) {}

  void every_gap(const ProofSamples& samples, std::size_t from, std::size_t count,
                 double* out) override {
    std::vector<double> balls(3 * count);
    for (std::size_t i = 0; i < count; ++i) std::copy_n(fly_.data(), 3, &balls[3 * i]);
    ball_gaps(samples, from, count, balls.data(), out);
  }

  double exact(const ProofSamples& samples, std::size_t row, std::size_t column) override {
    return exact_gap(samples, row, column, fly_);
  }

 private:
  Eigen::Vector3d fly_;
};

class MotionProof::FlyingBall final : public BallGaps {
 public:
  FlyingBall(MotionProof& proof, std::vector<std::size_t> columns, const BallPath& flight)
      : BallGaps(proof.reach_, std::move(columns), proof.balls_, proof.hulls_, proof.plate_,
                 proof.ball_radius_),
        flight_(flight),
        objects_(proof.objects()) {}

  void every_gap(const ProofSamples& samples, std::size_t from, std::size_t count,
                 double* out) override {
    std::vector<double> balls(3 * count);
    for (std::size_t i = 0; i < count; ++i) {
      const double elapsed = nan_max(samples.t[from + i] - flight_.contact, 0.0);
      const Eigen::Vector3d ball = ball_position(flight_, elapsed);
      std::copy_n(ball.data(), 3, &balls[3 * i]);
    }
    ball_gaps(samples, from, count, balls.data(), out);
    for (std::size_t i = 0; i < count; ++i) {
      if (!flying(samples.t[from + i])) std::fill_n(out + i * objects_, objects_, kFar);
    }
  }

  double exact(const ProofSamples& samples, std::size_t row, std::size_t column) override {
    const double t = samples.t[row];
    if (!flying(t)) return kFar;
    return exact_gap(samples, row, column, ball_position(flight_, t - flight_.contact));
  }

  bool moves() const override { return true; }

  // The larger of the ball's speeds at the interval's ends (the speed is monotonic between).
  double ball_speed(double t0, double t1) const override {
    return nan_max(speed(nan_max(t0 - flight_.contact, 0.0)),
                   speed(nan_max(t1 - flight_.contact, 0.0)));
  }

 private:
  // Between contact and landing (a NaN time counts as flying: it is measured, as NaN).
  bool flying(double t) const { return !(t < flight_.contact || t > flight_.landing); }

  // |velocity| after `elapsed` [s] (ballistics.velocity_at).
  double speed(double elapsed) const {
    const double g[3] = {0.0, 0.0, flight_.gravity};
    double square = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double v = flight_.launch[i] + g[i] * elapsed;
      square += v * v;
    }
    return std::sqrt(square);
  }

  BallPath flight_;
  std::size_t objects_;
};

MotionProof::MotionProof(SelfBodies bodies, HullDistances hulls, GroundClearance ground,
                         BallClearance balls, RateRows ground_rates, RateRows base_rates,
                         RateRows self_rates, RateRows reach, double exact_below,
                         double ball_radius, std::size_t plate, std::size_t anchor_stride)
    : bodies_(std::move(bodies)),
      hulls_(std::move(hulls)),
      ground_(std::move(ground)),
      balls_(std::move(balls)),
      ground_rates_(std::move(ground_rates)),
      base_rates_(std::move(base_rates)),
      self_rates_(std::move(self_rates)),
      reach_(std::move(reach)),
      exact_below_(exact_below),
      ball_radius_(ball_radius),
      plate_(plate),
      anchor_stride_(anchor_stride) {
  const std::size_t k = bodies_.objects(), p = bodies_.pairs();
  if (hulls_.objects() != k || balls_.objects() != k || hulls_.pairs() != p) {
    throw std::invalid_argument("the bodies, hulls and ball clearance must have one set of "
                                "objects and pairs");
  }
  if (static_cast<std::size_t>(ground_rates_.rows()) != ground_.columns() ||
      base_rates_.rows() != 2 || static_cast<std::size_t>(self_rates_.rows()) != p ||
      static_cast<std::size_t>(reach_.rows()) != k) {
    throw std::invalid_argument("the rates must be (ground columns, 6), (2, 6), (P, 6) and "
                                "(K, 6)");
  }
  if (plate_ >= k) throw std::invalid_argument("plate must be an object in [0, K)");
  if (anchor_stride_ == 0) throw std::invalid_argument("anchor_stride must be positive");
}

Eigen::Vector3d MotionProof::ball_position(const BallPath& flight, double elapsed) {
  const double g[3] = {0.0, 0.0, flight.gravity};
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    p[i] = flight.fly[i] + flight.launch[i] * elapsed + 0.5 * g[i] * (elapsed * elapsed);
  }
  return p;
}

ProofResult MotionProof::ground(const ProofTimeline& timeline, ProofSamples samples,
                                const std::vector<std::size_t>& columns, double margin) {
  Ground clearance(*this, columns);
  return prove(timeline, clearance, std::move(samples), margin);
}

ProofResult MotionProof::base(const ProofTimeline& timeline, ProofSamples samples,
                              const std::vector<std::size_t>& columns, double margin) {
  Base clearance(*this, columns);
  return prove(timeline, clearance, std::move(samples), margin);
}

ProofResult MotionProof::self_distance(const ProofTimeline& timeline, ProofSamples samples,
                                       const std::vector<std::size_t>& columns, double margin) {
  SelfDistance clearance(*this, columns, samples, margin);
  return prove(timeline, clearance, std::move(samples), margin);
}

ProofResult MotionProof::waiting_ball(const ProofTimeline& timeline, ProofSamples samples,
                                      const std::vector<std::size_t>& columns, double margin,
                                      const Eigen::Vector3d& fly) {
  WaitingBall clearance(*this, columns, fly);
  return prove(timeline, clearance, std::move(samples), margin);
}

ProofResult MotionProof::flying_ball(const ProofTimeline& timeline, ProofSamples samples,
                                     const std::vector<std::size_t>& columns, double margin,
                                     const BallPath& flight) {
  FlyingBall clearance(*this, columns, flight);
  return prove(timeline, clearance, std::move(samples), margin);
}

void MotionProof::place(const ProofTimeline& timeline, const double* times, std::size_t m,
                        double* speed, double* links, double* placements) const {
  std::vector<double> q(m * kDofs), qd(m * kDofs);
  timeline.timeline->state(times, m, q.data(), qd.data());
  for (std::size_t i = 0; i < m * kDofs; ++i) speed[i] = std::abs(qd[i]);
  bodies_.placements_of_q(q.data(), m, links, placements);
}

void MotionProof::sample(const ProofTimeline& timeline, const std::vector<double>& times,
                         ProofSamples& into) const {
  const std::size_t n = into.size(), m = times.size(), stride = objects() * kMatrix;
  into.t.insert(into.t.end(), times.begin(), times.end());
  into.speed.resize(n * kDofs + m * kDofs);
  const std::size_t added = n - into.first;
  into.added_links.resize((added + m) * kLinkStride);
  into.added_placements.resize((added + m) * stride);
  place(timeline, times.data(), m, into.speed.data() + n * kDofs,
        into.added_links.data() + added * kLinkStride,
        into.added_placements.data() + added * stride);
}

ProofResult MotionProof::prove(const ProofTimeline& timeline, Clearance& clearance,
                               ProofSamples samples, double margin) {
  const std::size_t width = clearance.width();
  std::vector<double> g;
  clearance.gaps(samples, 0, g);
  ProofResult result{std::nullopt, kInfinity};
  for (std::size_t i = 0; i < g.size(); ++i) {
    result.minimum = i ? nan_min(result.minimum, g[i]) : g[i];
  }
  const std::size_t first_samples = samples.size();
  if (first_samples == 0) return result;
  // which gaps are exact: those of the columns that are not bounds, and the sharpened ones
  std::vector<char> loose(width), exact;
  for (std::size_t c = 0; c < width; ++c) loose[c] = clearance.loose(clearance.column(c));
  const auto extend_exact = [&](std::size_t rows) {
    for (std::size_t i = 0; i < rows; ++i) {
      for (std::size_t c = 0; c < width; ++c) exact.push_back(!loose[c]);
    }
  };
  extend_exact(first_samples);
  // replaces the gaps marked in `which` (samples, columns) by exact values
  const auto tighten = [&](const std::vector<char>& which) {
    for (std::size_t cell = 0; cell < which.size(); ++cell) {
      if (!which[cell]) continue;
      g[cell] = clearance.exact(samples, cell / width, clearance.column(cell % width));
      exact[cell] = 1;
    }
  };
  // intervals as pairs of sample indices into the growing samples
  std::vector<std::size_t> first(first_samples - 1), second(first_samples - 1);
  std::iota(first.begin(), first.end(), 0);
  std::iota(second.begin(), second.end(), 1);
  std::vector<char> sharpen, risky;
  std::vector<double> t0, t1, bounds;
  const std::size_t pieces = timeline.starts.size();
  while (true) {
    // a sample below the margin (NaN, a clearance that cannot be measured, too) fails
    // unless its bound can be sharpened
    const std::size_t n = samples.size();
    sharpen.assign(n * width, 0);
    bool below = false, inexact = false;
    std::size_t bad = 0;
    for (std::size_t cell = 0; cell < n * width; ++cell) {
      if (g[cell] >= margin) continue;
      if (!below) bad = cell / width;
      below = true;
      if (!exact[cell]) sharpen[cell] = inexact = true;
    }
    if (below) {
      if (!inexact) {
        result.failure = samples.t[bad];
        return result;
      }
      tighten(sharpen);
      continue;
    }
    if (first.empty()) return result;
    const std::size_t m = first.size();
    t0.resize(m);
    t1.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      t0[k] = samples.t[first[k]];
      t1[k] = samples.t[second[k]];
    }
    bounds.resize(m * kDofs);
    interval_bounds(t0.data(), t1.data(), m, timeline.starts.data(), timeline.ends.data(),
                    timeline.bounds.data(), pieces, kDofs, bounds.data());
    risky.assign(m * width, 0);
    bool unbounded = false;
    double earliest = kNaN;
    std::vector<std::size_t> rows;
    for (std::size_t k = 0; k < m; ++k) {
      const double h = t1[k] - t0[k];
      const bool moving = t0[k] < timeline.end;
      const double* v0 = &samples.speed[kDofs * first[k]];
      const double* v1 = &samples.speed[kDofs * second[k]];
      std::array<double, kDofs> speed;
      for (std::size_t i = 0; i < kDofs; ++i) {
        speed[i] = 0.5 * (v0[i] + v1[i]);
        speed[i] = speed[i] + (moving ? 0.5 * bounds[k * kDofs + i] * h : 0.0);
      }
      const double ball = clearance.moves() ? clearance.ball_speed(t0[k], t1[k]) : 0.0;
      bool any = false, nan = false;
      for (std::size_t c = 0; c < width; ++c) {
        const double* r = clearance.rates(c);
        double rate = 0.0;
        for (std::size_t i = 0; i < kDofs; ++i) rate += speed[i] * r[i];
        rate *= kRateSlack;
        if (clearance.moves()) rate = rate + ball;
        const double g0 = g[first[k] * width + c], g1 = g[second[k] * width + c];
        const double lower = nan_min(nan_min(g0, g1), 0.5 * (g0 + g1 - rate * h));
        if (std::isnan(lower)) {
          nan = true;  // no rate to bound it by: splitting cannot help
        } else if (lower < margin) {
          risky[k * width + c] = any = true;
        }
      }
      if (nan) {
        earliest = unbounded ? nan_min(earliest, t0[k]) : t0[k];
        unbounded = true;
      }
      if (any) rows.push_back(k);
    }
    if (unbounded) {
      result.failure = earliest;
      return result;
    }
    if (rows.empty()) return result;
    // only the risky intervals are looked at again
    std::vector<std::size_t> kept_first, kept_second;
    std::vector<char> kept_risky;
    for (const std::size_t k : rows) {
      kept_first.push_back(first[k]);
      kept_second.push_back(second[k]);
      kept_risky.insert(kept_risky.end(), &risky[k * width], &risky[k * width] + width);
    }
    first.swap(kept_first);
    second.swap(kept_second);
    // an inexact end of a risky column first becomes exact, then the interval is looked at
    // again
    bool sharpened = false;
    for (std::size_t k = 0; k < first.size(); ++k) {
      for (std::size_t c = 0; c < width; ++c) {
        if (!kept_risky[k * width + c]) continue;
        for (const std::size_t end : {first[k], second[k]}) {
          if (!exact[end * width + c]) sharpen[end * width + c] = sharpened = true;
        }
      }
    }
    if (sharpened) {
      tighten(sharpen);
      continue;
    }
    const std::size_t risky_count = first.size();
    const auto length = [&](std::size_t k) { return samples.t[second[k]] - samples.t[first[k]]; };
    bool short_interval = false;
    for (std::size_t k = 0; k < risky_count; ++k) short_interval |= length(k) < kMinInterval;
    if (short_interval) {
      result.failure = samples.t[first[argmin(risky_count, length)]];
      return result;
    }
    std::vector<double> middles(risky_count);
    for (std::size_t k = 0; k < risky_count; ++k) {
      middles[k] = 0.5 * (samples.t[first[k]] + samples.t[second[k]]);
    }
    sample(timeline, middles, samples);
    clearance.gaps(samples, n, g);
    extend_exact(risky_count);
    // each interval's halves: every left half, then every right half
    std::vector<std::size_t> next_first(first), next_second(risky_count);
    for (std::size_t k = 0; k < risky_count; ++k) {
      next_first.push_back(n + k);
      next_second[k] = n + k;
    }
    next_second.insert(next_second.end(), second.begin(), second.end());
    first.swap(next_first);
    second.swap(next_second);
  }
}

}  // namespace flyswatter

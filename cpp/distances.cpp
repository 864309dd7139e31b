#include "distances.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <coal/distance.h>
#include <coal/shape/convex.h>

namespace flyswatter {
namespace {

using Placement = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>;

coal::Transform3s transform(const double* placement) {
  const Placement M(placement);
  return coal::Transform3s(Eigen::Matrix3d(M.topLeftCorner<3, 3>()),
                           Eigen::Vector3d(M.topRightCorner<3, 1>()));
}

// The size of one configuration's placements: K row-major 4x4 matrices.
constexpr std::size_t kPlacement = 16;

}  // namespace

HullShape HullShape::convex(const double* points, std::size_t n, const std::int64_t* triangles,
                            std::size_t m) {
  if (n < 4 || m < 4) {
    throw std::invalid_argument("a convex hull needs at least 4 points and 4 triangles");
  }
  auto vertices = std::make_shared<std::vector<coal::Vec3s>>(n);
  for (std::size_t i = 0; i < n; ++i) {
    (*vertices)[i] = coal::Vec3s(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
  }
  auto faces = std::make_shared<std::vector<coal::Triangle>>(m);
  for (std::size_t j = 0; j < m; ++j) {
    const std::int64_t* t = triangles + 3 * j;
    for (int c = 0; c < 3; ++c) {
      if (t[c] < 0 || static_cast<std::size_t>(t[c]) >= n) {
        throw std::invalid_argument("a triangle's vertex index is out of range");
      }
    }
    (*faces)[j].set(static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]),
                    static_cast<std::size_t>(t[2]));
  }
  // the constructor derives the neighbours of each vertex from the triangles (ordered, as
  // the Qhull hull's are) and the support warm starts: the hull coal built on the Python side
  return {std::make_shared<coal::Convex<coal::Triangle>>(
      vertices, static_cast<unsigned int>(n), faces, static_cast<unsigned int>(m))};
}

HullShape HullShape::box(const Eigen::Vector3d& half_sides) {
  auto box = std::make_shared<coal::Box>();
  box->halfSide = half_sides;  // assigned: no rounding through the full sides
  return {box};
}

HullShape HullShape::cylinder(double radius, double half_length) {
  auto cylinder = std::make_shared<coal::Cylinder>();
  cylinder->radius = radius;
  cylinder->halfLength = half_length;
  return {cylinder};
}

HullDistances::HullDistances(std::vector<HullShape> shapes,
                             std::vector<std::array<std::int64_t, 2>> pairs)
    : shapes_(std::move(shapes)), pairs_(std::move(pairs)), point_(1e-9) {
  for (const HullShape& shape : shapes_) {
    if (!shape.geometry) throw std::invalid_argument("a shape is empty");
  }
  const auto k = static_cast<std::int64_t>(shapes_.size());
  for (const auto& pair : pairs_) {
    if (pair[0] < 0 || pair[0] >= k || pair[1] < 0 || pair[1] >= k) {
      throw std::invalid_argument("a pair's object index is out of range");
    }
  }
}

double HullDistances::distance(const double* placements, std::int64_t pair) {
  if (pair < 0 || static_cast<std::size_t>(pair) >= pairs_.size()) {
    throw std::invalid_argument("pair index " + std::to_string(pair) + " is out of range");
  }
  const auto [a, b] = pairs_[static_cast<std::size_t>(pair)];
  result_.clear();
  return coal::distance(shapes_[static_cast<std::size_t>(a)].geometry.get(),
                        transform(placements + kPlacement * static_cast<std::size_t>(a)),
                        shapes_[static_cast<std::size_t>(b)].geometry.get(),
                        transform(placements + kPlacement * static_cast<std::size_t>(b)),
                        request_, result_);
}

void HullDistances::pair_distances(const double* placements, const std::int64_t* pairs,
                                   std::size_t m, double* out) {
  const std::size_t stride = kPlacement * shapes_.size();
  for (std::size_t i = 0; i < m; ++i) out[i] = distance(placements + i * stride, pairs[i]);
}

void HullDistances::witness_directions(const double* placements, const std::int64_t* pairs,
                                       std::size_t m, double* distances, double* directions) {
  const std::size_t stride = kPlacement * shapes_.size();
  for (std::size_t i = 0; i < m; ++i) {
    const double* placed = placements + i * stride;
    const double d = distance(placed, pairs[i]);
    const auto [a, b] = pairs_[static_cast<std::size_t>(pairs[i])];
    const Placement M_a(placed + kPlacement * static_cast<std::size_t>(a));
    const Placement M_b(placed + kPlacement * static_cast<std::size_t>(b));
    Eigen::Vector3d gap = result_.nearest_points[0] - result_.nearest_points[1];
    double norm = gap.norm();
    if (norm < 1e-9) {  // no nearest points to go by: from the second origin to the first
      gap = M_a.topRightCorner<3, 1>() - M_b.topRightCorner<3, 1>();
      norm = std::max(gap.norm(), 1e-12);
    } else if (d < 0.0) {  // penetration: the nearest points are swapped
      gap = -gap;
    }
    distances[i] = d;
    Eigen::Map<Eigen::Vector3d>(directions + 3 * i) =
        M_a.topLeftCorner<3, 3>().transpose() * (gap / norm);
  }
}

void HullDistances::point_distances(const double* placements, const std::int64_t* objects,
                                    const double* centres, std::size_t m, double* out) {
  const auto k = static_cast<std::int64_t>(shapes_.size());
  for (std::size_t i = 0; i < m; ++i) {
    if (objects[i] < 0 || objects[i] >= k) {
      throw std::invalid_argument("object index " + std::to_string(objects[i]) +
                                  " is out of range");
    }
    const coal::Transform3s at(Eigen::Vector3d(centres[3 * i], centres[3 * i + 1],
                                               centres[3 * i + 2]));
    result_.clear();
    out[i] = coal::distance(shapes_[static_cast<std::size_t>(objects[i])].geometry.get(),
                            transform(placements + kPlacement * i), &point_, at, request_,
                            result_);
  }
}

NearestPair HullDistances::nearest(const double* placements, std::size_t n, const double* bounds,
                                   const std::int64_t* order, std::size_t length,
                                   const double* offsets, double below) {
  const std::size_t candidates = n * pairs_.size();
  const std::size_t stride = kPlacement * shapes_.size();
  const auto pairs = static_cast<std::int64_t>(pairs_.size());
  NearestPair best;
  best.distance = below;
  for (std::size_t i = 0; i < length; ++i) {
    const std::int64_t c = order[i];
    if (c < 0 || static_cast<std::size_t>(c) >= candidates) {
      throw std::invalid_argument("candidate " + std::to_string(c) + " is out of range");
    }
    if (bounds[c] >= best.distance) break;  // no later candidate can be nearer
    const auto row = static_cast<std::size_t>(c / pairs);
    const double d = distance(placements + row * stride, c % pairs) - offsets[row];
    if (d < best.distance) {
      best.distance = d;
      best.candidate = c;
      best.witnesses = result_.nearest_points;
    }
  }
  return best;
}

double HullDistances::nearest_distance(const SelfBodies& bodies, const double* placements,
                                       std::size_t n, const double* bounds,
                                       const std::int64_t* order, std::size_t length,
                                       const double* offsets, double margin, const double* q,
                                       const double* rates) {
  constexpr std::size_t kDirections = 3;  // the directions kept per pair
  // the rates' products rounded up: a bound lowered by a little more than the motion allows
  constexpr double kMotionRounding = 1.0 + 1e-12;
  if (bodies.objects() != shapes_.size() || bodies.pairs() != pairs_.size()) {
    throw std::invalid_argument("the bodies' bounds must be of these objects and pairs");
  }
  const std::size_t candidates = n * pairs_.size();
  const std::size_t stride = kPlacement * shapes_.size();
  const auto pairs = static_cast<std::int64_t>(pairs_.size());
  // each pair's last directions (in its first body's frame), a ring of kDirections
  std::vector<std::array<double, 3 * kDirections>> directions(pairs_.size());
  std::vector<std::size_t> kept(pairs_.size(), 0), next(pairs_.size(), 0);
  // each pair's last lower bound on its distance (a separating bound or an exact distance,
  // its row's offset not taken off) and the row it holds at; none yet: NaN
  std::vector<double> held(pairs_.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<std::size_t> held_row(pairs_.size(), 0);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < length; ++i) {
    const std::int64_t c = order[i];
    if (c < 0 || static_cast<std::size_t>(c) >= candidates) {
      throw std::invalid_argument("candidate " + std::to_string(c) + " is out of range");
    }
    if (bounds[c] >= best) break;  // no later candidate can be nearer
    const auto row = static_cast<std::size_t>(c / pairs);
    const std::int64_t pair = c % pairs;
    const auto p = static_cast<std::size_t>(pair);
    if (q != nullptr && !std::isnan(held[p])) {
      // the pair's bodies have moved one against the other by no more than `moved` since
      // its last bound held (a NaN configuration proves nothing)
      double moved = 0.0;
      for (std::size_t i = 0; i < 6; ++i) {
        moved += rates[6 * p + i] * std::abs(q[6 * row + i] - q[6 * held_row[p] + i]);
      }
      if (held[p] - kMotionRounding * moved - offsets[row] - margin >= best) continue;
    }
    const double* placed = placements + row * stride;
    bool proven = false;  // no nearer than the nearest found, by one of the directions
    for (std::size_t j = 0; j < kept[p] && !proven; ++j) {  // the latest direction first
      const std::size_t slot = (next[p] + kDirections - 1 - j) % kDirections;
      double separated = 0.0;
      bodies.separating_bounds(placed, 1, &pair, 1, directions[p].data() + 3 * slot, &separated);
      proven = separated - offsets[row] - margin >= best;
      if (proven) {
        held[p] = separated;
        held_row[p] = row;
      }
    }
    if (proven) continue;
    double distance = 0.0, direction[3];
    witness_directions(placed, &pair, 1, &distance, direction);
    best = std::min(best, distance - offsets[row]);
    held[p] = distance;
    held_row[p] = row;
    const double norm = std::sqrt(direction[0] * direction[0] + direction[1] * direction[1] +
                                  direction[2] * direction[2]);
    if (std::abs(norm - 1.0) < 1e-9) {  // a unit direction (not the coincident origins')
      std::copy(direction, direction + 3, directions[p].begin() + 3 * next[p]);
      next[p] = (next[p] + 1) % kDirections;
      kept[p] = std::min(kept[p] + 1, kDirections);
    }
  }
  return best;
}

}  // namespace flyswatter

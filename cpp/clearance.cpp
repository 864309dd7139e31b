#include "clearance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace flyswatter {

namespace {

constexpr double kEpsilon = 1e-12;  // [m^2]: a segment shorter than this is a point
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// a height whose terms' magnitudes add up to less than this cannot overflow, rounding
// included
constexpr double kLargest = std::numeric_limits<double>::max() / 4;

// NumPy's minimum and maximum: NaN if either argument is NaN.
double nan_min(double a, double b) { return (a < b || std::isnan(a)) ? a : b; }
double nan_max(double a, double b) { return (a > b || std::isnan(a)) ? a : b; }
double clip(double x, double low, double high) { return nan_min(nan_max(x, low), high); }

double dot(const double* x, const double* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; }

// Row `row` of the product of two row-major 4x4 matrices.
void product_row(const double* a, const Placement& b, int row, double* out) {
  const double* r = a + 4 * row;
  for (int j = 0; j < 4; ++j) {
    out[j] = r[0] * b(0, j) + r[1] * b(1, j) + r[2] * b(2, j) + r[3] * b(3, j);
  }
}

// The product of two row-major 4x4 matrices, row-major.
void product(const double* a, const Placement& b, double* out) {
  for (int i = 0; i < 4; ++i) product_row(a, b, i, out + 4 * i);
}

// The height of a point p (3,) given in a placement's frame: row 2 of the placement.
double height(const double* T, const double* p) {
  return T[8] * p[0] + T[9] * p[1] + T[10] * p[2] + T[11];
}

// The distance from p to the segment a-b [m] (geometry.point_segment_distance).
double point_segment_distance(const double* p, const double* a, const double* b) {
  const double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double pa[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  const double s = clip(dot(pa, ab) / nan_max(dot(ab, ab), kEpsilon), 0.0, 1.0);
  const double d[3] = {pa[0] - s * ab[0], pa[1] - s * ab[1], pa[2] - s * ab[2]};
  return std::sqrt(dot(d, d));
}

// The signed distance from p to the box of half sizes h placed by T (row-major 4x4) [m],
// negative inside (geometry.point_box_distance).
double point_box_distance(const double* p, const double* T, const Eigen::Vector3d& h) {
  const double d[3] = {p[0] - T[3], p[1] - T[7], p[2] - T[11]};
  double outside = 0.0;
  double deepest = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double local = T[i] * d[0] + T[4 + i] * d[1] + T[8 + i] * d[2];  // R^T d
    const double excess = std::abs(local) - h[i];
    const double beyond = nan_max(excess, 0.0);
    outside += beyond * beyond;
    deepest = i == 0 ? excess : nan_max(deepest, excess);
  }
  return std::sqrt(outside) + nan_min(deepest, 0.0);
}

// The lowest vertex of a mesh placed by T [m]. Where no height can be NaN or overflow (a
// finite row 2 of T, not too large for the mesh's extent) the minimum runs on four
// independent accumulators without NaN tests; otherwise NaN propagates as through NumPy's
// min. Both compute each height as height() does, so both give the same minimum.
double lowest_vertex(const double* T, const GroundMesh& mesh) {
  const Eigen::Index count = mesh.vertices.cols();
  const double* x = mesh.vertices.data();
  const double* y = x + count;
  const double* z = y + count;
  const double reach =
      (std::abs(T[8]) + std::abs(T[9]) + std::abs(T[10])) * mesh.extent + std::abs(T[11]);
  if (!(reach < kLargest)) {  // NaN, infinite or huge
    double lowest = kInfinity;
    for (Eigen::Index v = 0; v < count; ++v) {
      lowest = nan_min(lowest, T[8] * x[v] + T[9] * y[v] + T[10] * z[v] + T[11]);
    }
    return lowest;
  }
  double lowest[4] = {kInfinity, kInfinity, kInfinity, kInfinity};
  Eigen::Index v = 0;
  for (; v + 4 <= count; v += 4) {
    for (int j = 0; j < 4; ++j) {
      const double h = T[8] * x[v + j] + T[9] * y[v + j] + T[10] * z[v + j] + T[11];
      lowest[j] = h < lowest[j] ? h : lowest[j];
    }
  }
  for (; v < count; ++v) {
    const double h = T[8] * x[v] + T[9] * y[v] + T[10] * z[v] + T[11];
    lowest[0] = h < lowest[0] ? h : lowest[0];
  }
  return std::min(std::min(lowest[0], lowest[1]), std::min(lowest[2], lowest[3]));
}

// The lowest of the plate's corners, from row 2 of its placement [m].
double lowest_corner(const double* plate_row, const Eigen::Vector3d& h) {
  double lowest = kInfinity;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      for (double sz : {-1.0, 1.0}) {
        const double z = plate_row[0] * (sx * h[0]) + plate_row[1] * (sy * h[1]) +
                         plate_row[2] * (sz * h[2]);
        lowest = nan_min(lowest, z);
      }
    }
  }
  return lowest + plate_row[3];
}

}  // namespace

GroundClearance::GroundClearance(ClearanceShapes geometry) : geometry_(std::move(geometry)) {
  for (GroundMesh& mesh : geometry_.meshes) {
    mesh.extent = 0.0;
    for (Eigen::Index k = 0; k < mesh.vertices.size(); ++k) {
      mesh.extent = nan_max(mesh.extent, std::abs(mesh.vertices.data()[k]));
    }
  }
}

void GroundClearance::ground_heights(const double* links, std::size_t n, double exact_below,
                                     double* heights) const {
  const std::size_t columns = this->columns();
  for (std::size_t i = 0; i < n; ++i) {
    const double* frames = links + i * kLinkCount * 16;
    double* row = heights + i * columns;
    std::size_t c = 0;
    for (const GroundMesh& mesh : geometry_.meshes) {
      const double* T = frames + mesh.link * 16;
      double z = height(T, mesh.centre.data()) - mesh.radius;
      if (z < exact_below) z = lowest_vertex(T, mesh);  // the sphere reaches below
      row[c++] = z;
    }
    const double* tool0 = frames + kTool0 * 16;
    double plate[4];
    product_row(tool0, geometry_.tool0_plate, 2, plate);
    row[c++] = lowest_corner(plate, geometry_.plate_half_extents);
    // the handle's cylinder: its lowest rim point, from its axis's vertical component
    double handle[4];
    product_row(tool0, geometry_.tool0_handle, 2, handle);
    const double vertical = handle[2];
    row[c] = handle[3] - geometry_.handle_half_length * std::abs(vertical) -
             geometry_.handle_radius * std::sqrt(nan_max(1.0 - vertical * vertical, 0.0));
  }
}

void GroundClearance::base_clearances(const double* links, std::size_t n, double* out) const {
  const double origin[3] = {0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < n; ++i) {
    const double* tool0 = links + (i * kLinkCount + kTool0) * 16;
    double plate[16];
    double handle[16];
    product(tool0, geometry_.tool0_plate, plate);
    product(tool0, geometry_.tool0_handle, handle);
    double a[3];
    double b[3];
    for (int j = 0; j < 3; ++j) {
      const double axis = handle[4 * j + 2] * geometry_.handle_half_length;
      a[j] = handle[4 * j + 3] - axis;
      b[j] = handle[4 * j + 3] + axis;
    }
    out[2 * i] =
        point_box_distance(origin, plate, geometry_.plate_half_extents) - geometry_.base_radius;
    out[2 * i + 1] = (point_segment_distance(origin, a, b) - geometry_.handle_radius) -
                     geometry_.base_radius;
  }
}

void GroundClearance::ground_upper_bound(const double* links, std::size_t n, double* out) const {
  for (std::size_t i = 0; i < n; ++i) {
    const double* frames = links + i * kLinkCount * 16;
    double bound = kInfinity;
    for (const InnerBall& ball : geometry_.inner_balls) {
      bound = nan_min(bound, height(frames + ball.link * 16, ball.centre.data()) - ball.radius);
    }
    double plate[4];
    product_row(frames + kTool0 * 16, geometry_.tool0_plate, 2, plate);
    out[i] = nan_min(bound, lowest_corner(plate, geometry_.plate_half_extents));
  }
}

BallClearance::BallClearance(Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> capsules,
                             Eigen::VectorXd radii, std::size_t plate,
                             Eigen::Vector3d plate_half_extents, double ball_radius)
    : capsules_(std::move(capsules)),
      radii_(std::move(radii)),
      plate_(plate),
      plate_half_extents_(std::move(plate_half_extents)),
      ball_radius_(ball_radius) {}

void BallClearance::gaps(const double* balls, const double* placements, std::size_t n,
                         double* gaps) const {
  const std::size_t objects = this->objects();
  for (std::size_t i = 0; i < n; ++i) {
    const double* ball = balls + 3 * i;
    for (std::size_t k = 0; k < objects; ++k) {
      const double* T = placements + (i * objects + k) * 16;
      double& gap = gaps[i * objects + k];
      if (k == plate_) {
        gap = point_box_distance(ball, T, plate_half_extents_) - ball_radius_;
        continue;
      }
      // the capsule's segment ends in the world
      const auto index = static_cast<Eigen::Index>(k);
      double ends[2][3];
      for (int e = 0; e < 2; ++e) {
        for (int j = 0; j < 3; ++j) {
          ends[e][j] = T[4 * j] * capsules_(index, 3 * e) +
                       T[4 * j + 1] * capsules_(index, 3 * e + 1) +
                       T[4 * j + 2] * capsules_(index, 3 * e + 2) + T[4 * j + 3];
        }
      }
      gap = (point_segment_distance(ball, ends[0], ends[1]) - radii_[index]) - ball_radius_;
    }
  }
}

}  // namespace flyswatter

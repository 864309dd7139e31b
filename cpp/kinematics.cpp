#include "kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace flyswatter {
namespace {

// [m^2]: a segment whose squared length is at most this is a point
constexpr double kEpsilon = 1e-12;
constexpr std::size_t kMatrix = 16;

// C = A B of row-major 4x4 matrices, each entry summed over k in increasing order.
void multiply(const double* A, const double* B, double* C) {
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      double sum = A[4 * i] * B[j];
      for (int k = 1; k < 4; ++k) sum += A[4 * i + k] * B[4 * k + j];
      C[4 * i + j] = sum;
    }
  }
}

// numpy's maximum and clip to [0, 1]: a NaN stays a NaN.
double maximum(double x, double floor) { return std::isnan(x) || x >= floor ? x : floor; }

double clip01(double x) {
  if (std::isnan(x)) return x;
  return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
}

double dot(const double* x, const double* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; }

// R x + t of a placement's rotation and translation.
void transform_point(const double* M, const double* x, double* out) {
  for (int i = 0; i < 3; ++i) {
    out[i] = M[4 * i] * x[0] + M[4 * i + 1] * x[1] + M[4 * i + 2] * x[2] + M[4 * i + 3];
  }
}

// The smallest (or, with `largest`, the largest) w . v over a hull's vertices v, stored
// coordinate by coordinate (x of every vertex, then y, then z); a NaN anywhere makes it
// NaN, as numpy's min and max do. Four running extremes over blocks of four vertices,
// merged at the end (the extreme does not depend on the order), let the loop run without
// waiting on each comparison; with SSE2 (every x86-64) two vertices at a time, by the
// same products and sums in the same order, and minpd / maxpd, which are the comparisons
// of `better` (the second operand where the first is not smaller, or larger), so that the
// four extremes are those of the scalar loop, bit for bit.
template <bool largest>
double extreme(const std::vector<double>& hull, const double* w) {
  const std::size_t V = hull.size() / 3;
  const double *x = hull.data(), *y = x + V, *z = y + V;
  const auto better = [](double value, double best) {
    return largest ? (value > best ? value : best) : (value < best ? value : best);
  };
  const double first = w[0] * x[0] + w[1] * y[0] + w[2] * z[0];
  double best[4] = {first, first, first, first};
  bool nan = false;
  std::size_t v = 0;
#if defined(__SSE2__)
  const __m128d w0 = _mm_set1_pd(w[0]), w1 = _mm_set1_pd(w[1]), w2 = _mm_set1_pd(w[2]);
  const auto values = [&](std::size_t at) {  // w . v of vertices at and at + 1
    const __m128d xy = _mm_add_pd(_mm_mul_pd(w0, _mm_loadu_pd(x + at)),
                                  _mm_mul_pd(w1, _mm_loadu_pd(y + at)));
    return _mm_add_pd(xy, _mm_mul_pd(w2, _mm_loadu_pd(z + at)));
  };
  const auto keep = [](__m128d value, __m128d best) {
    return largest ? _mm_max_pd(value, best) : _mm_min_pd(value, best);
  };
  __m128d low = _mm_set1_pd(first), high = low;  // extremes 0 and 1, then 2 and 3
  __m128d unordered = _mm_setzero_pd();
  for (; v + 4 <= V; v += 4) {
    const __m128d a = values(v), b = values(v + 2);
    unordered = _mm_or_pd(unordered, _mm_or_pd(_mm_cmpunord_pd(a, a), _mm_cmpunord_pd(b, b)));
    low = keep(a, low);
    high = keep(b, high);
  }
  _mm_storeu_pd(best, low);
  _mm_storeu_pd(best + 2, high);
  nan = _mm_movemask_pd(unordered) != 0;
#else
  for (; v + 4 <= V; v += 4) {
    for (std::size_t i = 0; i < 4; ++i) {
      const double value = w[0] * x[v + i] + w[1] * y[v + i] + w[2] * z[v + i];
      nan |= value != value;
      best[i] = better(value, best[i]);
    }
  }
#endif
  for (; v < V; ++v) {
    const double value = w[0] * x[v] + w[1] * y[v] + w[2] * z[v];
    nan |= value != value;
    best[0] = better(value, best[0]);
  }
  if (nan || first != first) return std::numeric_limits<double>::quiet_NaN();
  return better(better(best[0], best[1]), better(best[2], best[3]));
}

}  // namespace

DHChain::DHChain(const std::array<double, kJoints>& a, const std::array<double, kJoints>& d,
                 const std::array<double, kJoints>& cos_alpha,
                 const std::array<double, kJoints>& sin_alpha, const Transform& world_dh0,
                 const std::array<Transform, kLinks>& dh_link,
                 const std::array<int, kLinks>& link_dh_index)
    : a_(a),
      d_(d),
      cos_alpha_(cos_alpha),
      sin_alpha_(sin_alpha),
      world_dh0_(world_dh0),
      dh_link_(dh_link),
      link_dh_index_(link_dh_index) {
  for (const int index : link_dh_index_) {
    if (index < 0 || index >= kFrames) {
      throw std::invalid_argument("a link's DH frame must be one of 0.." +
                                  std::to_string(kFrames - 1));
    }
  }
}

void DHChain::frames_of(const double* q, double* out) const {
  std::copy(world_dh0_.begin(), world_dh0_.end(), out);
  for (int i = 0; i < kJoints; ++i) {
    const double c = std::cos(q[i]), s = std::sin(q[i]);
    const double ca = cos_alpha_[i], sa = sin_alpha_[i];
    // T_{i-1,i} = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)
    const double A[kMatrix] = {c,   -s * ca, s * sa,  a_[i] * c,  //
                               s,   c * ca,  -c * sa, a_[i] * s,  //
                               0.0, sa,      ca,      d_[i],      //
                               0.0, 0.0,     0.0,     1.0};
    multiply(out + i * kMatrix, A, out + (i + 1) * kMatrix);
  }
}

void DHChain::frames(const double* q, std::size_t n, double* out) const {
  for (std::size_t k = 0; k < n; ++k) frames_of(q + k * kJoints, out + k * kFrames * kMatrix);
}

void DHChain::links_of_frames(const double* frames, std::size_t n, double* out) const {
  for (std::size_t k = 0; k < n; ++k) {
    const double* dh = frames + k * kFrames * kMatrix;
    for (int l = 0; l < kLinks; ++l) {
      multiply(dh + link_dh_index_[l] * kMatrix, dh_link_[l].data(),
               out + (k * kLinks + l) * kMatrix);
    }
  }
}

void DHChain::point_velocities(const double* q, const double* qd, std::size_t n,
                               const double* point, double* out) const {
  constexpr int kTool = kLinks - 1;  // tool0
  double dh[kFrames * kMatrix], tool[kMatrix];
  for (std::size_t k = 0; k < n; ++k) {
    frames_of(q + k * kJoints, dh);
    multiply(dh + link_dh_index_[kTool] * kMatrix, dh_link_[kTool].data(), tool);
    double p[3];
    for (int r = 0; r < 3; ++r) {
      p[r] = tool[4 * r] * point[0] + tool[4 * r + 1] * point[1] + tool[4 * r + 2] * point[2] +
             tool[4 * r + 3];
    }
    const double* speeds = qd + k * kJoints;
    double* twist = out + k * 6;
    std::fill(twist, twist + 6, 0.0);
    // joint i turns about the z axis of DH frame i through its origin (frame i-1 in the
    // 1-based numbering of the DH table)
    for (int i = 0; i < kJoints; ++i) {
      const double* f = dh + i * kMatrix;
      const double z[3] = {f[2], f[6], f[10]};
      const double r[3] = {p[0] - f[3], p[1] - f[7], p[2] - f[11]};
      const double v[3] = {z[1] * r[2] - z[2] * r[1], z[2] * r[0] - z[0] * r[2],
                           z[0] * r[1] - z[1] * r[0]};
      for (int c = 0; c < 3; ++c) {
        twist[c] += v[c] * speeds[i];
        twist[3 + c] += z[c] * speeds[i];
      }
    }
  }
}

void representatives(const double* steps, std::size_t count, double spread,
                     std::vector<std::int64_t>& indices, std::vector<double>& spreads) {
  indices.assign(1, 0);
  spreads.assign(1, 0.0);
  double moved = 0.0;
  for (std::size_t k = 0; k < count; ++k) {
    moved += steps[k];
    if (moved <= spread) {
      spreads.back() = moved;
    } else {
      indices.push_back(static_cast<std::int64_t>(k + 1));
      spreads.push_back(0.0);
      moved = 0.0;
    }
  }
}

void DHChain::links(const double* q, std::size_t n, double* out) const {
  double dh[kFrames * kMatrix];
  for (std::size_t k = 0; k < n; ++k) {
    frames_of(q + k * kJoints, dh);
    links_of_frames(dh, 1, out + k * kLinks * kMatrix);
  }
}

SelfBodies::SelfBodies(DHChain chain, std::vector<int> link, std::vector<Transform> link_object,
                       std::vector<std::array<double, 6>> capsules, std::vector<double> radii,
                       std::vector<std::array<std::int64_t, 2>> pairs,
                       std::vector<std::vector<double>> vertices)
    : chain_(std::move(chain)),
      link_(std::move(link)),
      link_object_(std::move(link_object)),
      capsules_(std::move(capsules)),
      radii_(std::move(radii)),
      pairs_(std::move(pairs)),
      vertices_(std::move(vertices)) {
  const std::size_t K = link_.size();
  if (link_object_.size() != K || capsules_.size() != K || radii_.size() != K ||
      vertices_.size() != K) {
    throw std::invalid_argument("the bodies' arrays must have one entry per object");
  }
  for (const int l : link_) {
    if (l != kBase && (l < 0 || l >= DHChain::kLinks)) {
      throw std::invalid_argument("an object's link must be -1 (the base) or one of 0.." +
                                  std::to_string(DHChain::kLinks - 1));
    }
  }
  for (const auto& pair : pairs_) {
    for (const std::int64_t k : pair) {
      if (k < 0 || static_cast<std::size_t>(k) >= K) {
        throw std::invalid_argument("a pair's objects must be indices of the objects");
      }
    }
  }
  for (auto& hull : vertices_) {
    if (hull.empty() || hull.size() % 3 != 0) {
      throw std::invalid_argument("each object's hull needs vertices (V, 3), V >= 1");
    }
    // row by row to coordinate by coordinate, for extreme()
    const std::size_t V = hull.size() / 3;
    std::vector<double> columns(hull.size());
    for (std::size_t v = 0; v < V; ++v) {
      for (std::size_t i = 0; i < 3; ++i) columns[i * V + v] = hull[3 * v + i];
    }
    hull = std::move(columns);
  }
}

void SelfBodies::placements(const double* links, std::size_t n, double* out) const {
  const std::size_t K = objects();
  for (std::size_t s = 0; s < n; ++s) {
    const double* frames = links + s * DHChain::kLinks * kMatrix;
    for (std::size_t k = 0; k < K; ++k) {
      double* placed = out + (s * K + k) * kMatrix;
      if (link_[k] == kBase) {  // the world frame: the object's own placement
        std::copy(link_object_[k].begin(), link_object_[k].end(), placed);
      } else {
        multiply(frames + link_[k] * kMatrix, link_object_[k].data(), placed);
      }
    }
  }
}

void SelfBodies::placements_of_q(const double* q, std::size_t n, double* links,
                                 double* out) const {
  chain_.links(q, n, links);
  placements(links, n, out);
}

void SelfBodies::capsule_distances(const double* placements, std::size_t n, double* out) const {
  const std::size_t K = objects(), P = pairs();
  std::vector<double> ends(K * 6);  // each capsule's ends in the world
  for (std::size_t s = 0; s < n; ++s) {
    for (std::size_t k = 0; k < K; ++k) {
      const double* M = placements + (s * K + k) * kMatrix;
      transform_point(M, capsules_[k].data(), &ends[6 * k]);
      transform_point(M, capsules_[k].data() + 3, &ends[6 * k + 3]);
    }
    for (std::size_t p = 0; p < P; ++p) {
      const auto a = static_cast<std::size_t>(pairs_[p][0]);
      const auto b = static_cast<std::size_t>(pairs_[p][1]);
      const double d = segment_segment_distance(&ends[6 * a], &ends[6 * a + 3], &ends[6 * b],
                                                &ends[6 * b + 3]);
      out[s * P + p] = d - radii_[a] - radii_[b];
    }
  }
}

void SelfBodies::separating_bounds(const double* placements, std::size_t n,
                                   const std::int64_t* which, std::size_t count,
                                   const double* directions, double* out) const {
  const std::size_t K = objects();
  for (std::size_t j = 0; j < count; ++j) {
    if (which[j] < 0 || static_cast<std::size_t>(which[j]) >= pairs()) {
      throw std::invalid_argument("pairs must be indices of the bodies' pairs");
    }
  }
  for (std::size_t s = 0; s < n; ++s) {
    for (std::size_t j = 0; j < count; ++j) {
      const auto& pair = pairs_[static_cast<std::size_t>(which[j])];
      const double* M_a = placements + (s * K + static_cast<std::size_t>(pair[0])) * kMatrix;
      const double* M_b = placements + (s * K + static_cast<std::size_t>(pair[1])) * kMatrix;
      const double* direction = directions + (s * count + j) * 3;
      double u[3], t_a[3], t_b[3], w_a[3], w_b[3];
      for (int i = 0; i < 3; ++i) {  // the direction in the world, u = R_a direction
        u[i] = M_a[4 * i] * direction[0] + M_a[4 * i + 1] * direction[1] +
               M_a[4 * i + 2] * direction[2];
        t_a[i] = M_a[4 * i + 3];
        t_b[i] = M_b[4 * i + 3];
      }
      for (int i = 0; i < 3; ++i) {  // and in each object's frame, R^T u
        w_a[i] = M_a[i] * u[0] + M_a[4 + i] * u[1] + M_a[8 + i] * u[2];
        w_b[i] = M_b[i] * u[0] + M_b[4 + i] * u[1] + M_b[8 + i] * u[2];
      }
      const double low_a =
          dot(u, t_a) + extreme<false>(vertices_[static_cast<std::size_t>(pair[0])], w_a);
      const double high_b =
          dot(u, t_b) + extreme<true>(vertices_[static_cast<std::size_t>(pair[1])], w_b);
      out[s * count + j] = low_a - high_b;
    }
  }
}

double segment_segment_distance(const double* p1, const double* q1, const double* p2,
                                const double* q2) {
  double d1[3], d2[3], r[3];
  for (int i = 0; i < 3; ++i) {
    d1[i] = q1[i] - p1[i];
    d2[i] = q2[i] - p2[i];
    r[i] = p1[i] - p2[i];
  }
  const double a = dot(d1, d1), e = dot(d2, d2), f = dot(d2, r), c = dot(d1, r),
               b = dot(d1, d2);
  const double denom = a * e - b * b;
  const double safe_a = maximum(a, kEpsilon), safe_e = maximum(e, kEpsilon);
  // s on the first segment for the lines' closest points (0 if they are parallel)
  double s = denom > kEpsilon * maximum(a * e, kEpsilon) ? b * f - c * e : 0.0;
  s = clip01(s / maximum(denom, kEpsilon));
  double t = (b * s + f) / safe_e;
  // t outside [0, 1]: clamp it and recompute s for the clamped t
  const double t_clamped = clip01(t);
  if (t != t_clamped) s = clip01((b * t_clamped - c) / safe_a);
  t = t_clamped;
  // degenerate segments: a point against a segment, or two points
  const bool point1 = a <= kEpsilon, point2 = e <= kEpsilon;
  if (point1) {
    s = 0.0;
    t = clip01(f / safe_e);
  }
  if (point2) {
    t = 0.0;
    if (!point1) s = clip01(-c / safe_a);
  }
  double gap[3];
  for (int i = 0; i < 3; ++i) gap[i] = (p1[i] + s * d1[i]) - (p2[i] + t * d2[i]);
  return std::sqrt(dot(gap, gap));
}

}  // namespace flyswatter

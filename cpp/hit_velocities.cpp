#include "hit_velocities.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace flyswatter {
namespace {

constexpr int kN = 6;
constexpr int kMatrix = 16;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The five hit tasks of one pose completed by the probe row: M (6, 6), row-major.
void task_matrix(const DHChain& chain, const HitTasks& tasks, const double* q, const double* R,
                 double* M) {
  double dh[DHChain::kFrames * kMatrix], links[DHChain::kLinks * kMatrix];
  chain.frames(q, 1, dh);
  chain.links_of_frames(dh, 1, links);
  const double* tool = links + (DHChain::kLinks - 1) * kMatrix;  // tool0
  const double* p0 = tasks.point.data();
  double p[3];
  for (int r = 0; r < 3; ++r) {
    p[r] = tool[4 * r] * p0[0] + tool[4 * r + 1] * p0[1] + tool[4 * r + 2] * p0[2] +
           tool[4 * r + 3];
  }
  for (int i = 0; i < kN; ++i) {
    // joint i turns about the z axis of DH frame i through its origin
    const double* f = dh + i * kMatrix;
    const double z[3] = {f[2], f[6], f[10]};
    const double d[3] = {p[0] - f[3], p[1] - f[7], p[2] - f[11]};
    M[0 * kN + i] = z[1] * d[2] - z[2] * d[1];
    M[1 * kN + i] = z[2] * d[0] - z[0] * d[2];
    M[2 * kN + i] = z[0] * d[1] - z[1] * d[0];
    for (int t = 0; t < 2; ++t) {  // the tip's rotation rate about its axis: R^T z
      const int axis = tasks.tilt_roll[t];
      M[(3 + t) * kN + i] = R[0 * 3 + axis] * z[0] + R[1 * 3 + axis] * z[1] + R[2 * 3 + axis] * z[2];
    }
    M[5 * kN + i] = tasks.probe[i];
  }
}

// LU with partial pivoting of M (6, 6) in place; false where a pivot is exactly zero.
bool factor(double* M, int* pivot, double& det) {
  det = 1.0;
  for (int c = 0; c < kN; ++c) {
    int best = c;
    for (int r = c + 1; r < kN; ++r) {
      if (std::fabs(M[r * kN + c]) > std::fabs(M[best * kN + c])) best = r;
    }
    pivot[c] = best;
    if (best != c) {
      for (int k = 0; k < kN; ++k) std::swap(M[c * kN + k], M[best * kN + k]);
      det = -det;
    }
    const double head = M[c * kN + c];
    det *= head;
    if (head == 0.0) return false;
    for (int r = c + 1; r < kN; ++r) {
      const double factor = M[r * kN + c] / head;
      M[r * kN + c] = factor;
      for (int k = c + 1; k < kN; ++k) M[r * kN + k] -= factor * M[c * kN + k];
    }
  }
  return true;
}

// x = M^-1 y for the factored M, in place.
void solve(const double* LU, const int* pivot, double* y) {
  for (int c = 0; c < kN; ++c) {
    if (pivot[c] != c) std::swap(y[c], y[pivot[c]]);
  }
  for (int r = 1; r < kN; ++r) {
    for (int k = 0; k < r; ++k) y[r] -= LU[r * kN + k] * y[k];
  }
  for (int r = kN - 1; r >= 0; --r) {
    for (int k = r + 1; k < kN; ++k) y[r] -= LU[r * kN + k] * y[k];
    y[r] /= LU[r * kN + r];
  }
}

// The alpha interval with |A_i + alpha B_i| <= 1 for every joint (A, B scaled by the limits).
void feasible_range(const double* a, const double* b, const double* limit, double* range) {
  double lo = -kInf, hi = kInf;
  for (int i = 0; i < kN; ++i) {
    const double A = a[i] / limit[i], B = b[i] / limit[i];
    double low, high;
    if (std::fabs(B) > 1e-12) {
      const double x = (-1.0 - A) / B, y = (1.0 - A) / B;
      low = std::min(x, y);
      high = std::max(x, y);
    } else {
      const bool within = std::fabs(A) <= 1.0;
      low = within ? -kInf : kInf;
      high = within ? kInf : -kInf;
    }
    lo = std::max(lo, low);
    hi = std::min(hi, high);
  }
  range[0] = lo;
  range[1] = hi;
}

double ratio_of(const double* qd, const double* limit) {
  double ratio = 0.0;
  for (int i = 0; i < kN; ++i) ratio = std::max(ratio, std::fabs(qd[i] / limit[i]));
  return ratio;
}

// The least demanding velocity on the line a + alpha b: the minimiser of max_i |A_i + alpha
// B_i|, convex and piecewise linear, at one of its breakpoints where the 2-norm's minimiser
// leaves a joint above its limit.
void least_demanding_velocity(const double* a, const double* b, const double* limit,
                              double* qd, double& ratio) {
  double A[kN], B[kN], AB = 0.0, BB = 0.0;
  for (int i = 0; i < kN; ++i) {
    A[i] = a[i] / limit[i];
    B[i] = b[i] / limit[i];
    AB += A[i] * B[i];
    BB += B[i] * B[i];
  }
  auto worst = [&](double alpha) {
    double value = 0.0;
    for (int i = 0; i < kN; ++i) value = std::max(value, std::fabs(A[i] + alpha * B[i]));
    return value;
  };
  double alpha = -AB / std::max(BB, 1e-300);
  if (worst(alpha) > 1.0) {
    // the breakpoints +-(A_i + alpha B_i) = +-(A_j + alpha B_j), i = j a term at its zero
    const double start = alpha;
    double best = kInf;
    for (int i = 0; i < kN; ++i) {
      for (int j = i; j < kN; ++j) {
        for (const double sign : {1.0, -1.0}) {
          if (i == j && sign == 1.0) continue;
          const double denominator = B[i] - sign * B[j];
          const double candidate =
              std::fabs(denominator) > 1e-12 ? (sign * A[j] - A[i]) / denominator : start;
          const double value = worst(candidate);
          if (value < best) {  // the first of equal minima, as argmin
            best = value;
            alpha = candidate;
          }
        }
      }
    }
  }
  for (int i = 0; i < kN; ++i) qd[i] = a[i] + alpha * b[i];
  ratio = ratio_of(qd, limit);
}

}  // namespace

void hit_velocities(const DHChain& chain, const HitTasks& tasks, const double* q,
                    const double* R, const double* v, std::size_t n, bool least_demanding,
                    double* qd, double* ratio, double* b, double* null_range,
                    bool* well_posed) {
  std::vector<double> a(n * kN), lu(n * kN * kN), det(n);
  std::vector<int> pivots(n * kN);
  std::vector<char> regular(n);
  bool singular = false;  // a pose's matrix exactly singular: the whole batch by |det|
  for (std::size_t k = 0; k < n; ++k) {
    double* M = lu.data() + k * kN * kN;
    task_matrix(chain, tasks, q + k * kN, R + k * 9, M);
    regular[k] = factor(M, pivots.data() + k * kN, det[k]);
    singular = singular || !regular[k];
  }
  const double* limit = tasks.limit.data();
  bool any_feasible = false;
  for (std::size_t k = 0; k < n; ++k) {
    double* ak = a.data() + k * kN;
    double* bk = b + k * kN;
    std::fill(ak, ak + kN, 0.0);
    std::fill(bk, bk + kN, 0.0);
    bool posed;
    if (singular && !(std::fabs(det[k]) > tasks.rank_tolerance)) {
      // an identity in its place: a = the right-hand side, b = the probe's unit vector
      std::copy(v + 3 * k, v + 3 * k + 3, ak);
      bk[5] = 1.0;
      posed = false;
    } else {
      std::copy(v + 3 * k, v + 3 * k + 3, ak);
      bk[5] = 1.0;
      const double* M = lu.data() + k * kN * kN;
      solve(M, pivots.data() + k * kN, ak);
      solve(M, pivots.data() + k * kN, bk);
      posed = true;
      if (!singular) {
        for (int i = 0; i < kN; ++i) posed = posed && std::isfinite(ak[i]) && std::isfinite(bk[i]);
      }
    }
    double norm = 0.0;
    for (int i = 0; i < kN; ++i) norm += bk[i] * bk[i];
    norm = std::sqrt(norm);
    for (int i = 0; i < kN; ++i) bk[i] /= norm;
    double* range = null_range + 2 * k;
    feasible_range(ak, bk, limit, range);
    const bool feasible = posed && range[0] <= range[1];
    const double middle = feasible ? (range[0] + range[1]) / 2.0 : 0.0;
    double* qk = qd + k * kN;
    for (int i = 0; i < kN; ++i) qk[i] = ak[i] + middle * bk[i];
    ratio[k] = feasible ? ratio_of(qk, limit) : kInf;
    range[0] -= middle;
    range[1] -= middle;
    well_posed[k] = posed;
    any_feasible = any_feasible || feasible;
  }
  if (least_demanding && !any_feasible) {
    for (std::size_t k = 0; k < n; ++k) {
      if (well_posed[k]) {
        least_demanding_velocity(a.data() + k * kN, b + k * kN, limit, qd + k * kN, ratio[k]);
      }
    }
  }
}

}  // namespace flyswatter

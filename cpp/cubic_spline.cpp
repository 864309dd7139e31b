#include "cubic_spline.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace flyswatter {

std::vector<double> natural_clamped_spline(const double* x, std::size_t n, const double* y,
                                           std::size_t dofs, const double* end_slope) {
  const std::size_t d = dofs;
  std::vector<double> dx(n - 1), slope((n - 1) * d);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    dx[k] = x[k + 1] - x[k];
    for (std::size_t i = 0; i < d; ++i) slope[k * d + i] = (y[(k + 1) * d + i] - y[k * d + i]) / dx[k];
  }
  // the banded system of CubicSpline: sub-diagonal dl (n - 1), diagonal dg (n), super-diagonal
  // du (n - 1), right-hand sides b (n, dofs)
  std::vector<double> dl(n - 1, 0.0), dg(n, 0.0), du(n - 1, 0.0), b(n * d);
  for (std::size_t k = 1; k + 1 < n; ++k) {
    dg[k] = 2 * (dx[k - 1] + dx[k]);
    du[k] = dx[k - 1];
    dl[k - 1] = dx[k];
    for (std::size_t i = 0; i < d; ++i) {
      b[k * d + i] = 3 * (dx[k] * slope[(k - 1) * d + i] + dx[k - 1] * slope[k * d + i]);
    }
  }
  // natural start, bc (2, 0.0): 2 dx_0 s_0 + dx_0 s_1 = -0.5 * 0 * dx_0^2 + 3 (y_1 - y_0)
  dg[0] = 2 * dx[0];
  du[0] = dx[0];
  for (std::size_t i = 0; i < d; ++i) b[i] = -0.5 * 0.0 * (dx[0] * dx[0]) + 3 * (y[d + i] - y[i]);
  // clamped end, bc (1, slope): s_{n-1} = slope
  dg[n - 1] = 1;
  dl[n - 2] = 0;
  for (std::size_t i = 0; i < d; ++i) b[(n - 1) * d + i] = end_slope[i];
  // dgtsv, for more than two right-hand sides: eliminate the sub-diagonal (exchanging two
  // rows where the sub-diagonal entry is the larger), which makes a second super-diagonal dv
  std::vector<double> dv(n > 2 ? n - 2 : 0, 0.0);
  const auto singular = [](std::size_t row) {
    return std::domain_error("singular matrix: the spline's system has a zero pivot at row " +
                             std::to_string(row));
  };
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const bool last = k + 2 == n;
    if (std::abs(dg[k]) >= std::abs(dl[k])) {
      if (dg[k] == 0.0) throw singular(k + 1);
      const double fact = dl[k] / dg[k];
      dg[k + 1] = dg[k + 1] - fact * du[k];
      for (std::size_t i = 0; i < d; ++i) b[(k + 1) * d + i] = b[(k + 1) * d + i] - fact * b[k * d + i];
      if (!last) dv[k] = 0.0;
    } else {
      const double fact = dg[k] / dl[k];
      dg[k] = dl[k];
      const double temp = dg[k + 1];
      dg[k + 1] = du[k] - fact * temp;
      if (!last) {
        dv[k] = du[k + 1];
        du[k + 1] = -fact * dv[k];
      }
      du[k] = temp;
      for (std::size_t i = 0; i < d; ++i) {
        const double top = b[k * d + i];
        b[k * d + i] = b[(k + 1) * d + i];
        b[(k + 1) * d + i] = top - fact * b[(k + 1) * d + i];
      }
    }
  }
  if (dg[n - 1] == 0.0) throw singular(n);
  // back substitution, right-hand side by right-hand side
  for (std::size_t i = 0; i < d; ++i) {
    b[(n - 1) * d + i] = b[(n - 1) * d + i] / dg[n - 1];
    if (n > 1) {
      b[(n - 2) * d + i] = (b[(n - 2) * d + i] - du[n - 2] * b[(n - 1) * d + i]) / dg[n - 2];
    }
    for (std::size_t k = n - 2; k-- > 0;) {
      b[k * d + i] =
          (b[k * d + i] - du[k] * b[(k + 1) * d + i] - dv[k] * b[(k + 2) * d + i]) / dg[k];
    }
  }
  // CubicHermiteSpline's coefficients from the slopes s = b
  const std::size_t pieces = n - 1;
  std::vector<double> c(4 * pieces * d);
  for (std::size_t k = 0; k < pieces; ++k) {
    for (std::size_t i = 0; i < d; ++i) {
      const double s0 = b[k * d + i], s1 = b[(k + 1) * d + i], m = slope[k * d + i];
      const double t = (s0 + s1 - 2 * m) / dx[k];
      c[(0 * pieces + k) * d + i] = t / dx[k];
      c[(1 * pieces + k) * d + i] = (m - s0) / dx[k] - t;
      c[(2 * pieces + k) * d + i] = s0;
      c[(3 * pieces + k) * d + i] = y[k * d + i];
    }
  }
  return c;
}

}  // namespace flyswatter

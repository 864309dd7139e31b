// The cubic spline of a path through knots, as scipy's CubicSpline computes it for the
// re-timing's end conditions: natural at the start (no second derivative), a given slope at
// the end. Same floating-point operations in the same order: the tridiagonal system of the
// knots' slopes solved as LAPACK's dgtsv solves it (Gaussian elimination with partial
// pivoting, then back substitution), then the coefficients of CubicHermiteSpline.
#pragma once

#include <cstddef>
#include <vector>

namespace flyswatter {

// The (4, n - 1, dofs) row-major coefficients (highest power first, scipy's PPoly layout) of
// the spline through the n >= 2 knots x (increasing) and values y (row-major (n, dofs)),
// with y''(x_0) = 0 and y'(x_{n-1}) = end_slope (dofs,). Throws std::domain_error where
// dgtsv finds the system singular (a zero pivot).
std::vector<double> natural_clamped_spline(const double* x, std::size_t n, const double* y,
                                           std::size_t dofs, const double* end_slope);

}  // namespace flyswatter

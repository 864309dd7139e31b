// NumPy batches copied into Eigen matrices where they enter the core, their shape checked.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace flyswatter {

using RowsArray =
    nanobind::ndarray<const double, nanobind::ndim<2>, nanobind::c_contig, nanobind::device::cpu>;

// The (n, columns) array as an Eigen matrix of its rows; a ValueError names the array when
// its column count is not `columns`.
template <typename Target>
Target rows_of(const RowsArray& array, const char* name, std::size_t columns) {
  if (array.shape(1) != columns) {
    throw std::invalid_argument(std::string(name) + " must have " + std::to_string(columns) +
                                " columns");
  }
  Target out(static_cast<Eigen::Index>(array.shape(0)), static_cast<Eigen::Index>(columns));
  std::copy(array.data(), array.data() + array.size(), out.data());
  return out;
}

}  // namespace flyswatter

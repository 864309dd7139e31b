// SciPy's BLAS and LAPACK routines, taken from the capsules of its cython_blas and
// cython_lapack modules: the very routines NumPy's and SciPy's Python code calls.
#pragma once

#include <nanobind/nanobind.h>

#include <stdexcept>
#include <string>

namespace flyswatter {

// The function pointer a SciPy cython_blas / cython_lapack capsule holds.
template <typename Function>
Function* routine(const nanobind::object& capsule, const char* name) {
  PyObject* object = capsule.ptr();
  if (!PyCapsule_CheckExact(object)) {
    throw std::invalid_argument(std::string(name) + " must be a capsule of SciPy's routine");
  }
  void* pointer = PyCapsule_GetPointer(object, PyCapsule_GetName(object));
  if (pointer == nullptr) {
    PyErr_Clear();
    throw std::invalid_argument(std::string(name) + "'s capsule holds no routine");
  }
  return reinterpret_cast<Function*>(pointer);
}

}  // namespace flyswatter

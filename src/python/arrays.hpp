// numpy arrays in and out of chor's clips: every array checked (dtype, shape,
// finite) with an error naming the argument it came in as; arrays out made
// over the library's own buffers, no copy.
#pragma once
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "motion/clip.hpp"

namespace chor::python {

namespace py = pybind11;

// A float32 array of shape (frames, joints, 3), every value finite, as a
// contiguous buffer (a view where the array's layout allows, else one copy).
// TypeError naming `argument` for something that is not a float32 array,
// ParameterError (a ValueError) for a wrong shape, too few joints or a NaN.
py::array_t<float, py::array::c_style> positions_argument(const py::handle& value, const std::string& argument,
                                                          std::optional<std::size_t> joints = std::nullopt);

// A clip of `positions` (checked as above) on `skeleton` at `fps`.
Clip clip_of(const py::handle& positions, const Skeleton& skeleton, double fps, const std::string& name,
             const std::string& argument);

// An array over `values` (moved, not copied), of `shape`; it owns them.
py::array_t<float> array_owning(std::vector<float>&& values, std::vector<py::ssize_t> shape);
// A read-only (frames, joints, 3) view of `clip`'s positions that keeps `owner` alive.
py::array_t<float> positions_view(const Clip& clip, const py::handle& owner);

}  // namespace chor::python

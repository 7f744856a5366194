#include "python/arrays.hpp"

#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace chor::python {

namespace {

std::string shape_text(const py::array& a) {
  std::string text = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) text += fmt::format("{}{}", d ? ", " : "", a.shape(d));
  return text + (a.ndim() == 1 ? ",)" : ")");
}

void check_finite(const float* values, std::size_t frames, std::size_t joints, const std::string& argument) {
  for (std::size_t i = 0; i < frames * joints * 3; ++i)
    if (!std::isfinite(values[i]))
      throw ParameterError(fmt::format("{}: frame {}, joint {}, axis {} is {} (positions must be finite metres)",
                                       argument, i / (joints * 3), i / 3 % joints, "xyz"[i % 3], values[i]));
}

}  // namespace

py::array_t<float, py::array::c_style> positions_argument(const py::handle& value, const std::string& argument,
                                                          std::optional<std::size_t> joints) {
  if (!py::isinstance<py::array>(value))
    throw py::type_error(fmt::format("{}: a {} is not a numpy array of positions (frames, joints, 3) float32, or a "
                                     "chor.Clip", argument, std::string(py::str(value.get_type().attr("__name__")))));
  const py::array a = py::reinterpret_borrow<py::array>(value);
  if (!a.dtype().is(py::dtype::of<float>()))
    throw py::type_error(fmt::format("{}: dtype {}; chor's positions are float32 metres (give {}.astype(numpy.float32))",
                                     argument, std::string(py::str(a.dtype())), argument));
  if (a.ndim() != 3 || a.shape(2) != 3)
    throw ParameterError(fmt::format("{}: shape {} is not (frames, joints, 3)", argument, shape_text(a)));
  if (joints && static_cast<std::size_t>(a.shape(1)) != *joints)
    throw ParameterError(fmt::format("{}: {} joints, where the model's skeleton has {} (a chor.Clip from chor.read on "
                                     "another skeleton is put on the model's)", argument, a.shape(1), *joints));
  // A view where the array is C-contiguous already; else one copy in that layout.
  auto contiguous = py::array_t<float, py::array::c_style>::ensure(a);
  check_finite(contiguous.data(), static_cast<std::size_t>(a.shape(0)), static_cast<std::size_t>(a.shape(1)), argument);
  return contiguous;
}

Clip clip_of(const py::handle& positions, const Skeleton& skeleton, double fps, const std::string& name,
             const std::string& argument) {
  const auto array = positions_argument(positions, argument, skeleton.size());
  if (!(fps > 0) || !std::isfinite(fps)) throw ParameterError(fmt::format("fps: {} is not a positive rate", fps));
  Clip clip;
  clip.name = name;
  clip.skeleton = skeleton;
  clip.fps = fps;
  clip.positions.assign(array.data(), array.data() + array.size());
  clip.source.format = "python";
  return clip;
}

py::array_t<float> array_owning(std::vector<float>&& values, std::vector<py::ssize_t> shape) {
  auto owned = std::make_unique<std::vector<float>>(std::move(values));
  float* data = owned->data();
  py::capsule free_it(owned.get(), [](void* p) { delete static_cast<std::vector<float>*>(p); });
  owned.release();
  return py::array_t<float>(shape, data, free_it);
}

py::array_t<float> positions_view(const Clip& clip, const py::handle& owner) {
  py::array_t<float> view({static_cast<py::ssize_t>(clip.frames()), static_cast<py::ssize_t>(clip.joints()),
                           py::ssize_t{3}},
                          clip.positions.data(), owner);
  py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return view;
}

}  // namespace chor::python

// What the module's files share: the classes Python sees beside their C++
// values, and each file's part of the module.
#pragma once
#include <memory>
#include <string>

#include <nlohmann/json.hpp>
#include <pybind11/pybind11.h>

#include "motion/clip.hpp"
#include "motion/import.hpp"

namespace chor::python {

namespace py = pybind11;

// chor.Clip: a recording or a generated dance, a library Clip Python holds.
struct PyClip {
  std::shared_ptr<const Clip> clip;
};

// A JSON value as Python's (dict, list, str, float, int, bool, None), and back
// (TypeError naming `argument` for what JSON cannot hold).
py::object to_python(const nlohmann::json& value);
nlohmann::json to_json_value(const py::handle& value, const std::string& argument);

// How a file is read, as chor generate's and chor import's flags say it:
// fps_in (None: the file's own rate), units (a BVH's length unit), joint_map
// (None: the naming convention or the rig's structure), keep_height.
ImportOptions import_options(const py::object& fps_in, const std::string& units, const py::object& joint_map,
                             bool keep_height);

void bind_files(py::module_& m);   // Skeleton, Clip, read, write
void bind_models(py::module_& m);  // Model, load, generate, partner_of, stream, evaluate

}  // namespace chor::python

// chor.Skeleton, chor.Clip, chor.read and chor.write: motion files in and out
// of Python through the readers and writers chor import and generate use.
#include <filesystem>

#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "common/errors.hpp"
#include "generate/generate.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"
#include "motion/corpus_import.hpp"
#include "motion/joint_conventions.hpp"
#include "motion/kinect_csv.hpp"
#include "motion/resample.hpp"
#include "python/arrays.hpp"
#include "python/bindings.hpp"

namespace chor::python {

namespace fs = std::filesystem;
using nlohmann::json;

py::object to_python(const json& value) {
  return py::module_::import("json").attr("loads")(value.dump());
}

json to_json_value(const py::handle& value, const std::string& argument) {
  if (value.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>();
  if (py::isinstance<py::int_>(value)) {
    if (value.cast<py::int_>() < py::int_(0)) return value.cast<long long>();
    return value.cast<unsigned long long>();
  }
  if (py::isinstance<py::float_>(value)) return value.cast<double>();
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  throw py::type_error(fmt::format("{}: a {} is not a number, bool, text or None", argument,
                                   std::string(py::str(value.get_type().attr("__name__")))));
}

ImportOptions import_options(const py::object& fps_in, const std::string& units, const py::object& joint_map,
                             bool keep_height) {
  generate::PhraseSource phrase;
  if (!fps_in.is_none()) phrase.fps_in.push_back(fmt::format("{}", fps_in.cast<double>()));
  phrase.units = units;
  if (!joint_map.is_none()) phrase.joint_map = joint_map.cast<fs::path>();
  phrase.keep_height = keep_height;
  return generate::import_options(phrase);
}

namespace {

// clip[a:b]: frames a to b-1, as a FILE:A-B prime is; a step other than 1 is refused.
PyClip frames_of(const PyClip& self, const py::slice& range) {
  py::ssize_t start = 0, stop = 0, step = 0, length = 0;
  if (!range.compute(static_cast<py::ssize_t>(self.clip->frames()), &start, &stop, &step, &length))
    throw py::error_already_set();
  if (step != 1) throw ParameterError(fmt::format("clip[{}:{}:{}]: frames are sliced with step 1", start, stop, step));
  const std::size_t begin = static_cast<std::size_t>(start);
  return {std::make_shared<Clip>(slice_frames(*self.clip, begin, begin + static_cast<std::size_t>(length)))};
}

// By the file's extension: .bvh, .csv (Kinect v2), .npy or .json (a chor clip: both files, in the path's folder).
void write_clip(const fs::path& path, const PyClip& clip, const std::string& units) {
  const std::string ext = path.extension().string();
  if (ext != ".bvh" && ext != ".csv" && ext != ".npy" && ext != ".json")
    throw ParameterError(fmt::format("{}: '{}' is not .bvh, .csv (Kinect v2) or .npy/.json (a chor clip)",
                                     path.string(), ext));
  std::error_code ec;
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path(), ec);  // as generate's -o folder
  if (ext == ".bvh") return write_bvh(*clip.clip, path, {metres_per_unit(units)});
  if (ext == ".csv") return write_kinect_csv(*clip.clip, path);
  if (ext == ".npy" || ext == ".json") {
    Clip named = *clip.clip;
    named.name = path.stem().string();
    return save_clip(named, path.parent_path().empty() ? fs::path(".") : path.parent_path());
  }
}

void bind_skeleton(py::module_& m) {
  py::class_<Skeleton>(m, "Skeleton", "Joint names and parents (-1: a root); a couple's is two trees, A: then B:")
      .def(py::init([](std::vector<std::string> joints, std::vector<int> parents) {
             Skeleton s{std::move(joints), std::move(parents), {}};
             try {
               s.validate();
             } catch (const std::logic_error& e) {
               throw ParameterError(fmt::format("skeleton: {}", e.what()));
             }
             return s;
           }),
           py::arg("joints"), py::arg("parents"))
      .def_property_readonly("joints", [](const Skeleton& s) { return s.names; })
      .def_property_readonly("parents", [](const Skeleton& s) { return s.parents; })
      .def("__len__", &Skeleton::size)
      .def("__eq__", [](const Skeleton& a, const Skeleton& b) { return a.same_joints(b); })
      .def("__repr__", [](const Skeleton& s) {
        return fmt::format("chor.Skeleton({} joints: {}{})", s.size(), s.names.empty() ? "" : s.names.front(),
                           s.size() > 1 ? ", ..." : "");
      });
  m.attr("kinect25") = kinect25_skeleton();
}

void bind_clip(py::module_& m) {
  py::class_<PyClip>(m, "Clip", "A recording or a generated dance: positions (frames, joints, 3) float32 metres, Y up")
      .def(py::init([](const py::handle& positions, const Skeleton& skeleton, double fps, const std::string& name) {
             return PyClip{std::make_shared<Clip>(clip_of(positions, skeleton, fps, name, "positions"))};
           }),
           py::arg("positions"), py::arg("skeleton"), py::arg("fps"), py::arg("name") = "clip")
      .def_property_readonly("positions", [](py::object self) { return positions_view(*self.cast<PyClip&>().clip, self); },
                             "A read-only view, no copy (positions.copy() to change them)")
      .def("__array__", [](py::object self, const py::object&) { return positions_view(*self.cast<PyClip&>().clip, self); },
           py::arg("dtype") = py::none())
      .def_property_readonly("skeleton", [](const PyClip& c) { return c.clip->skeleton; })
      .def_property_readonly("fps", [](const PyClip& c) { return c.clip->fps; })
      .def_property_readonly("name", [](const PyClip& c) { return c.clip->name; })
      .def_property_readonly("seconds", [](const PyClip& c) { return c.clip->seconds(); })
      .def_property_readonly("source", [](const PyClip& c) { return to_python(source_to_json(c.clip->source)); })
      .def("__len__", [](const PyClip& c) { return c.clip->frames(); })
      .def("__getitem__", &frames_of, py::arg("frames"))
      .def("resample", [](const PyClip& c, double fps) { return PyClip{std::make_shared<Clip>(resample(*c.clip, fps))}; },
           py::arg("fps"), "The clip at another rate, anti-aliased as chor import resamples")
      .def("__repr__", [](const PyClip& c) {
        return fmt::format("chor.Clip('{}', {} frames x {} joints at {:g} fps)", c.clip->name, c.clip->frames(),
                           c.clip->joints(), c.clip->fps);
      });
}

// The map chor puts a skeleton on Kinect25 with (joint_conventions.hpp, rig_reading.hpp):
// {"name", "joints": {kinect joint: {"sources": [...], "weights": [...] (empty: the mean), "rule",
// "confidence"}}, "synthesised": [...]}; InputError naming the skeleton's joints when none fits.
py::object kinect25_map(const Skeleton& skeleton) {
  const MapChoice choice = kinect25_map_for(skeleton, "skeleton");
  json joints = json::object();
  for (const MappedJoint& j : choice.map.targets)
    joints[j.target] = {{"sources", j.sources}, {"weights", j.weights}, {"rule", j.rule}, {"confidence", j.confidence}};
  return to_python({{"name", choice.map.name}, {"joints", joints}, {"synthesised", choice.synthesised}});
}

// chor import: the recordings in `inputs` as a corpus in `output`; corpus.json as a dict.
py::object import_recordings(const std::vector<std::string>& inputs, const fs::path& output, const py::object& fps_in,
                             double fps, const std::string& skeleton, const py::object& joint_map,
                             const std::string& units, bool keep_height, double val_fraction, const std::string& split,
                             std::uint64_t seed, bool couples, int couple_offset, const py::object& pair_map,
                             bool force) {
  CorpusSources s;
  s.inputs = inputs;
  s.options = import_options(py::none(), units, joint_map, keep_height);
  // fps_in as chor import's --fps-in: N (every BVH and CSV file), or "PATTERN=N", or a list of them.
  const py::list rates = fps_in.is_none() ? py::list() : py::isinstance<py::list>(fps_in) ? fps_in.cast<py::list>()
                                                                                          : py::list(py::make_tuple(fps_in));
  for (const py::handle rate : rates)
    s.options.fps_in.push_back(parse_fps_override(py::isinstance<py::str>(rate) ? rate.cast<std::string>()
                                                                                 : fmt::format("{}", rate.cast<double>())));
  s.options.fps = fps;  // checked, with the split, by import_corpus (check_sources) as for chor import
  s.options.skeleton = parse_skeleton_mode(skeleton);
  s.split = {val_fraction, split, seed};
  s.couples = couples;
  s.couple_offset = couple_offset;
  if (!pair_map.is_none()) s.pair_map = pair_map.cast<fs::path>();
  {
    py::gil_scoped_release released;
    save_corpus(import_corpus(s), output, force);
  }
  return to_python(read_json_file(output / "corpus.json"));
}

}  // namespace

void bind_files(py::module_& m) {
  bind_skeleton(m);
  bind_clip(m);
  m.def(
      "read",
      [](const fs::path& path, const py::object& fps_in, const std::string& units, bool keep_height) {
        const ImportOptions options = import_options(fps_in, units, py::none(), keep_height);
        return PyClip{std::make_shared<Clip>(read_motion_file(path, options))};
      },
      py::arg("path"), py::arg("fps_in") = py::none(), py::arg("units") = "cm", py::arg("keep_height") = false,
      "A BVH, Kinect v2 CSV or chor clip (.json/.npy) as chor generate reads a prime: on its own skeleton and rate, "
      "a BVH or CSV stood on the floor (keep_height: as in the file)");
  m.def("write", &write_clip, py::arg("path"), py::arg("clip"), py::arg("units") = "cm",
        "Writes a clip atomically (its folder made if missing) by the path's extension: .bvh (in units), .csv (Kinect v2, a kinect25 clip), "
        ".npy/.json (a chor clip)");
  m.def("kinect25_map", &kinect25_map, py::arg("skeleton"),
        "How chor puts a skeleton on Kinect25 (chor import --show-map's table): its convention, and for each "
        "Kinect joint its source joints and weights");
  m.def("import_corpus", &import_recordings, py::arg("inputs"), py::arg("output"), py::kw_only(),
        py::arg("fps_in") = py::none(), py::arg("fps") = 30.0, py::arg("skeleton") = "kinect25",
        py::arg("joint_map") = py::none(), py::arg("units") = "cm", py::arg("keep_height") = false,
        py::arg("val_fraction") = 0.1, py::arg("split") = "auto", py::arg("seed") = 1, py::arg("couples") = false,
        py::arg("couple_offset") = kDefaultCoupleOffset, py::arg("pair_map") = py::none(), py::arg("force") = false,
        "chor import: recordings to a corpus folder, with its flags' names and defaults; corpus.json as a dict");
}

}  // namespace chor::python

// chor.load, chor.Model and chor.evaluate: trained runs from Python, danced
// by the library's Generator with chor generate's settings, names and defaults
// (generate::verb_settings, generate::set_option). Generation runs without
// the GIL; its frames come back as arrays over the clips' own buffers.
#include <filesystem>
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "common/errors.hpp"
#include "eval/evaluate.hpp"
#include "generate/generate.hpp"
#include "generate/partner.hpp"
#include "model/model.hpp"
#include "python/arrays.hpp"
#include "python/bindings.hpp"

namespace chor::python {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using ModelPtr = std::shared_ptr<model::Model>;

std::string kind_of(const model::Model& m) { return m.partner ? "partner" : m.vocabulary ? "vocabulary" : "solo"; }

// chor generate's settings with the keyword arguments over them, checked as the verb checks its flags.
generate::Settings settings_of(long frames, int variations, std::uint64_t seed, const py::kwargs& settings) {
  generate::Settings s = generate::verb_settings();
  s.frames = frames;
  s.variations = variations;
  s.seed = seed;
  for (const auto& [key, value] : settings) {
    const std::string name = py::str(key);
    generate::set_option(s, name, to_json_value(value, name));
  }
  return s;
}

// A prime (or leader) on the model's skeleton and rate: a chor.Clip is put
// there as chor generate puts a file (retargeted by joint_map or its names,
// resampled); an array is the model's skeleton at its rate already.
Clip phrase_of(const model::Model& model, const py::handle& phrase, const std::string& argument,
               const py::object& joint_map) {
  const ImportOptions options = import_options(py::none(), "cm", joint_map, false);
  if (py::isinstance<PyClip>(phrase)) return generate::conform_prime(model, *phrase.cast<PyClip&>().clip, options);
  return generate::conform_prime(model, clip_of(phrase, model.skeleton, model.fps, argument, argument), options);
}

// A follower's first frames: `start` on the model's skeleton, or by default (None) the leader's
// first second turned to face it, as chor generate --partner-of starts it.
Clip partner_start(const model::Model& model, const Clip& leader, const py::object& start,
                   const py::object& joint_map) {
  if (!start.is_none()) return phrase_of(model, start, "start", joint_map);
  return generate::facing_start(leader, static_cast<std::size_t>(generate::kPartnerStartSeconds * model.fps));
}

// Stream k's clip as (frames, joints, 3), or all of them as (variations, frames, joints, 3).
py::array_t<float> dance_arrays(std::vector<Clip>&& clips) {
  const auto frames = static_cast<py::ssize_t>(clips.front().frames());
  const auto joints = static_cast<py::ssize_t>(clips.front().joints());
  if (clips.size() == 1) return array_owning(std::move(clips.front().positions), {frames, joints, 3});
  std::vector<float> all;
  all.reserve(clips.size() * clips.front().positions.size());
  for (const Clip& c : clips) all.insert(all.end(), c.positions.begin(), c.positions.end());
  return array_owning(std::move(all), {static_cast<py::ssize_t>(clips.size()), frames, joints, 3});
}

// progress(done, total) from the generating thread, with the GIL held; an exception it raises stops the generation.
generate::Progress progress_of(const py::object& progress) {
  if (progress.is_none()) return {};
  return [progress](long done, long total) {
    py::gil_scoped_acquire gil;
    progress(done, total);
  };
}

py::array_t<float> generate_from(const ModelPtr& m, const py::handle& prime, long frames, int variations,
                                 std::uint64_t seed, const py::object& joint_map, const py::object& progress,
                                 const py::kwargs& settings) {
  const generate::Settings s = settings_of(frames, variations, seed, settings);
  s.validate();
  const Clip phrase = phrase_of(*m, prime, "prime", joint_map);
  std::vector<Clip> clips;
  {
    py::gil_scoped_release released;
    clips = generate::continuations(*m, phrase, s, progress_of(progress));
  }
  return dance_arrays(std::move(clips));
}

py::array_t<float> partner_from(const ModelPtr& m, const py::handle& leader, int variations, std::uint64_t seed,
                                const py::object& start, const py::object& joint_map, const py::object& progress,
                                const py::kwargs& settings) {
  const generate::Settings s = settings_of(1, variations, seed, settings);
  s.validate();
  const Clip lead = phrase_of(*m, leader, "leader", joint_map);
  const Clip first = partner_start(*m, lead, start, joint_map);
  std::vector<Clip> clips;
  {
    py::gil_scoped_release released;
    clips = generate::partners(*m, lead, first, s, progress_of(progress));
  }
  return dance_arrays(std::move(clips));
}

// model.stream(prime): frame after frame, (joints, 3), or (variations, joints, 3); endless when frames is 0.
// A partner model's stream (model.stream(leader)) starts with its start's frames, so that frame t
// is the leader's frame t, and ends with the leader's last unless extend_leader gives it more.
class FrameStream {
 public:
  FrameStream(ModelPtr model, Clip prime, const generate::Settings& settings, std::optional<Clip> leader = {})
      : model_(std::move(model)), prime_(std::move(prime)), leader_(std::move(leader)), frames_(settings.frames),
        generator_(std::make_unique<generate::Generator>(*model_, prime_, settings, leader_ ? &*leader_ : nullptr)) {}

  py::array_t<float> next() {
    const std::size_t values = model_->skeleton.size() * 3;
    const int streams = generator_->streams();
    std::vector<float> frame;
    if (leader_ && shown_start_ < prime_.frames()) {  // the partner's start, the same in every stream
      for (int k = 0; k < streams; ++k) frame.insert(frame.end(), prime_.frame(shown_start_), prime_.frame(shown_start_) + values);
      ++shown_start_;
    } else {
      if (frames_ > 0 && generator_->frames_generated() >= frames_) throw py::stop_iteration();
      if (leader_ && generator_->frames_left() == 0) throw py::stop_iteration();
      py::gil_scoped_release released;
      frame = generator_->next();
    }
    const auto joints = static_cast<py::ssize_t>(model_->skeleton.size());
    if (streams == 1) return array_owning(std::move(frame), {joints, 3});
    return array_owning(std::move(frame), {static_cast<py::ssize_t>(streams), joints, 3});
  }

  // One more leader frame (joints, 3), at the height the leader was given at: the partner dances on with it.
  void extend_leader(const py::handle& frame) {
    if (!leader_) throw ParameterError("extend_leader: a solo model's stream has no leader");
    const auto array = positions_argument(py::module_::import("numpy").attr("expand_dims")(frame, 0), "frame",
                                          model_->skeleton.size());
    generator_->extend_leader(array.data());
  }
  long frames_generated() const { return generator_->frames_generated(); }

 private:
  ModelPtr model_;
  Clip prime_;                 // a partner's: its start
  std::optional<Clip> leader_;
  long frames_;
  std::size_t shown_start_ = 0;
  std::unique_ptr<generate::Generator> generator_;  // reads model_, prime_ and leader_, held here as long
};

FrameStream stream_from(const ModelPtr& m, const py::handle& phrase, long frames, int variations, std::uint64_t seed,
                        const py::object& start, const py::object& joint_map, const py::kwargs& settings) {
  generate::Settings s = settings_of(frames, variations, seed, settings);
  if (frames < 0) throw ParameterError(fmt::format("frames: {} (0: stream until stopped, or more)", frames));
  generate::Settings checked = s;
  checked.frames = 1;  // an endless stream's other settings are checked as for a clip
  checked.validate();
  if (!m->partner) {
    if (!start.is_none()) throw ParameterError("start: a partner model's follower's first frames; this is a solo model");
    return FrameStream(m, phrase_of(*m, phrase, "prime", joint_map), s);
  }
  Clip leader = phrase_of(*m, phrase, "leader", joint_map);
  Clip first = partner_start(*m, leader, start, joint_map);
  if (first.frames() >= leader.frames())
    throw ParameterError(fmt::format("start: its {} frames are not shorter than the leader's {}", first.frames(),
                                     leader.frames()));
  return FrameStream(m, std::move(first), s, std::move(leader));
}

void bind_model(py::module_& m) {
  py::class_<model::Model, std::shared_ptr<model::Model>>(m, "Model", "A trained run (chor train's folder)")
      .def_property_readonly("run", [](const model::Model& x) { return x.run; })
      .def_property_readonly("kind", &kind_of, "solo, partner or vocabulary")
      .def_property_readonly("checkpoint", [](const model::Model& x) { return x.checkpoint; })
      .def_property_readonly("step", [](const model::Model& x) { return x.network.step; })
      .def_property_readonly("skeleton", [](const model::Model& x) { return x.skeleton; })
      .def_property_readonly("skeleton_name", [](const model::Model& x) { return x.skeleton_name; })
      .def_property_readonly("fps", [](const model::Model& x) { return x.fps; })
      .def_property_readonly("coordinates", [](const model::Model& x) { return to_string(x.coords); })
      .def_property_readonly("config", [](const model::Model& x) { return to_python(x.network.config); },
                             "config.json as a dict")
      .def("generate", &generate_from, py::arg("prime"), py::arg("frames") = 300, py::arg("variations") = 1,
           py::arg("seed") = 1, py::kw_only(), py::arg("joint_map") = py::none(), py::arg("progress") = py::none())
      .def("partner_of", &partner_from, py::arg("leader"), py::arg("variations") = 1, py::arg("seed") = 1,
           py::kw_only(), py::arg("start") = py::none(), py::arg("joint_map") = py::none(),
           py::arg("progress") = py::none())
      .def("stream", &stream_from, py::arg("phrase"), py::arg("frames") = 0, py::arg("variations") = 1,
           py::arg("seed") = 1, py::kw_only(), py::arg("start") = py::none(), py::arg("joint_map") = py::none(),
           "A solo model continues the phrase frame by frame; a partner model dances beside it as its leader")
      .def("__repr__", [](const model::Model& x) {
        return fmt::format("chor.Model('{}', {}, {} at {:g} fps, {} checkpoint step {})", x.run.string(), kind_of(x),
                           x.skeleton_name, x.fps, x.checkpoint, x.network.step);
      });
  py::class_<FrameStream>(m, "FrameStream", "model.stream(prime)'s frames, one a next()")
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", &FrameStream::next)
      .def("extend_leader", &FrameStream::extend_leader, py::arg("frame"),
           "A partner's leader one frame (joints, 3) longer, as it comes")
      .def_property_readonly("frames_generated", &FrameStream::frames_generated);
}

py::object evaluate_run(const fs::path& run, const fs::path& corpus, const py::object& baseline, int primes,
                        double prime_seconds, double seconds, int variations, std::uint64_t seed,
                        const py::kwargs& settings) {
  eval::Settings e;
  e.primes = primes;
  e.prime_seconds = prime_seconds;
  e.seconds = seconds;
  e.generation = settings_of(1, variations, seed, settings);
  eval::Inputs in{run, corpus, baseline.is_none() ? std::nullopt : std::optional<fs::path>(baseline.cast<fs::path>())};
  json report;
  {
    py::gil_scoped_release released;
    report = eval::to_json(eval::evaluate(in, e));
  }
  return to_python(report);
}

}  // namespace

void bind_models(py::module_& m) {
  bind_model(m);
  m.def(
      "load",
      [](const fs::path& run, const std::string& checkpoint) {
        return std::make_shared<model::Model>(model::load_run(run, checkpoint));
      },
      py::arg("run"), py::arg("checkpoint") = "best", "A run folder's model: best checkpoint (or latest)");
  m.def("evaluate", &evaluate_run, py::arg("run"), py::arg("corpus"), py::kw_only(), py::arg("baseline") = py::none(),
        py::arg("primes") = 3, py::arg("prime_seconds") = 3.0, py::arg("seconds") = 60.0, py::arg("variations") = 3,
        py::arg("seed") = 1, "chor eval's report as a dict");
}

}  // namespace chor::python

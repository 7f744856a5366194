#include "generate/generate.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/splitmix.hpp"
#include "common/text.hpp"
#include "common/json_field.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"
#include "motion/couple_clip.hpp"
#include "motion/floor.hpp"
#include "motion/resample.hpp"
#include "motion/retarget.hpp"
#include "nn/lstm_kernels.hpp"

namespace chor::generate {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Frames the network reads at once while priming: bounds the activations a
// long prime needs (the paper's model: ~120 kB a frame).
constexpr int kPrimeChunk = 256;

std::string where(const Clip& clip) { return clip.source.path.empty() ? clip.name : clip.source.path; }

// `clip` moved down by `floor`, onto y = 0.
Clip on_floor(const Clip& clip, double floor) {
  Clip floored = clip;
  raise(floored, -floor);
  return floored;
}

template <typename V>
void repeat_rows(const V* row, std::size_t size, int times, std::vector<V>& out) {
  out.resize(size * static_cast<std::size_t>(times));
  for (int k = 0; k < times; ++k) std::copy(row, row + size, out.begin() + static_cast<std::ptrdiff_t>(k * size));
}

}  // namespace

Clip conform_prime(const model::Model& model, Clip clip, const ImportOptions& options) {
  const std::string file = where(clip);
  if (!clip.skeleton.same_joints(model.skeleton)) {
    if (!model.skeleton.same_joints(kinect25_skeleton()))
      throw InputError(file, 0, "skeleton",
                       fmt::format("the prime's {} joints are not the model's {} ({} skeleton of {}){}", clip.joints(),
                                   model.skeleton.size(), model.skeleton_name, model.run.string(),
                                   is_couple(model.skeleton) ? ": a model of both dancers continues a couple, give "
                                                               "the other dancer with --prime-partner FILE"
                                                             : ""));
    const MapChoice map = kinect25_map_of(clip, options);  // its errors name the file and say what to give
    try {
      clip = retarget(clip, kinect25_skeleton(), map.map);
    } catch (const InputError& e) {
      throw InputError(file, 0, "skeleton",
                       fmt::format("cannot be put on the model's kinect25 skeleton ({}); give --joint-map FILE.json",
                                   e.what()));
    }
  }
  clip = resample(clip, model.fps);
  if (clip.frames() < kMinPrimeFrames)
    throw InputError(file, 0, "",
                     fmt::format("the prime has {} frame(s) at the model's {} fps; generation needs at least {}",
                                 clip.frames(), model.fps, kMinPrimeFrames));
  clip.skeleton = model.skeleton;  // the same joints; the model's rest offsets, for export
  return clip;
}

Clip read_prime(const model::Model& model, const fs::path& file, const FrameRange& range, const ImportOptions& options) {
  Clip clip = read_motion_file(file, options);
  const std::size_t end = range.end.value_or(clip.frames());
  if (range.begin >= end || end > clip.frames())
    throw ParameterError(fmt::format("{}: frames {}-{} are not within the file's {} frames (0-{})",
                                     file.string(), range.begin, end, clip.frames(), clip.frames()));
  return conform_prime(model, slice_frames(clip, range.begin, end), options);
}

ImportOptions import_options(const PhraseSource& phrase) {
  ImportOptions o;
  for (const std::string& f : phrase.fps_in) o.fps_in.push_back(parse_fps_override(f));
  if (!phrase.joint_map.empty()) o.joint_map = load_joint_map(phrase.joint_map);
  o.metres_per_unit = chor::metres_per_unit(phrase.units);
  o.keep_height = phrase.keep_height;
  return o;
}

std::string precision_used(const model::Model& model, bool bf16) {
  return nn::precision_name(nn::precision_available(model.network.layout, precision_asked(bf16)));
}

std::uint64_t variation_seed(std::uint64_t seed, int variation) {
  // splitmix64's finalizer: nearby seeds give unrelated streams.
  return splitmix64_mix(splitmix64_mix(seed) + kSplitmixGamma * static_cast<std::uint64_t>(variation + 1));
}

Generator::Generator(const model::Model& model, const Clip& prime, const Settings& settings, const Clip* leader,
                     const ScoreCodes* codes)
    : model_(model), codec_(model.coords, model.skeleton, (model.run / "config.json").string()),
      sampling_(settings.sampling), sigma_scale_(settings.sampling.sigma_scale), streams_(settings.variations),
      width_(model.network.layout.config.input), values_(static_cast<int>(model.skeleton.size() * 3)),
      read_(model.network.layout.config.read_width()), prime_frames_(prime.frames()),
      lift_m_(floor_height(prime).value_or(0)),
      packed_(model.network.layout, model.network.params.data(), precision_asked(settings.bf16)) {
  const nn::SamplingControls& sampling = settings.sampling;
  if (model.vocabulary && !codes)
    throw ParameterError(fmt::format("--model {}: is a movement vocabulary (chor train --vocabulary), whose decoder "
                                     "dances from phrase codes (chor compose): generation takes a solo or partner model",
                                     model.run.string()));
  if (streams_ < 1) throw ParameterError("generation needs at least one stream");
  if (!prime.skeleton.same_joints(model.skeleton) || prime.frames() < (codes ? 1 : kMinPrimeFrames))
    throw std::invalid_argument("Generator: the prime must be on the model's skeleton, 2 frames or more (conform_prime)");
  const Clip floored = on_floor(prime, lift_m_);  // what the network reads, and the filters and coupling see
  if (leader) leader_ = std::make_unique<Clip>(on_floor(*leader, lift_m_));
  coupling_ = coupling_of(model, codec_, floored, settings, leader_.get(), codes);
  for (int k = 0; k < streams_; ++k) rngs_.emplace_back(variation_seed(settings.seed, k));
  if (sampling.noise_frames > 0)
    for (int k = 0; k < streams_; ++k) noise_.emplace_back(width_, sampling.noise_frames, rngs_[k]);
  if (sampling.noise_frames > 0 && sampling.blend_frames > 0) blend_.assign(streams_, {width_, sampling.blend_frames});
  draw_.resize(width_);
  model_frame_.resize(read_);  // a partner's leader after its own values
  // Rotation frames are posed on the prime's body (InputError if a bone of
  // it is too short to solve); other frames have none.
  body_ = codec_.body_of(floored, where(prime));
  // Frames are decoded from the stream's previous root and heading: the prime's last.
  streams_state_.assign(streams_, codec_.last_state(floored, body_));
  before_state_ = streams_state_;
  frame_.resize(static_cast<std::size_t>(streams_) * values_);
  lifted_.resize(frame_.size());
  settle_ = settle_filters(model, floored, settings, streams_);
  prime_network(floored);
}

// The network reads the prime but its last frame in one stream; every stream
// then starts from that state, with the last frame to read next.
void Generator::prime_network(const Clip& prime) {
  const auto& mean = model_.normalization.mean;
  const auto& spread = model_.normalization.std;
  const int frames = static_cast<int>(prime.frames());
  const std::vector<float> own = codec_.encode_clip(prime);
  const std::size_t c = static_cast<std::size_t>(codec_.width());
  std::vector<float> x(static_cast<std::size_t>(frames) * read_);
  for (int t = 0; t < frames; ++t) {
    float* row = x.data() + static_cast<std::size_t>(t) * read_;
    std::copy_n(own.data() + static_cast<std::size_t>(t) * c, c, row);
    coupling_->prime_row(static_cast<std::size_t>(t), prime.frame(t), row);
  }
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = (x[i] - mean[i % read_]) / spread[i % read_];
  nn::ModelWorkspace<float> ws;
  nn::RecurrentState<float> one;
  for (int start = 0, steps = 0; start < frames - 1; start += steps) {
    steps = std::min(kPrimeChunk, frames - 1 - start);
    nn::model_forward(packed_, x.data() + static_cast<std::size_t>(start) * read_, steps, 1, ws, &one);
  }
  repeat_rows(x.data() + static_cast<std::size_t>(frames - 1) * read_, read_, streams_, current_);
  state_.h.resize(one.h.size());
  state_.c.resize(one.c.size());
  for (std::size_t l = 0; l < one.h.size(); ++l) {
    repeat_rows(one.h[l].data(), one.h[l].size(), streams_, state_.h[l]);
    repeat_rows(one.c[l].data(), one.c[l].size(), streams_, state_.c[l]);
  }
}

void Generator::sample(int b, std::size_t outputs) {
  const nn::ModelLayout& L = model_.network.layout;
  if (noise_.empty()) {
    nn::sample_frame(L.head, ws_.z.data() + b * outputs, sampling_, rngs_[b], draw_.data());
  } else {
    noise_[b].advance(rngs_[b]);
    nn::sample_frame(L.head, ws_.z.data() + b * outputs, sampling_, noise_[b], draw_.data(),
                     blend_.empty() ? nullptr : &blend_[b]);
  }
  float* x = current_.data() + static_cast<std::size_t>(b) * read_;
  for (int d = 0; d < width_; ++d) {
    // A delta model's sample is the motion from the current frame.
    x[d] = L.config.delta ? x[d] + draw_[d] : draw_[d];
    model_frame_[d] = x[d] * model_.normalization.std[d] + model_.normalization.mean[d];
  }
}

void Generator::reread_leader(std::size_t now) {
  const auto& mean = model_.normalization.mean;
  const auto& spread = model_.normalization.std;
  float* f = model_frame_.data();
  for (int b = 0; b < streams_; ++b) {
    float* x = current_.data() + static_cast<std::size_t>(b) * read_;
    if (coupling_->read_leader(now, frame_.data() + static_cast<std::size_t>(b) * values_, f))
      for (int d = width_; d < read_; ++d) x[d] = (f[d] - mean[d]) / spread[d];
  }
}

void Generator::extend_leader(const float* frame) {
  if (!leader_) throw std::logic_error("Generator::extend_leader: a solo model has no leader");
  const std::size_t values = leader_->joints() * 3;
  for (std::size_t i = 0; i < values; ++i)
    leader_->positions.push_back(i % 3 == 1 ? static_cast<float>(frame[i] - lift_m_) : frame[i]);  // as on_floor
  // The next frame's time: its rows read the leader there, which the last step found missing if it is this
  // frame. They read it now, as they would have had the whole leader been given (the follower's frames as
  // they settled).
  const std::size_t now = prime_frames_ + static_cast<std::size_t>(generated_) - leader_dropped_;
  if (generated_ > 0 && now + 1 == leader_->frames()) reread_leader(now);
  // Let go of what the partner has danced past, but kLeaderKept frames, once there are twice that many.
  if (model_.partner->leader_zeroed || now < 2 * kLeaderKept) return;
  const std::size_t drop = now - kLeaderKept;
  leader_->positions.erase(leader_->positions.begin(), leader_->positions.begin() + static_cast<std::ptrdiff_t>(drop * values));
  leader_dropped_ += drop;
}

void Generator::observe(const float* frame, double follow) {
  if (leader_) throw std::logic_error("Generator::observe: a partner model reads its leader, not a dancer beside it");
  if (generated_ == 0) throw std::logic_error("Generator::observe: the stream has no frame of its own yet");
  const auto& mean = model_.normalization.mean;
  const auto& spread = model_.normalization.std;
  const float w = static_cast<float>(std::clamp(follow, 0.0, 1.0));
  float* f = model_frame_.data();
  for (int b = 0; b < streams_; ++b) {
    float* out = frame_.data() + static_cast<std::size_t>(b) * values_;
    for (int i = 0; i < values_; ++i) {
      const float seen = i % 3 == 1 ? static_cast<float>(frame[i] - lift_m_) : frame[i];  // as on_floor
      out[i] += w * (seen - out[i]);
    }
    StreamState& stream = streams_state_[b];
    stream = before_state_[b];
    codec_.encode(out, stream, f);
    float* x = current_.data() + static_cast<std::size_t>(b) * read_;
    for (int d = 0; d < width_; ++d) x[d] = (f[d] - mean[d]) / spread[d];
  }
  for (std::size_t i = 0; i < frame_.size(); ++i)
    lifted_[i] = i % 3 == 1 ? static_cast<float>(frame_[i] + lift_m_) : frame_[i];
}

const std::vector<float>& Generator::next() {
  if (frames_left() == 0) throw std::logic_error("Generator: the partner has danced to the leader's last frame");
  // Every stream reads its latest frame; the head gives the distribution of the next.
  nn::model_forward(packed_, current_.data(), 1, streams_, ws_, &state_);
  const auto& mean = model_.normalization.mean;
  const auto& spread = model_.normalization.std;
  float* f = model_frame_.data();
  if (!sampling_.sigma_schedule.empty())
    sampling_.sigma_scale =
        sigma_scale_ * nn::sigma_factor_at(sampling_.sigma_schedule, generated_ / model_.fps, sampling_.sigma_repeat);
  // The time of the frames drawn, in the leader's frames as held (the first let go of are not).
  const std::size_t now = prime_frames_ + static_cast<std::size_t>(generated_) - leader_dropped_;
  for (int b = 0; b < streams_; ++b) {
    sample(b, model_.network.layout.head.outputs());
    float* x = current_.data() + static_cast<std::size_t>(b) * read_;
    float* out = frame_.data() + static_cast<std::size_t>(b) * values_;
    StreamState& stream = streams_state_[b];
    const StreamState before = stream;
    before_state_[b] = before;
    const bool pulled = coupling_->pull(now, b, before, f);
    codec_.decode(f, body_, stream, out);
    // The network reads the frame as settled, so its next step starts on the skeleton and the floor.
    for (const auto& filter : settle_) filter->apply(b, out);
    const bool touched = coupling_->touch(now, b, out);
    if (!settle_.empty() || pulled || touched) {
      stream = before;
      codec_.encode(out, stream, f);
      coupling_->reencoded(now, out, f);
      for (int d = 0; d < width_; ++d) x[d] = (f[d] - mean[d]) / spread[d];
    }
    // The leader's next frame, from where this frame put the follower (none after the leader's last).
    if (coupling_->read_leader(now + 1, out, f))
      for (int d = width_; d < read_; ++d) x[d] = (f[d] - mean[d]) / spread[d];
  }
  ++generated_;
  for (std::size_t i = 0; i < frame_.size(); ++i)
    lifted_[i] = i % 3 == 1 ? static_cast<float>(frame_[i] + lift_m_) : frame_[i];  // as motion/floor's raise
  return lifted_;
}

std::vector<Clip> generated_clips(const model::Model& model, const std::string& name, int variations, const Clip* start,
                                  std::size_t frames) {
  std::vector<Clip> clips(variations);
  for (int k = 0; k < variations; ++k) {
    Clip& c = clips[k];
    c.name = fmt::format("{}{}", name, k + 1);
    c.skeleton = model.skeleton;
    c.fps = model.fps;
    c.source = {model.run.string(), "generated", model.fps, 0};
    c.positions.reserve(frames * model.skeleton.size() * 3);
    if (start) c.positions = start->positions;
  }
  return clips;
}

void generate_into(Generator& generator, long frames, std::vector<Clip>& clips, const Progress& progress) {
  for (long t = 0; t < frames; ++t) {
    const std::vector<float>& f = generator.next();
    for (std::size_t k = 0; k < clips.size(); ++k) {
      const std::size_t values = clips[k].joints() * 3;
      const auto begin = f.begin() + static_cast<std::ptrdiff_t>(k * values);
      clips[k].positions.insert(clips[k].positions.end(), begin, begin + static_cast<std::ptrdiff_t>(values));
    }
    if (progress) progress(t + 1, frames);
  }
}

std::vector<Clip> continuations(const model::Model& model, const Clip& prime, const Settings& settings,
                                const Progress& progress) {
  settings.validate();
  if (model.partner)
    throw ParameterError(fmt::format("{} is a partner model: it dances with a leader (--partner-of FILE), it does not "
                                     "continue a phrase (--prime)",
                                     model.run.string()));
  Generator generator(model, prime, settings);  // the frames come out at the prime's height
  const std::size_t frames = static_cast<std::size_t>(settings.frames) + (settings.include_prime ? prime.frames() : 0);
  std::vector<Clip> clips = generated_clips(model, prime.name + "-var", settings.variations,
                                            settings.include_prime ? &prime : nullptr, frames);
  generate_into(generator, settings.frames, clips, progress);
  return clips;
}

}  // namespace chor::generate

// Generation: a trained run is primed with a movement phrase (the network
// reads it to warm its state), then continues it frame by frame, sampling the
// MDN and feeding each sample back, in K streams (variations) at once.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "generate/coupling.hpp"
#include "generate/frame_filters.hpp"
#include "generate/settings.hpp"
#include "model/model.hpp"
#include "motion/clip.hpp"
#include "motion/coordinates.hpp"
#include "motion/corpus.hpp"
#include "motion/import.hpp"
#include "nn/model.hpp"
#include "nn/packed_model.hpp"

namespace chor::generate {

// The fewest prime frames accepted: a phrase, not a pose.
constexpr std::size_t kMinPrimeFrames = 2;
// A streamed leader's frames kept behind the partner (Generator::extend_leader): 20 s at 30 fps.
constexpr std::size_t kLeaderKept = 600;

// A recording brought to the model's skeleton and rate, as chor import does
// (retargeted onto Kinect25 by `options.joint_map` or the naming convention its joints fit, resampled).
// `range` [begin, end) is in the file's own frames. Throws InputError for a
// skeleton the model cannot read or a phrase under kMinPrimeFrames, and
// ParameterError for a range outside the file.
struct FrameRange {
  std::size_t begin = 0;
  std::optional<std::size_t> end;  // none: to the end of the file
};
Clip read_prime(const model::Model& model, const std::filesystem::path& file, const FrameRange& range,
                const ImportOptions& options);

// A phrase as the user gave it (file, range, import flags): enough to read it again.
struct PhraseSource {
  std::filesystem::path file;
  FrameRange range;
  std::vector<std::string> fps_in;  // as chor import's --fps-in: N or PATTERN=N
  std::string units = "cm";         // BVH length unit
  std::filesystem::path joint_map;  // empty: the naming convention the joints fit
  bool keep_height = false;         // --keep-height: the file's own heights, not stood on the floor
};
// ParameterError for a bad rate or unit, InputError for an unreadable joint map.
ImportOptions import_options(const PhraseSource& phrase);
// The same for a clip already read.
Clip conform_prime(const model::Model& model, Clip clip, const ImportOptions& options);

// What the manifests record of a generation beside its Settings (settings.hpp):
// the precision the products ran in here ("bf16" where asked and available, else "f32").
std::string precision_used(const model::Model& model, bool bf16);
inline nn::Precision precision_asked(bool bf16) { return bf16 ? nn::Precision::BFloat16 : nn::Precision::Float32; }

// The seed of variation k's sampler: the same (seed, k) always draws the same numbers.
std::uint64_t variation_seed(std::uint64_t seed, int variation);

// K streams continuing one prime. The network reads the prime (but its last
// frame) once and its state is copied to every stream; each step then runs
// the K streams in one forward pass over their latest frames, samples the MDN
// for each, decodes the samples, pulls them as the model's coupling asks
// (coupling.hpp), settles them (frame_filters.hpp) and feeds them back.
// Nothing is allocated per frame after the first.
//
// A partner model's generator (Model::partner) also reads `leader` (see
// coupling.hpp): it dances the follower up to the leader's last frame,
// frames_left() more. std::invalid_argument for a partner model without a
// leader, a solo model with one, or a leader not longer than the prime.
//
// The model dances on the floor it learnt (issue 29): the prime and the
// leader are given at their own heights, the Generator reads them stood on
// the floor by one amount, the prime's floor_height (motion/floor.hpp; a
// partner's start's, so that the leader's later frames do not change what it
// dances), and every frame it hands out is lifted back by it.
class Generator {
 public:
  // Streams: settings.variations, drawn from settings.seed; settings.frames and include_prime are the caller's.
  // A vocabulary's generator dances `codes` (compose.hpp) from a prime of one frame or more, and no other does.
  Generator(const model::Model& model, const Clip& prime, const Settings& settings, const Clip* leader = nullptr,
            const ScoreCodes* codes = nullptr);

  // The next frame of every stream, [streams][joints * 3] in metres, at the prime's height.
  const std::vector<float>& next();
  // How far the frames are lifted from the floor the model dances on: the prime's floor height (0 without feet).
  double lift_m() const { return lift_m_; }

  int streams() const { return streams_; }
  long frames_generated() const { return generated_; }
  // Frames a partner can still dance (the leader's frames after them); -1: no limit (a solo model).
  long frames_left() const { return coupling_->frames_left(generated_ - static_cast<long>(leader_dropped_)); }
  // A partner's leader one frame longer (chor live: the leader comes as it
  // dances): `frame` [joints * 3] at the prime's height, as the leader given
  // was. Frames the partner has danced past are let go now and then, so a
  // leader streamed for hours holds kLeaderKept frames or so, not all of
  // them (never for baseline 1, whose anchor is the first frame). std::logic_error
  // for a solo model.
  void extend_leader(const float* frame);
  // The leader's frames held now (a streamed leader's are let go of behind the partner).
  std::size_t leader_frames_held() const { return leader_ ? leader_->frames() : 0; }
  // A solo model danced beside someone (chor live --mode shadow): every
  // stream's latest frame becomes `follow` (0-1) of the way to `frame`
  // [joints * 3] (at the prime's height), as if it had been drawn so; the
  // next frame is drawn from there. Called after next(), never before the
  // first: std::logic_error then, or for a partner model.
  void observe(const float* frame, double follow);

 private:
  void prime_network(const Clip& prime);
  // Stream b's next model frame drawn from the head: normalized into its
  // current row's own values, and unnormalized into model_frame_.
  void sample(int b, std::size_t outputs);
  // Every stream's next row reads the leader's frame `now` (from the stream's latest frame).
  void reread_leader(std::size_t now);

  const model::Model& model_;
  FrameCodec codec_;               // the model's frames, both ways
  nn::SamplingControls sampling_;  // its sigma_scale follows the schedule, frame by frame
  double sigma_scale_;             // the scale asked for, before the schedule
  int streams_, width_, values_;   // streams; values in a model frame; positions in a frame (joints * 3)
  int read_;                       // values the network reads a frame: width_, and a partner's leader after them
  std::size_t prime_frames_ = 0;
  double lift_m_;                  // the prime's floor height: frames_ + this are handed out
  std::unique_ptr<Clip> leader_;   // a partner's leader stood on the prime's floor, or none (the coupling reads it)
  std::size_t leader_dropped_ = 0;  // the leader's first frames let go (extend_leader): the coupling's times are less these
  std::unique_ptr<Coupling> coupling_;  // to a partner's leader, or none (a solo model's)
  std::vector<std::unique_ptr<FrameFilter>> settle_;  // run in order on every decoded frame
  std::vector<std::mt19937_64> rngs_;
  std::vector<nn::SamplingNoise> noise_;  // per stream, with sampling.noise_frames > 0
  std::vector<nn::ComponentBlend> blend_; // per stream, with noise_ and sampling.blend_frames > 0
  nn::PackedModel packed_;         // the model's weights packed once for every frame
  nn::ModelWorkspace<float> ws_;
  nn::RecurrentState<float> state_;
  std::vector<float> current_;     // [streams, read] the latest model frame of each stream, normalized
  std::vector<float> draw_;        // [width] one sample of the MDN
  std::vector<float> frame_;       // [streams, values] the latest frames in metres, on the floor
  std::vector<float> lifted_;      // frame_ at the prime's height: what next() hands out
  std::vector<float> model_frame_; // [read] one frame in the model's coordinates, unnormalized
  std::vector<Vec3> body_;         // rotations: the prime's rest offsets at its bone lengths, decoded on
  std::vector<StreamState> streams_state_;  // per stream: the root and heading its next frame moves from
  std::vector<StreamState> before_state_;   // per stream: those its latest frame moved from (observe re-encodes it)
  long generated_ = 0;
};

// Told after every generated frame (frames done, frames in all); it may throw
// to stop the generation (chor studio's jobs are cancelled so).
using Progress = std::function<void(long done, long total)>;

// K empty clips of the model's, named NAME1 ... NAMEK, each starting with
// `start`'s frames if given, with room for `frames` frames.
std::vector<Clip> generated_clips(const model::Model& model, const std::string& name, int variations, const Clip* start,
                                  std::size_t frames);
// `frames` more frames of the generator's streams, stream k's onto clips[k].
void generate_into(Generator& generator, long frames, std::vector<Clip>& clips, const Progress& progress);

// K clips continuing `prime` by settings.frames frames each (named
// NAME-var1 ... NAME-varK after the prime), on the model's skeleton and rate.
// ParameterError for a partner model, which dances with a leader (partner.hpp).
std::vector<Clip> continuations(const model::Model& model, const Clip& prime, const Settings& settings,
                                const Progress& progress = {});

}  // namespace chor::generate

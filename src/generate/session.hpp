// Collaborative choreography (the paper's "use as an artist's tool"): a
// session folder holds a piece built in turns, the artist's phrases A1, A2, ...
// and the model's continuations B1, B2, ... (each optionally several
// variations to choose from), with every part's provenance so that it can be
// reproduced. Three modes:
//   alternating:      the piece is A1 B1 A2 B2 ...; B_i continues all of it so far.
//   reinterpretation: the artist reinterprets B_i as A_{i+1}; B_{i+1} continues
//                     A_{i+1} alone; the export is A1 A2 ... and B1 B2 ....
//   duet:             (a partner model, issue 16) B_i dances with A_i over the
//                     same frames (partner.hpp's partners, A_i leading), so it
//                     has A_i's frame count; the export is the leader A1 A2 ...
//                     and the partner B1 B2 ..., apart and as one couple.
//                     B1 starts facing A1 (facing_start); B_i after it starts
//                     with B_{i-1}'s last second, standing to A_i's first frame
//                     as it stood to A_{i-1}'s last (continuing_start: A_i may
//                     be recorded elsewhere in the room). A partner's first
//                     frames are its start, so that second shows twice in the
//                     partner's export, moved: the network reads it first.
// On disk: session.json (written last, atomically) and parts/ID.json + .npy
// (chor clips on the model's skeleton and rate). A failed step leaves the
// previous session.json, so the session it describes, intact.
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "generate/generate.hpp"
#include "motion/clip.hpp"

namespace chor::generate {

enum class SessionMode { Alternating, Reinterpretation, Duet };
SessionMode parse_session_mode(const std::string& text);  // ParameterError naming --mode
std::string to_string(SessionMode mode);

// A duet partner's first frames: "facing" (facing_start on its leader) or
// the previous partner's id ("B1": continuing_start on its last frames), and how many.
struct PartnerStart {
  std::string from;
  std::size_t frames = 0;
  bool operator==(const PartnerStart&) const = default;
};

// What a model part was made with: regenerating from this gives its bytes.
struct GenerationRecord {
  std::string run, checkpoint;
  long step = 0;
  std::string parameters;              // FNV-1a 64 of the float32 parameters, hex
  std::vector<std::string> primed_by;  // the parts whose frames, in order, were the prime (a duet: the leader)
  std::size_t prime_frames = 0;
  std::optional<PartnerStart> partner_start;  // a duet's
  Settings settings;                   // frames, variations, seed, sampling, bf16
  int threads = 1;                     // OpenMP threads: the products' last bits depend on them
  std::string precision, kernels;      // "f32"|"bf16", "avx512"|"blas": as they ran
};

struct Candidate {
  std::string clip;  // relative to the session folder: parts/B1-var2.json
  int variation = 1;
  std::uint64_t sampler_seed = 0;
};

enum class PartKind { Human, Model };

struct Part {
  std::string id;  // "A1", "B1", "A2", ...
  PartKind kind = PartKind::Human;
  std::size_t frames = 0;
  std::string clip;                       // human: its clip file
  std::optional<PhraseSource> phrase;     // human
  std::vector<Candidate> candidates;      // model: one per variation
  int chosen = 1;                         // model: the variation in the piece (1-based)
  std::optional<GenerationRecord> generation;  // model
  Clip chosen_clip;                       // the frames in the piece

  const std::string& chosen_file() const { return kind == PartKind::Human ? clip : candidates[chosen - 1].clip; }
};

struct Session {
  std::filesystem::path dir;
  SessionMode mode = SessionMode::Alternating;
  std::string run, checkpoint;  // the model every B comes from
  double fps = 30;
  std::size_t joints = 0;
  std::vector<Part> parts;

  std::filesystem::path manifest() const { return dir / "session.json"; }
  // The id the next part must have ("A2" after B1), and whether it is the artist's.
  std::string next_id() const;
  bool next_is_human() const { return parts.size() % 2 == 0; }
};

// The part ids in their only order: A1 B1 A2 B2 ...
std::string part_id(std::size_t index);

// The parts a model part at `index` is primed with: the whole piece so far
// (alternating), or the artist's latest phrase alone (reinterpretation; a duet's leader).
std::vector<std::size_t> primer_indices(SessionMode mode, std::size_t index);

// How the duet's partner at `index` (a B) starts, from the parts before it:
// a second (kPartnerStartSeconds) at most, less than its leader's frames.
// ParameterError for a leader too short to dance beside (3 frames at least).
PartnerStart duet_start(const Session& session, std::size_t index);

// A new session in `dir` (which must hold none) starting from the artist's
// phrase, read onto the model's skeleton and rate. ParameterError naming
// --mode and --model for a partner model outside duet mode, or a solo one in it.
Session create_session(const std::filesystem::path& dir, const model::Model& model, SessionMode mode,
                       const PhraseSource& first);

// Reads and checks session.json and every chosen clip; InputError naming
// session.json and the field for anything that does not hold together.
Session load_session(const std::filesystem::path& dir);

// InputError naming session.json's model.run unless `model` makes the
// session's rate and skeleton, and is of its kind (a partner model for a duet,
// a solo model for the other modes).
void check_session_model(const Session& session, const model::Model& model);

// The session's model, checked against the session's rate, skeleton and kind.
model::Model load_session_model(const Session& session);

// The artist's next phrase (the session must be waiting for one).
void add_human(Session& session, const model::Model& model, const PhraseSource& phrase);

// The model's next part: settings.variations candidates, the first chosen.
// Primed with the whole piece so far (alternating) or the latest A (reinterpretation),
// or danced with the latest A (duet: settings.frames is not read, B is as long as its A).
// `progress` is told of every frame (see continuations).
void continue_model(Session& session, const model::Model& model, const Settings& settings, const Progress& progress = {});

// Puts variation `variation` (1-based) of model part `id` in the piece.
void choose(Session& session, const std::string& id, int variation);

// The clips an export writes, each with the parts it holds and their frames.
struct ExportedClip {
  Clip clip;  // "piece" (alternating), "human" and "model" (reinterpretation), "leader" and "partner" (duet)
  struct Segment {
    std::string id;
    std::size_t begin, end;
  };
  std::vector<Segment> segments;
};
std::vector<ExportedClip> export_piece(const Session& session);
// A duet's couple (couple_clip.hpp, "A:" the leader, "B:" the partner) of the
// pairs danced so far, from export_piece's clips: an A still waiting for its
// partner is left out. Empty before B1; std::logic_error for another mode.
std::optional<ExportedClip> export_couple(const Session& session, const std::vector<ExportedClip>& exported);

// Regenerates every model part from its provenance (and re-reads every human
// phrase whose file is still there) and compares the bytes.
struct ReplayResult {
  std::string id;
  enum Status { Matches, Differs, Unchecked } status = Matches;
  std::string detail;
};
std::vector<ReplayResult> replay_session(const Session& session, const model::Model& model);

// The JSON of a session (session.json's content; session_manifest.cpp, as load_session).
nlohmann::json session_to_json(const Session& session);

}  // namespace chor::generate

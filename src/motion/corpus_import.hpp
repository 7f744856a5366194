// chor import's whole job as one library call, which the CLI and chor's
// Python module both make: the motion files found in the inputs (or a couple
// pair map's), each imported onto one skeleton and rate (import.hpp,
// couple_import.hpp), named below its input folder, clips under 2 frames
// passed over, and one corpus built of them (corpus.hpp).
#pragma once
#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "motion/corpus.hpp"
#include "motion/couple_import.hpp"
#include "motion/import.hpp"

namespace chor {

struct CorpusSources {
  std::vector<std::string> inputs;  // files or folders (searched recursively); with a pair map, optional
  ImportOptions options;
  SplitOptions split;
  bool couples = false;             // pairs of files, each a dancer of one take, as couple clips
  int couple_offset = kDefaultCoupleOffset;
  std::filesystem::path pair_map;   // couples: {"pairs": [[A, B], ...]}; empty: paired by number
};

// ParameterError for no inputs, a negative rate, a split mode other than auto, clips or chunks, or a
// couple corpus split by chunks (it holds out whole takes).
void check_sources(const CorpusSources& sources);

// One clip as it was imported, told to the caller before the next is read.
struct ImportedClip {
  const Clip& clip;
  std::filesystem::path file;                   // its file (a couple's: dancer A's)
  std::optional<std::filesystem::path> partner;  // a couple's dancer B
  std::vector<MapChoice> maps;                  // the maps that put it on Kinect25 (no targets: none was needed)
  std::array<std::size_t, 2> dancer_frames{};   // a couple's partners' frames before alignment
  bool skipped = false;                         // fewer than 2 frames: left out of the corpus
};
using ImportListener = std::function<void(const ImportedClip&)>;

// The corpus of the sources' recordings (not yet saved: save_corpus). Throws
// ParameterError for bad sources or none found, InputError naming the file
// for one that cannot be read or mapped.
Corpus import_corpus(const CorpusSources& sources, const ImportListener& told = {});

// A clip's name in a corpus: the input folder's name and the path below it,
// without extension ("salsa/01"), so that clips of different folders differ;
// a file given by itself, its stem.
std::string corpus_clip_name(const std::filesystem::path& file, const std::vector<std::string>& inputs);

}  // namespace chor

// Importing couples (issue 16): two recordings of one take, one a dancer,
// found as a pair (by a numbering rule or a pair map file), each imported as
// chor import imports a file, then aligned in time and joined into one couple
// clip (motion/couple_clip.hpp: 2 x N joints, A's then B's).
//
// The CMU salsa takes are the model: file NN and file NN+15 are the two
// partners of one take, recorded together in one space at one rate, with
// equal frame counts.
#pragma once
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "motion/clip.hpp"
#include "motion/import.hpp"

namespace chor {

// The two files of one take: a is dancer A (the leader), b dancer B.
struct CouplePaths {
  std::filesystem::path a, b;
  bool operator==(const CouplePaths&) const = default;
};

inline constexpr int kDefaultCoupleOffset = 15;  // the CMU salsa numbering: NN and NN+15

// Pairs by number: files whose stems are integers ("01.bvh", "16.bvh"); file
// n pairs with the file numbered n + offset in the same folder and with the
// same extension; A is n, B is n + offset. Numbers are taken in increasing
// order, so a file that is already some file's B is not also an A. Returns
// the pairs sorted by folder, then A's number. Throws InputError naming the
// first unpaired file, field "couples", listing every file without a partner
// (non-numeric stems too) and saying that --pair-map can name the pairs; and
// ParameterError for an offset below 1.
std::vector<CouplePaths> pair_by_number(const std::vector<std::filesystem::path>& files,
                                        int offset = kDefaultCoupleOffset);

// A pair map file: {"pairs": [["01.bvh", "16.bvh"], ...]}, each pair [A, B],
// paths relative to the map file's folder (or absolute). Throws InputError
// naming the map file and the field ("pairs", "pairs[3]", "pairs[3][1]") for
// a file that is missing, a pair that is not two file names, the same file
// twice in one pair or in two pairs, or no pairs at all.
std::vector<CouplePaths> read_pair_map(const std::filesystem::path& map_file);

// The largest frame-count difference two partners may have and still be
// aligned by trimming the longer to the shorter: 2 frames or 1 %, whichever
// is more (recorders that start or stop a frame apart).
std::size_t couple_frame_tolerance(std::size_t frames_a, std::size_t frames_b);

// Two imported clips (on one skeleton, each at the rate it was imported at)
// as one couple clip named `name`: the rates must be equal, the frame counts
// equal or within couple_frame_tolerance (then both are cut to the shorter:
// the overlap, as both start together). Throws InputError naming file_a,
// field "couple", and both files in the message ("a.bvh (60 fps) and b.bvh
// (120 fps) ..."; "... cannot be aligned") for different rates, skeletons or
// frame counts that cannot be aligned.
Clip couple_of(Clip a, Clip b, const std::filesystem::path& file_a, const std::filesystem::path& file_b,
               const std::string& name);

// What import_couple met on the way, for chor import's report.
struct CoupleReport {
  std::array<MapChoice, 2> maps;        // each partner's map onto Kinect25 (no targets: none was needed)
  std::array<std::size_t, 2> frames{};  // each partner's frames, imported, before alignment
};

// Both files through import_clip (so a partner whose skeleton cannot be
// mapped gets chor import's own error, naming that file), then couple_of.
// Partners read at different rates are resampled to the options' one rate
// first; what cannot be aligned then is different durations.
Clip import_couple(const CouplePaths& files, const ImportOptions& options, const std::string& name,
                   CoupleReport* report = nullptr);

}  // namespace chor

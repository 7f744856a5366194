#include "motion/corpus_import.hpp"

#include <map>
#include <set>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace chor {

namespace fs = std::filesystem;

void check_sources(const CorpusSources& s) {
  if (!(s.options.fps >= 0)) throw ParameterError("--fps must be positive (or 0 to keep each file's rate)");
  if (s.split.mode != "auto" && s.split.mode != "clips" && s.split.mode != "chunks")
    throw ParameterError(fmt::format("--split: '{}' is not auto, clips or chunks", s.split.mode));
  if (s.inputs.empty() && s.pair_map.empty())
    throw ParameterError("no inputs: give the files or folders to import (or, with --couples, a --pair-map)");
  if (s.couples && s.split.mode == "chunks")
    throw ParameterError("--split chunks with --couples: a couple corpus holds out whole takes, so that no take is "
                         "in both training and validation; leave --split out (couples split by clips)");
}

std::string corpus_clip_name(const fs::path& file, const std::vector<std::string>& inputs) {
  for (const std::string& in : inputs) {
    std::error_code ec;
    if (!fs::is_directory(in, ec)) continue;
    const fs::path rel = fs::relative(file, in, ec);
    if (ec || rel.empty() || *rel.begin() == "..") continue;
    const fs::path folder = fs::weakly_canonical(in, ec).filename();
    return (folder / rel.parent_path() / rel.stem()).generic_string();
  }
  return file.stem().string();
}

namespace {

std::vector<fs::path> found_files(const CorpusSources& s) {
  const std::vector<fs::path> files = collect_motion_files(std::vector<fs::path>(s.inputs.begin(), s.inputs.end()));
  if (files.empty()) throw ParameterError("no motion files (.bvh, .csv, chor clip .json) found in the inputs");
  return files;
}

// With a pair map and inputs, the map's files must be exactly those found in
// the inputs (the map itself aside, should it lie among them).
void check_map_covers_inputs(const std::vector<CouplePaths>& pairs, const CorpusSources& s) {
  const fs::path map = fs::weakly_canonical(s.pair_map);
  std::map<fs::path, fs::path> found;  // canonical -> as found
  for (const fs::path& f : found_files(s))
    if (fs::weakly_canonical(f) != map) found.emplace(fs::weakly_canonical(f), f);
  std::set<fs::path> mapped;
  for (std::size_t i = 0; i < pairs.size(); ++i)
    for (std::size_t k = 0; k < 2; ++k) {
      const fs::path& f = k == 0 ? pairs[i].a : pairs[i].b;
      mapped.insert(fs::weakly_canonical(f));
      if (!found.count(fs::weakly_canonical(f)))
        throw InputError(s.pair_map.string(), 0, fmt::format("pairs[{}][{}]", i, k),
                         fmt::format("'{}' is not among the files found in the inputs (give no inputs to import "
                                     "the map's pairs alone)", f.string()));
    }
  for (const auto& [canonical, f] : found)
    if (!mapped.count(canonical))
      throw InputError(f.string(), 0, "couples", fmt::format("is in none of {}'s pairs", s.pair_map.string()));
}

// The takes: the inputs' files paired by number, or the pair map's pairs.
std::vector<CouplePaths> find_couples(const CorpusSources& s) {
  if (s.pair_map.empty()) return pair_by_number(found_files(s), s.couple_offset);
  std::vector<CouplePaths> pairs = read_pair_map(s.pair_map);
  if (!s.inputs.empty()) check_map_covers_inputs(pairs, s);
  return pairs;
}

// A couple's name in the corpus: A's, "+" and B's ("salsa/01+16"), B's stem
// alone when both sit in one folder.
std::string couple_name(const CouplePaths& pair, const std::vector<std::string>& roots) {
  const fs::path a = corpus_clip_name(pair.a, roots), b = corpus_clip_name(pair.b, roots);
  return a.string() + "+" + (a.parent_path() == b.parent_path() ? b.filename() : b).string();
}

void keep(Clip&& clip, ImportedClip told, const ImportListener& listener, std::vector<Clip>& clips) {
  told.skipped = clip.frames() < 2;
  if (listener) listener(told);
  if (!told.skipped) clips.push_back(std::move(clip));
}

std::vector<Clip> import_couples(const CorpusSources& s, const ImportListener& listener) {
  const std::vector<CouplePaths> pairs = find_couples(s);
  // Names below the inputs' folders, or the map's when it alone names the files.
  const fs::path map_folder = s.pair_map.parent_path();
  const std::vector<std::string> roots =
      s.inputs.empty() ? std::vector<std::string>{map_folder.empty() ? "." : map_folder.string()} : s.inputs;
  std::vector<Clip> clips;
  for (const CouplePaths& pair : pairs) {
    CoupleReport report;
    Clip c = import_couple(pair, s.options, couple_name(pair, roots), &report);
    keep(std::move(c), {c, pair.a, pair.b, {report.maps[0], report.maps[1]}, report.frames}, listener, clips);
  }
  return clips;
}

std::vector<Clip> import_files(const CorpusSources& s, const ImportListener& listener) {
  std::vector<Clip> clips;
  for (const fs::path& f : found_files(s)) {
    MapChoice map;
    Clip c = import_clip(f, s.options, &map);
    c.name = corpus_clip_name(f, s.inputs);
    keep(std::move(c), {c, f, std::nullopt, {map}}, listener, clips);
  }
  return clips;
}

}  // namespace

Corpus import_corpus(const CorpusSources& s, const ImportListener& told) {
  check_sources(s);
  std::vector<Clip> clips = s.couples ? import_couples(s, told) : import_files(s, told);
  // A couple corpus's validation is whole takes: "auto" is "clips" (build_corpus never cuts a couple).
  const std::string skeleton = to_string(s.options.skeleton) + (s.couples ? std::string(kCoupleSuffix) : "");
  SplitOptions split = s.split;
  if (s.couples) split.mode = "clips";
  return build_corpus(std::move(clips), split, skeleton);
}

}  // namespace chor

// What chor render draws, from what the user names: motion files (BVH,
// Kinect CSV, chor clips), session folders (session.json) and session export
// folders (export.json). A file is one figure in one colour; a session's or
// export's clips are coloured per frame by the part they come from, the
// artist's (A) in one colour and the model's (B) in another. All figures share
// one clock: inputs at other rates are resampled to the first input's.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "generate/generate.hpp"
#include "motion/import.hpp"
#include "render/stick_figure.hpp"

namespace chor::render {

struct Input {
  std::filesystem::path path;
  generate::FrameRange range;  // frames of the input, END exclusive
};

// InputError naming the file (and field) for anything unreadable;
// ParameterError for a range outside an input. `notes` gets a line for each
// input resampled to the scene's rate.
Scene load_scene(const std::vector<Input>& inputs, const ImportOptions& options, std::vector<std::string>& notes);

// Draws the paths of `names` (empty: the ends of the hands and feet) on every
// figure; ParameterError naming --trail-joints for a name a figure lacks.
void set_trail_joints(Scene& scene, const std::vector<std::string>& names);

// Keeps scene frames [begin, end) (end past the longest figure: to its end).
// A figure that ends before `begin` keeps its last pose. ParameterError naming
// --start unless begin < the scene's frames.
void cut_scene(Scene& scene, std::size_t begin, std::size_t end);

}  // namespace chor::render

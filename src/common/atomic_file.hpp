// Outputs are written atomically: to a temporary sibling, then renamed into
// place, so that a crash or an error never leaves a half-written file that
// looks complete.
#pragma once
#include <filesystem>
#include <functional>
#include <string_view>

namespace chor {

// Writes `bytes` to `path` through a temporary file in the same folder.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// Lets `write(tmp)` create the file at a temporary sibling of `path` that ends
// in the same extension (for programs that pick a format by it, as ffmpeg
// does), then renames it to `path`. On any exception the temporary is removed
// and `path` is untouched.
void write_via_temp(const std::filesystem::path& path, const std::function<void(const std::filesystem::path&)>& write);

// Builds a directory with `fill(tmp_dir)` in a temporary sibling of `dir`, then
// renames it to `dir`. With `replace`, an existing `dir` is swapped out and removed
// only after the new one is in place; without it, an existing `dir` is an error.
// On any exception the temporary directory is removed and `dir` is untouched.
void build_directory_atomic(const std::filesystem::path& dir, bool replace,
                            const std::function<void(const std::filesystem::path&)>& fill);

// Reads a whole file; throws InputError naming the file when it cannot.
std::string read_file(const std::filesystem::path& path);

}  // namespace chor

// Path security for the studio: every path a client names (a recording, a
// session, a front-end file) is checked component by component, then resolved
// with symlinks and required to stay inside its folder. One place, so that a
// new endpoint cannot forget a check. The two things that are nothing but
// checked paths live here too: the data folders and the front end's files.
#pragma once
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "serve/http.hpp"
#include "serve/routes.hpp"

namespace chor::serve {

// Splits "a/b/c" into checked components: HttpError 400 naming `what` for an
// empty or over-long path, an absolute one, "." or ".." components, empty
// components, backslashes or control characters.
std::vector<std::string> checked_relative_path(const std::string& text, const std::string& what, std::size_t max_length);

// Canonical `path` (which must exist) if it lies inside `root` (canonical), else none.
std::optional<std::filesystem::path> canonical_inside(const std::filesystem::path& path,
                                                      const std::filesystem::path& root);

// The folders the client sees, each by a label (its folder name, made
// unique); sessions go in the first one's sessions/. Immutable once made, so
// every handler may read it from any thread.
class DataFolders {
 public:
  struct Folder {
    std::string label;
    std::filesystem::path root;  // canonical
  };

  // Makes the folders and data[0]/sessions: ParameterError for no folder,
  // InputError for one the studio cannot read.
  DataFolders(const std::vector<std::filesystem::path>& data, std::size_t max_path);

  // A client's path "LABEL/rel/path" to the file it names inside data folder
  // LABEL. HttpError 400 for an absolute path, "..", or a path that resolves
  // (symlinks included) outside the folder; 404 when missing.
  std::filesystem::path resolve(const std::string& client_path) const;

  std::vector<std::string> labels() const;
  const std::vector<Folder>& folders() const { return folders_; }
  const std::filesystem::path& sessions() const { return sessions_; }
  std::string sessions_label() const { return folders_.front().label + "/sessions"; }

 private:
  std::vector<Folder> folders_;
  std::filesystem::path sessions_;
  std::size_t max_path_;
};

// The front end (GET of any path outside /api/): web/'s own files, and of
// its packages only three.js's build and examples.
class Assets {
 public:
  Assets(std::filesystem::path root, std::size_t max_path) : root_(std::move(root)), max_path_(max_path) {}
  void add_routes(RouteTable& table);

 private:
  Response static_file(const Request& request, const Captures& captures) const;

  std::filesystem::path root_;
  std::size_t max_path_;
};

}  // namespace chor::serve

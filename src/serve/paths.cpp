// Path security (paths.hpp) and the two things that are nothing but a checked
// path: a data file's location (DataFolders::resolve) and the front end's
// files (Assets).
#include "serve/paths.hpp"

#include <algorithm>
#include <map>
#include <system_error>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"

namespace chor::serve {

namespace fs = std::filesystem;

namespace {

bool inside(const fs::path& path, const fs::path& root) {
  auto p = path.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++p)
    if (p == path.end() || *p != *r) return false;
  return true;
}

std::string content_type(const fs::path& file) {
  static const std::map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},   {".json", "application/json"},
      {".svg", "image/svg+xml"},             {".png", "image/png"},
      {".map", "application/json"},          {".ico", "image/x-icon"}};
  const auto it = types.find(file.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

}  // namespace

std::optional<fs::path> canonical_inside(const fs::path& path, const fs::path& root) {
  std::error_code ec;
  const fs::path real = fs::canonical(path, ec);
  if (ec || !inside(real, root)) return std::nullopt;
  return real;
}

std::vector<std::string> checked_relative_path(const std::string& text, const std::string& what, std::size_t max_length) {
  if (text.empty()) throw HttpError(400, fmt::format("{}: empty", what));
  if (text.size() > max_length) throw HttpError(400, fmt::format("{}: longer than {} characters", what, max_length));
  if (text.front() == '/') throw HttpError(400, fmt::format("{}: '{}' is absolute; give a path inside a data folder", what, text));
  for (char c : text)
    if (static_cast<unsigned char>(c) < 0x20 || c == '\\' || c == 0x7f)
      throw HttpError(400, fmt::format("{}: holds a control character or a backslash", what));
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t slash = text.find('/', start);
    std::string part = text.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (part.empty() || part == "." || part == "..")
      throw HttpError(400, fmt::format("{}: '{}' has an empty, '.' or '..' component", what, text));
    parts.push_back(std::move(part));
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return parts;
}

DataFolders::DataFolders(const std::vector<fs::path>& data, std::size_t max_path) : max_path_(max_path) {
  if (data.empty()) throw ParameterError("--data: give at least one data folder");
  for (const fs::path& d : data) {
    std::error_code ec;
    fs::create_directories(d, ec);
    const fs::path root = fs::canonical(d, ec);
    if (ec || !fs::is_directory(root)) throw InputError(d.string(), 0, "", "is not a folder the studio can read");
    std::string label = root.filename().string();
    if (label.empty()) label = "data";
    for (int n = 2; std::any_of(folders_.begin(), folders_.end(), [&](const auto& f) { return f.label == label; }); ++n)
      label = fmt::format("{}-{}", root.filename().string(), n);
    folders_.push_back({label, root});
  }
  sessions_ = folders_.front().root / "sessions";
  fs::create_directories(sessions_);
}

std::vector<std::string> DataFolders::labels() const {
  std::vector<std::string> labels;
  for (const auto& f : folders_) labels.push_back(f.label);
  return labels;
}

fs::path DataFolders::resolve(const std::string& client_path) const {
  const std::vector<std::string> parts = checked_relative_path(client_path, "path", max_path_);
  const auto folder = std::find_if(folders_.begin(), folders_.end(), [&](const auto& f) { return f.label == parts[0]; });
  if (folder == folders_.end())
    throw HttpError(404, fmt::format("path: '{}' is not in a data folder (they are: {})", client_path,
                                     fmt::join(labels(), ", ")));
  fs::path full = folder->root;
  for (std::size_t i = 1; i < parts.size(); ++i) full /= parts[i];
  std::error_code ec;
  if (!fs::exists(full, ec)) throw HttpError(404, fmt::format("path: {} does not exist", client_path));
  const auto real = canonical_inside(full, folder->root);
  if (!real) throw HttpError(400, fmt::format("path: {} leads outside the data folder {}", client_path, parts[0]));
  return *real;
}

void Assets::add_routes(RouteTable& table) {
  table.add("GET", "/{file...}", member_handler(*this, &Assets::static_file));
}

// web/'s own files, and of its packages only three.js's build and examples
// (the import map's "three" and "three/addons/").
Response Assets::static_file(const Request& request, const Captures& captures) const {
  const std::string& url_path = request.path;
  const std::string& rest = captures.at("file");
  const std::string rel = rest.empty() ? "index.html" : rest;
  fs::path root = root_;
  const std::vector<std::string> parts = checked_relative_path(rel, "path", max_path_);
  if (parts[0] == "node_modules") throw HttpError(404, fmt::format("{}: not served", url_path));
  if (parts[0] == "three") {
    const bool allowed = parts.size() > 2 && (parts[1] == "build" || (parts[1] == "examples" && parts[2] == "jsm"));
    if (!allowed) throw HttpError(404, fmt::format("{}: not served", url_path));
    root = root / "node_modules" / "three";
  }
  fs::path full = root;
  for (std::size_t i = parts[0] == "three" ? 1 : 0; i < parts.size(); ++i) full /= parts[i];
  std::error_code ec;
  const fs::path real_root = fs::canonical(root, ec);
  if (ec || !fs::is_regular_file(full, ec)) throw HttpError(404, fmt::format("{}: not found", url_path));
  const auto real = canonical_inside(full, real_root);
  if (!real) throw HttpError(404, fmt::format("{}: not found", url_path));
  return {200, content_type(*real), read_file(*real), "", ""};
}

}  // namespace chor::serve

#include "common/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace chor {
namespace fs = std::filesystem;

namespace {

fs::path temp_sibling(const fs::path& path) {
  std::random_device rd;
  return path.parent_path() / fmt::format(".{}.tmp-{:08x}", path.filename().string(), rd());
}

void fsync_path(const fs::path& path, int flags) {
  int fd = ::open(path.c_str(), flags);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

fs::path parent_or_dot(const fs::path& path) {
  return path.parent_path().empty() ? fs::path(".") : path.parent_path();
}

// The last step of an atomic write: the complete temporary takes the name.
void rename_into_place(const fs::path& tmp, const fs::path& path) {
  fsync_path(tmp, O_RDONLY);
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp);
    throw InputError(path.string(), 0, "", fmt::format("cannot rename into place: {}", ec.message()));
  }
  fsync_path(parent_or_dot(path), O_RDONLY | O_DIRECTORY);
}

}  // namespace

void write_file_atomic(const fs::path& path, std::string_view bytes) {
  const fs::path tmp = temp_sibling(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path.string(), 0, "", fmt::format("cannot write: {}", std::strerror(errno)));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      out.close();
      fs::remove(tmp);
      throw InputError(path.string(), 0, "", "write failed (disk full?)");
    }
  }
  rename_into_place(tmp, path);
}

void write_via_temp(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  fs::path tmp = temp_sibling(path);
  tmp += path.extension();
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  rename_into_place(tmp, path);
}

void build_directory_atomic(const fs::path& dir, bool replace,
                            const std::function<void(const fs::path&)>& fill) {
  if (fs::exists(dir) && !replace)
    throw ParameterError(fmt::format("{} already exists (use --force to replace it)", dir.string()));
  const fs::path tmp = temp_sibling(dir);
  fs::create_directories(tmp);
  try {
    fill(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  std::error_code ec;
  if (fs::exists(dir)) {
    const fs::path old = temp_sibling(dir);
    fs::rename(dir, old);
    fs::rename(tmp, dir);
    fs::remove_all(old, ec);
  } else {
    fs::rename(tmp, dir);
  }
  fsync_path(parent_or_dot(dir), O_RDONLY | O_DIRECTORY);
}

std::string read_file(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path.string(), 0, "", "is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), 0, "", fmt::format("cannot open: {}", std::strerror(errno)));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path.string(), 0, "", "read failed");
  return std::move(ss).str();
}

}  // namespace chor

// A folder that one build's test processes build once and share. ctest runs
// each test in a process of its own, so a static fixture (a trained run, an
// imported corpus) is rebuilt for every test of a suite: a minute each under
// the sanitizers. shared_fixture builds it once under a lock, keyed by the
// binaries it came from, and every later process reads it.
#pragma once
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace chor::test {

// The binaries' modification times: a rebuild gives its fixtures new folders.
inline std::string binaries_stamp() {
  auto mtime = [](const char* path) {
    struct stat s {};
    return ::stat(path, &s) == 0 ? fmt::format("{}{:09}", s.st_mtim.tv_sec, s.st_mtim.tv_nsec) : std::string("0");
  };
  return std::to_string(std::hash<std::string>{}(mtime("/proc/self/exe") + ":" + mtime(CHOR_BINARY)));
}

// The folder NAME, made by `build(folder)` if no earlier process of this build
// made it; `build` returns whether it succeeded (a failed build is kept for
// this process only, so the next one tries again and reports its own failure).
inline std::filesystem::path shared_fixture(const std::string& name,
                                            const std::function<bool(const std::filesystem::path&)>& build) {
  namespace fs = std::filesystem;
  const fs::path root = CHOR_TEST_CACHE;
  fs::create_directories(root);
  const fs::path done = root / (name + "@" + binaries_stamp());
  const int lock = ::open((root / (name + ".lock")).c_str(), O_CREAT | O_RDWR, 0644);
  if (lock < 0 || ::flock(lock, LOCK_EX) != 0) ADD_FAILURE() << "cannot lock the test cache " << root;
  if (!fs::exists(done)) {
    for (const auto& old : fs::directory_iterator(root)) {  // an earlier build's folders, failed builds
      const std::string file = old.path().filename().string();
      if (file.starts_with(name + "@") || file.starts_with(name + ".building-")) fs::remove_all(old.path());
    }
    const fs::path building = root / fmt::format("{}.building-{}", name, ::getpid());
    fs::create_directories(building);
    if (build(building)) fs::rename(building, done);
    else {
      ::close(lock);
      return building;
    }
  }
  ::close(lock);
  return done;
}

}  // namespace chor::test

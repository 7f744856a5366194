// Helpers shared by the tests: where the shared recordings are, scratch
// folders, and running the chor program as a user would.
#pragma once
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/errors.hpp"

namespace chor::test {

// Runs `f`, which must throw an InputError naming `file` and `field`; returns
// its message for further checks ("" and a failure when it did not throw).
template <typename F>
std::string expect_input_error(F&& f, const std::string& file, const std::string& field) {
  try {
    f();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_EQ(e.field(), field);
    return e.what();
  }
  ADD_FAILURE() << "no InputError naming " << file << " and " << field;
  return "";
}

inline std::filesystem::path shared_data(const std::string& rel) {
  std::filesystem::path p = std::filesystem::path(CHOR_SHARED_DATA) / rel;
  if (!std::filesystem::exists(p)) ADD_FAILURE() << "shared data missing: " << p;
  return p;
}

// A fresh folder under the system temp dir, removed when the object dies.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    std::random_device rd;
    path = std::filesystem::temp_directory_path() / ("chor-test-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::filesystem::path file(const std::string& name, const std::string& contents) const {
    std::ofstream(path / name, std::ios::binary) << contents;
    return path / name;
  }
};

struct CliResult {
  int exit_code;
  std::string output;  // stdout and stderr together
};

// Runs a shell command, capturing its output (stdout and stderr together).
inline CliResult run_shell(const std::string& command) {
  TempDir tmp;
  const auto out = tmp.path / "out.txt";
  const std::string cmd = command + " > " + out.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream in(out);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text};
}

// Runs `chor ARGS` through the shell, capturing its output.
inline CliResult run_chor(const std::string& args) { return run_shell(std::string(CHOR_BINARY) + " " + args); }

// count draws of N(0, 1) from a seeded mt19937_64: test inputs the same on every machine.
inline std::vector<float> normal_values(std::size_t count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(0, 1);
  std::vector<float> v(count);
  for (float& e : v) e = n(rng);
  return v;
}

}  // namespace chor::test

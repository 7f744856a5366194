// libFuzzer: the studio's request handling, as the server calls it. Any
// method, path, query and body must get an answer that is not a 500, whose
// JSON parses, and that never holds a file from outside the data folders.
//
// Input: METHOD-BYTE PATH '\n' QUERY '\n' BODY, where QUERY is k=v&k=v (no
// decoding: the server hands the studio decoded values, any bytes).
// Environment: CHOR_FUZZ_DATA (the shared recordings, read-only),
// CHOR_FUZZ_MODEL (a run; empty: viewing only), CHOR_FUZZ_ASSETS (web/).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "serve/studio.hpp"

namespace fs = std::filesystem;

namespace {

// A file beside the data folders: its text must never come back.
constexpr const char* kSecret = "chor-fuzz-secret-6a1f0c";

const char* env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

chor::serve::Studio& studio() {
  static std::unique_ptr<chor::serve::Studio> s = [] {
    const fs::path scratch = fs::temp_directory_path() / ("chor-fuzz-studio-" + std::to_string(::getpid()));
    fs::create_directories(scratch / "sessions-root");
    chor::write_file_atomic(scratch / "secret.txt", kSecret);
    chor::serve::StudioConfig config;
    config.model = env_or("CHOR_FUZZ_MODEL", "");
    config.data = {scratch / "sessions-root", env_or("CHOR_FUZZ_DATA", "../shared/data")};
    config.assets = env_or("CHOR_FUZZ_ASSETS", "web");
    // Small answers: a generation or a video is a few frames, so the fuzzer spends its time on parsing.
    config.limits.max_frames = 4;
    config.limits.max_variations = 2;
    config.limits.max_video_frames = 8;
    config.limits.max_clip_frames = 20000;
    return std::make_unique<chor::serve::Studio>(config);
  }();
  return *s;
}

std::string take_line(std::string& rest) {
  const std::size_t nl = rest.find('\n');
  std::string line = rest.substr(0, nl);
  rest = nl == std::string::npos ? std::string() : rest.substr(nl + 1);
  return line;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* methods[] = {"GET", "POST", "DELETE", "PUT"};
  chor::serve::Request request;
  request.method = methods[data[0] % 4];
  std::string rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  request.path = take_line(rest);
  std::string query = take_line(rest);
  for (std::size_t start = 0; start < query.size();) {
    const std::size_t amp = std::min(query.find('&', start), query.size());
    const std::string pair = query.substr(start, amp - start);
    const std::size_t eq = pair.find('=');
    request.query[pair.substr(0, eq)] = eq == std::string::npos ? "" : pair.substr(eq + 1);
    start = amp + 1;
  }
  request.body = rest;
  const chor::serve::Response r = studio().handle(request);
  if (r.status == 500 || r.status < 200 || r.status > 599) {
    std::fprintf(stderr, "status %d: %s\n", r.status, r.body.substr(0, 300).c_str());
    std::abort();
  }
  // The fuzzer learns the secret from this comparison and puts it in paths, which error messages echo:
  // only an answer to a request that did not hold it can have read the file.
  const std::string input(reinterpret_cast<const char*>(data), size);
  if (r.body.find(kSecret) != std::string::npos && input.find(kSecret) == std::string::npos) {
    std::fprintf(stderr, "a file outside the data folders came back\n");
    std::abort();
  }
  if (r.content_type == "application/json" && nlohmann::json::parse(r.body, nullptr, false).is_discarded()) {
    std::fprintf(stderr, "JSON that does not parse: %s\n", r.body.substr(0, 300).c_str());
    std::abort();
  }
  return 0;
}

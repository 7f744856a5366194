// OSC output (generate/osc_sender.hpp): what liblo's own oscdump receives from
// chor generate --stream --osc and chor session continue --osc is every frame
// and joint, with the JSON stream's (or the saved part's) values; bad targets
// are refused naming them; nobody listening changes nothing.
#include <chrono>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "generate/osc_sender.hpp"
#include "motion/clip_store.hpp"
#include "osc_dump.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"

namespace chor::generate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::run_chor;

struct OscTest : ::testing::Test {
  static void SetUpTestSuite() {
    tmp = new test::TempDir;
    run = test::train_tiny_run(tmp->path, false);
  }
  static void TearDownTestSuite() { delete tmp; }
  static std::string generate_args(int frames, int variations, const std::string& rate) {
    return fmt::format("generate --model {} --prime {}:0-200 --fps-in 60 --stream -q --frames {} --variations {} "
                       "--rate {} --seed 3",
                       run.string(), test::salsa("02.bvh"), frames, variations, rate);
  }
  static inline test::TempDir* tmp = nullptr;
  static inline fs::path run;
};

// The JSON stream's header and frames (the lines of `output` that are JSON objects).
std::vector<json> json_lines(const std::string& output) {
  std::vector<json> lines;
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.front() == '{') lines.push_back(json::parse(line));
  return lines;
}

TEST_F(OscTest, GenerateSendsEveryFrameAndJointWithTheJsonStreamsValues) {
  const int frames = 12, variations = 2;
  test::OscDump dump;
  ASSERT_TRUE(dump.running());
  const auto r = run_chor(generate_args(frames, variations, "60") + " --osc " + dump.target());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<test::OscMessage> received = dump.stop();
  const std::vector<json> lines = json_lines(r.output);
  ASSERT_EQ(lines.size(), 1u + frames * variations) << "the JSON lines go on beside OSC";
  const std::vector<std::string> joints = lines[0]["skeleton"]["joints"].get<std::vector<std::string>>();
  ASSERT_EQ(joints.size(), 25u);
  EXPECT_EQ(joints[0], "SpineBase");
  std::vector<test::SentFrame> sent;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::vector<float> positions;
    for (const json& p : lines[i]["positions"])
      for (const json& v : p) positions.push_back(v.get<float>());
    const long frame = lines[i]["frame"].get<long>();  // its time exactly (the JSON's t has 4 decimals)
    sent.push_back({frame, frame / lines[0]["fps"].get<double>(), lines[i]["variation"].get<int>(), positions});
  }
  // JSON has 5 decimals, oscdump 6: they agree to within their rounding.
  test::expect_osc_frames(received, sent, joints, 1e-5);
}

TEST_F(OscTest, GenerationGoesOnWithNobodyListening) {
  const auto r = run_chor(generate_args(40, 1, "0") + " --osc 127.0.0.1:" + std::to_string(test::free_udp_port()));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(json_lines(r.output).size(), 41u);
}

TEST_F(OscTest, BadTargetsAreRefusedNamingThem) {
  struct Case {
    std::string target, message;
  };
  const std::vector<Case> cases = {
      {"127.0.0.1:0", "'127.0.0.1:0' has port '0': a UDP port is a number from 1 to 65535"},
      {"127.0.0.1:65536", "'127.0.0.1:65536' has port '65536'"},
      {"127.0.0.1:9000x", "has port '9000x'"},
      {"127.0.0.1", "'127.0.0.1' is not HOST:PORT"},
      {":9000", "':9000' is not HOST:PORT"},
      {"::1:9000", "an IPv6 host goes in brackets"},
      {"no-such-host.invalid:9000", "host 'no-such-host.invalid' does not resolve"},
  };
  for (const Case& c : cases) {
    const auto r = run_chor(generate_args(5, 1, "0") + " --osc " + c.target);
    EXPECT_EQ(r.exit_code, 2) << c.target << "\n" << r.output;
    EXPECT_NE(r.output.find("--osc: '" + c.target + "'"), std::string::npos) << "names the value\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.target << "\n" << r.output;
    EXPECT_EQ(r.output.find("{\"format\""), std::string::npos) << "refused before streaming: " << c.target;
  }
  const auto files = run_chor(fmt::format("generate --model {} --prime {} --osc 127.0.0.1:9000 -o /tmp/x", run.string(),
                                          test::salsa("02.bvh")));
  EXPECT_EQ(files.exit_code, 2) << files.output;
  EXPECT_NE(files.output.find("--osc: sends a stream: give --stream too"), std::string::npos) << files.output;
  const auto session = run_chor("session continue /no/such/session --frames 5 --osc 127.0.0.1:0");
  EXPECT_EQ(session.exit_code, 2) << "checked before the session is read\n" << session.output;
  EXPECT_NE(session.output.find("--osc: '127.0.0.1:0' has port '0'"), std::string::npos) << session.output;
}

TEST(Osc, SenderTakesHostsByNameAndIpv6InBrackets) {
  EXPECT_NO_THROW(OscSender("localhost:9000"));
  EXPECT_NO_THROW(OscSender("[::1]:9000"));
  try {
    OscSender("[::1]:", "osc");
    ADD_FAILURE() << "an empty port is refused";
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "osc: '[::1]:' has port '': a UDP port is a number from 1 to 65535");
  }
}

// A session's new part plays, every variation, at the session's rate, once saved.
TEST_F(OscTest, SessionContinuePlaysThePartsVariationsAtTheSessionsRate) {
  test::TempDir out;
  const fs::path dir = out.path / "piece";
  auto r = run_chor(fmt::format("session new {} --model {} --mode alternating --phrase {}:0-120 --fps-in 60",
                                dir.string(), run.string(), test::salsa("02.bvh")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  test::OscDump dump;
  ASSERT_TRUE(dump.running());
  const int frames = 15, variations = 2;
  const auto start = std::chrono::steady_clock::now();
  r = run_chor(fmt::format("session continue {} --frames {} --variations {} --osc {}", dir.string(), frames,
                           variations, dump.target()));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<test::OscMessage> received = dump.stop();
  std::vector<Clip> parts;
  for (int k = 1; k <= variations; ++k) parts.push_back(load_clip(dir / "parts" / fmt::format("B1-var{}.json", k)));
  std::vector<test::SentFrame> sent;
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < variations; ++k) {
      const float* p = parts[k].frame(t);
      sent.push_back({t, t / parts[k].fps, k + 1, std::vector<float>(p, p + parts[k].joints() * 3)});
    }
  test::expect_osc_frames(received, sent, parts[0].skeleton.names, 1e-6);
  EXPECT_GE(seconds, (frames - 1) / parts[0].fps) << "paced at the session's rate";
}

}  // namespace
}  // namespace chor::generate

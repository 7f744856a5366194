// chor live (serve/live.hpp): the shipped partner model answers a salsa
// leader that chor replay streams over OSC, and liblo's oscdump receives the
// answers: every leader frame after the partner's start, on Kinect25, under
// the leader frame's index; the partner keeps to its leader as chor generate
// --partner-of does on the same recording; the stats say what came and went.
// Malformed packets from liblo's oscsend are counted, not fatal; a solo
// model is refused.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "motion/clip_store.hpp"
#include "motion/import.hpp"
#include "motion/skeleton.hpp"
#include "osc_dump.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"

namespace chor {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const std::string kDuet = std::string(CHOR_SOURCE_DIR) + "/models/salsa-duet";

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Leader frames 0-299 of salsa/02 at 60 fps, as replay sends them.
Clip leader() {
  ImportOptions o = test::salsa_options();
  o.fps = 0;
  return slice_frames(import_clip(test::salsa("02.bvh"), o), 0, 300);
}

// chor live with the shipped partner for `seconds`, answering to `dump`, while `feed` (shell commands
// given {chor} and {port}, the port live listens on) sends to it; returns live's --stats.
struct LiveRun {
  test::CliResult result;
  json stats;
  std::vector<test::OscMessage> received;
};
LiveRun run_live(int seconds, const std::string& feed) {
  test::TempDir tmp;
  test::OscDump dump;
  EXPECT_TRUE(dump.running());
  const int port = test::free_udp_port();
  const fs::path stats = tmp.path / "stats.json";
  const std::string sends = fmt::format(fmt::runtime(feed), fmt::arg("chor", CHOR_BINARY), fmt::arg("port", port));
  LiveRun run;
  run.result = test::run_shell(fmt::format("{} live --model {} --listen 127.0.0.1:{} --osc {} --seconds {} --stats {} -q "
                                           "& live=$!; sleep 1; {}; wait $live",
                                           CHOR_BINARY, kDuet, port, dump.target(), seconds, stats.string(), sends));
  run.received = dump.stop();
  if (fs::exists(stats)) run.stats = read_json(stats);
  return run;
}

TEST(Live, APartnerAnswersAReplayedLeaderFrameByFrame) {
  const LiveRun run =
      run_live(7, "{chor} replay " + test::salsa("02.bvh") + ":0-300 --fps-in 60 --osc 127.0.0.1:{port} -q");
  ASSERT_EQ(run.result.exit_code, 0) << run.result.output;
  const std::vector<test::OscMessage>& received = run.received;
  const json& s = run.stats;
  EXPECT_EQ(s["frames_in"], 300);
  EXPECT_EQ(s["dropped_in"], 0);
  EXPECT_EQ(s["malformed_in"], 0);
  // The partner starts after the leader's first second (30 frames at the model's 30 fps: 61 at 60 fps).
  EXPECT_GE(s["frames_out"].get<long>(), 300 - 62);
  const json& latency = s["latency_ms"];
  EXPECT_EQ(latency["frames"], s["frames_out"]);
  EXPECT_GT(latency["p50"].get<double>(), 0);
  EXPECT_LE(latency["p50"].get<double>(), latency["p99"].get<double>());
  EXPECT_LE(latency["p99"].get<double>(), latency["max"].get<double>());

  // What arrived: frames_out bundles of /frame then the 25 joints in Kinect25's order.
  const Skeleton& k25 = kinect25_skeleton();
  ASSERT_EQ(received.size(), s["frames_out"].get<std::size_t>() * (1 + k25.size()));
  const Clip lead = leader();
  std::vector<double> apart;
  long before = -1;
  for (std::size_t i = 0; i < received.size(); i += 1 + k25.size()) {
    ASSERT_EQ(received[i].address, "/chor/v1/frame");
    const long index = std::lround(received[i].values[0]);
    EXPECT_GT(index, before) << "answers in the leader's order";
    ASSERT_LT(index, 300);
    before = index;
    for (std::size_t j = 0; j < k25.size(); ++j) ASSERT_EQ(received[i + 1 + j].address, "/chor/v1/joint/" + k25.names[j]);
    const std::vector<double>& root = received[i + 1].values;  // SpineBase
    const float* l = lead.frame(static_cast<std::size_t>(index));
    apart.push_back(std::hypot(root[0] - l[0], root[2] - l[2]));
  }
  // The same leader danced with by chor generate --partner-of: the live partner keeps to it as that one does.
  test::TempDir tmp;
  const fs::path out = tmp.path / "partner";
  const auto g = test::run_chor(fmt::format("generate --model {} --partner-of {}:0-300 --fps-in 60 -o {} --format npy -q",
                                            kDuet, test::salsa("02.bvh"), out.string()));
  ASSERT_EQ(g.exit_code, 0) << g.output;
  const Clip partner = load_clip(out / "02-partner1.json");
  ImportOptions thirty = test::salsa_options();
  const Clip lead30 = slice_frames(import_clip(test::salsa("02.bvh"), thirty), 0, partner.frames());
  std::vector<double> offline;
  for (std::size_t t = 30; t < partner.frames(); ++t)
    offline.push_back(std::hypot(partner.frame(t)[0] - lead30.frame(t)[0], partner.frame(t)[2] - lead30.frame(t)[2]));
  const double live_m = median(apart), offline_m = median(offline);
  EXPECT_GT(live_m, 0.5 * offline_m) << "live " << live_m << " m, --partner-of " << offline_m << " m";
  EXPECT_LT(live_m, 2.0 * offline_m) << "live " << live_m << " m, --partner-of " << offline_m << " m";
  EXPECT_LT(live_m, 2.0) << "it stays with its leader";
}

TEST(Live, MalformedPacketsAreCountedAndTheStreamGoesOn) {
  const std::string send = "/usr/bin/oscsend 127.0.0.1 {port} ";
  const LiveRun run = run_live(4, send + "/chor/v1/joint/Head fff 1 2 3; " + send + "/chor/v1/frame s oops; " + send +
                                      "/somewhere/else i 4; {chor} replay " + test::salsa("02.bvh") +
                                      ":0-120 --fps-in 60 --osc 127.0.0.1:{port} -q");
  ASSERT_EQ(run.result.exit_code, 0) << run.result.output;
  const json& s = run.stats;
  // A joint without its frame, a frame of the wrong types, an address not chor's: each counted, none a crash.
  EXPECT_EQ(s["malformed_in"], 3) << s.dump();
  EXPECT_EQ(s["foreign_in"], 0) << "none of them held the stream\n" << s.dump();
  EXPECT_EQ(s["frames_in"], 120) << s.dump();
  EXPECT_GE(s["frames_out"].get<long>(), 120 - 62) << s.dump();
}

// Issue 31's bad network: 5 % of the frames lost, duplicated, late or corrupted (chor replay --faults).
TEST(Live, ALossyStreamIsCountedAndAnsweredWithoutACrash) {
  const LiveRun run = run_live(7, "{chor} replay " + test::salsa("02.bvh") +
                                      " --fps-in 60 --loop --seconds 5 --faults 0.05 --seed 3 --osc 127.0.0.1:{port} -q");
  ASSERT_EQ(run.result.exit_code, 0) << run.result.output;
  const json& s = run.stats;
  const long in = s["frames_in"], dropped = s["dropped_in"], malformed = s["malformed_in"];
  EXPECT_GT(dropped, 0) << "duplicated and late frames\n" << s.dump();
  EXPECT_GT(malformed, 0) << "corrupted frames\n" << s.dump();
  EXPECT_GE(in, 300 - 30) << s.dump();  // of 300 sent, about 15 spoiled
  EXPECT_LE(in, 300) << s.dump();
  EXPECT_GE(s["frames_out"].get<long>(), in - 62) << "every frame taken after the start is answered\n" << s.dump();
}

TEST(Live, ASoloModelOrABadAddressIsRefused) {
  const auto solo = test::run_chor(fmt::format("live --model {}/models/cmu-dance --osc 127.0.0.1:9000 --listen 0 --seconds 1",
                                               CHOR_SOURCE_DIR));
  EXPECT_EQ(solo.exit_code, 2) << solo.output;
  EXPECT_NE(solo.output.find("is a solo model: chor live dances with a partner model"), std::string::npos) << solo.output;
  const auto listen = test::run_chor(fmt::format("live --model {} --osc 127.0.0.1:9000 --listen 99999", kDuet));
  EXPECT_EQ(listen.exit_code, 2) << listen.output;
  EXPECT_NE(listen.output.find("--listen: '99999' has port '99999'"), std::string::npos) << listen.output;
  const auto osc = test::run_chor(fmt::format("live --model {} --osc nowhere --listen 0", kDuet));
  EXPECT_EQ(osc.exit_code, 2) << osc.output;
  EXPECT_NE(osc.output.find("--osc: 'nowhere' is not HOST:PORT"), std::string::npos) << osc.output;
}

}  // namespace
}  // namespace chor

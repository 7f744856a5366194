// chor live (serve/live.hpp): the shipped partner model answers a salsa
// leader that chor replay streams over OSC, and liblo's oscdump receives the
// answers: every leader frame after the partner's start, on Kinect25, under
// the leader frame's index; the partner keeps to its leader as chor generate
// --partner-of does on the same recording; the stats say what came and went.
// A leader who leaves is waited for, then the partner dances alone, and
// answers again when the leader is back. The shipped solo model responds to
// a dancer's pause and stops when the dancer moves again, and shadows a
// dancer. KinectV2-OSC's joints (chor replay --as, and liblo's oscsend) are
// a leader too. Malformed packets from liblo's oscsend are counted, not
// fatal; a mode the model cannot dance is refused.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "eval/couple.hpp"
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
const std::string kSolo = std::string(CHOR_SOURCE_DIR) + "/models/cmu-dance";

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Leader frames 0-1199 of salsa/02 at 60 fps (20 s: enough for a coupling to say something), as replay sends them.
constexpr long kLeaderFrames = 1200;
Clip leader() {
  ImportOptions o = test::salsa_options();
  o.fps = 0;
  return slice_frames(import_clip(test::salsa("02.bvh"), o), 0, kLeaderFrames);
}

// chor live with the shipped partner for `seconds`, answering to `dump`, while `feed` (shell commands
// given {chor} and {port}, the port live listens on) sends to it; returns live's --stats.
struct LiveRun {
  test::CliResult result;
  json stats;
  std::vector<test::OscMessage> received;
};
LiveRun run_live(double seconds, const std::string& feed, const std::string& flags = "", const std::string& model = kDuet) {
  test::TempDir tmp;
  test::OscDump dump;
  EXPECT_TRUE(dump.running());
  const int port = test::free_udp_port();
  const fs::path stats = tmp.path / "stats.json";
  const std::string sends = fmt::format(fmt::runtime(feed), fmt::arg("chor", CHOR_BINARY), fmt::arg("port", port));
  LiveRun run;
  run.result = test::run_shell(fmt::format("{} live --model {} --listen 127.0.0.1:{} --osc {} --seconds {} --stats {} -q {} "
                                           "& live=$!; sleep 1; {}; wait $live",
                                           CHOR_BINARY, model, port, dump.target(), seconds, stats.string(), flags, sends));
  run.received = dump.stop();
  if (fs::exists(stats)) run.stats = read_json(stats);
  return run;
}

// The frames received, [frames][joints * 3] with their indices (bundles of /chor/v1/frame and Kinect25's joints).
struct Received {
  std::vector<long> index;
  std::vector<std::vector<float>> frames;
};
Received frames_of(const std::vector<test::OscMessage>& messages) {
  Received r;
  const std::size_t joints = kinect25_skeleton().size();
  for (std::size_t i = 0; i + joints < messages.size() + 1; i += 1 + joints) {
    EXPECT_EQ(messages[i].address, "/chor/v1/frame");
    r.index.push_back(std::lround(messages[i].values[0]));
    std::vector<float> f;
    for (std::size_t j = 0; j < joints; ++j)
      for (double v : messages[i + 1 + j].values) f.push_back(static_cast<float>(v));
    r.frames.push_back(f);
  }
  return r;
}

// The joints' mean speed (m/s at 30 fps) from frame `begin` of `r` to its end.
double mean_speed(const Received& r, std::size_t begin) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t t = begin + 1; t < r.frames.size(); ++t, ++n)
    for (std::size_t j = 0; j < r.frames[t].size(); j += 3)
      sum += std::hypot(r.frames[t][j] - r.frames[t - 1][j], r.frames[t][j + 1] - r.frames[t - 1][j + 1],
                        r.frames[t][j + 2] - r.frames[t - 1][j + 2]) * 30 / 25;
  return n ? sum / static_cast<double>(n) : 0;
}

// Indian dance (CMU 04) on Kinect25 at 30 fps: `moving` seconds of it, `still` seconds of its last frame held, then
// `again` seconds more of it, saved as a chor clip (which chor replay plays at 30 fps).
fs::path dance_with_a_pause(const fs::path& dir, double moving, double still, double again) {
  const Clip dance = import_clip(test::shared_data("cmu-dance/indian/04.bvh"), ImportOptions{});
  const auto m = static_cast<std::size_t>(moving * 30), h = static_cast<std::size_t>(still * 30),
             a = static_cast<std::size_t>(again * 30);
  Clip c = slice_frames(dance, 0, m);
  c.name = "paused";
  for (std::size_t t = 0; t < h; ++t) c.positions.insert(c.positions.end(), dance.frame(m - 1), dance.frame(m - 1) + 75);
  const Clip rest = slice_frames(dance, m, m + a);
  c.positions.insert(c.positions.end(), rest.positions.begin(), rest.positions.end());
  save_clip(c, dir);
  return dir / "paused.json";
}

TEST(Live, APartnerAnswersAReplayedLeaderFrameByFrame) {
  const LiveRun run =
      run_live(22.5, "{chor} replay " + test::salsa("02.bvh") + ":0-1200 --fps-in 60 --osc 127.0.0.1:{port} -q");
  ASSERT_EQ(run.result.exit_code, 0) << run.result.output;
  const std::vector<test::OscMessage>& received = run.received;
  const json& s = run.stats;
  EXPECT_EQ(s["frames_in"], kLeaderFrames);
  EXPECT_EQ(s["dropped_in"], 0);
  EXPECT_EQ(s["malformed_in"], 0);
  // The partner starts after the leader's first second (30 frames at the model's 30 fps: 61 at 60 fps).
  EXPECT_GE(s["frames_out"].get<long>(), kLeaderFrames - 62);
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
    ASSERT_LT(index, kLeaderFrames);
    before = index;
    for (std::size_t j = 0; j < k25.size(); ++j) ASSERT_EQ(received[i + 1 + j].address, "/chor/v1/joint/" + k25.names[j]);
    const std::vector<double>& root = received[i + 1].values;  // SpineBase
    const float* l = lead.frame(static_cast<std::size_t>(index));
    apart.push_back(std::hypot(root[0] - l[0], root[2] - l[2]));
  }
  // The same leader danced with by chor generate --partner-of: the live partner keeps to it as that one does.
  test::TempDir tmp;
  const fs::path out = tmp.path / "partner";
  const auto g = test::run_chor(fmt::format("generate --model {} --partner-of {}:0-1200 --fps-in 60 -o {} --format npy -q",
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

  // And it travels with its leader as that one does: the couple's speed coupling (eval/couple.hpp) on the
  // model's rate, the answers to the even leader frames (60 fps) being the partner's frames at 30 fps.
  const Received r = frames_of(received);
  Clip live_partner = slice_frames(lead30, 0, 0);
  std::size_t first = 0;
  for (std::size_t i = 0; i < r.index.size(); ++i) {
    if (r.index[i] % 2) continue;
    if (live_partner.frames() == 0) first = static_cast<std::size_t>(r.index[i] / 2);
    if (static_cast<std::size_t>(r.index[i] / 2) != first + live_partner.frames()) continue;
    live_partner.positions.insert(live_partner.positions.end(), r.frames[i].begin(), r.frames[i].end());
  }
  ASSERT_GE(live_partner.frames(), 500u);
  const eval::CoupleStats live_couple = eval::couple_stats(
      slice_frames(lead30, first, first + live_partner.frames()), live_partner, "live");
  const eval::CoupleStats offline_couple = eval::couple_stats(
      slice_frames(lead30, 30, partner.frames()), slice_frames(partner, 30, partner.frames()), "--partner-of");
  std::printf("speed coupling: live %.3f, --partner-of %.3f\n", live_couple.velocity_coupling,
              offline_couple.velocity_coupling);
  EXPECT_NEAR(live_couple.velocity_coupling, offline_couple.velocity_coupling, 0.15);
  EXPECT_GT(live_couple.velocity_coupling, 0) << "it travels with its leader";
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

TEST(Live, APartnerWaitsForALeaderWhoLeavesThenDancesAloneAndAnswersWhenTheLeaderIsBack) {
  const std::string replay = "{chor} replay " + test::salsa("02.bvh") + ":{range} --fps-in 60 --osc 127.0.0.1:{port} -q";
  const auto part = [&](const char* range) { return fmt::format(fmt::runtime(replay), fmt::arg("chor", "{chor}"),
                                                                fmt::arg("range", range), fmt::arg("port", "{port}")); };
  // 3 s of the leader, 3.5 s gone (held 1.5 s, then alone), 3 s more from another sender (a tracker started
  // again); live runs on well past it, however slowly the replays start (a sanitizer's build), and may begin a
  // second spell alone at the end.
  const LiveRun run = run_live(17, part("0-180") + "; sleep 3.5; " + part("180-360"), "--hold 1.5");
  ASSERT_EQ(run.result.exit_code, 0) << run.result.output;
  const json& s = run.stats;
  EXPECT_EQ(s["frames_in"], 360) << s.dump();
  EXPECT_GE(s["spells"].get<long>(), 1) << s.dump();
  EXPECT_LE(s["spells"].get<long>(), 2) << s.dump();
  EXPECT_GE(s["frames_out"].get<long>(), 360 - 62) << "the leader back is answered at once\n" << s.dump();
  const Received r = frames_of(run.received);
  ASSERT_EQ(r.frames.size(), s["frames_out"].get<std::size_t>() + s["frames_own"].get<std::size_t>());
  // First the first part's answers (indices under 180), then the frames alone, numbered on from them; then the
  // second part's answers, from its own frame 0.
  std::size_t run_end = 0;
  while (run_end + 1 < r.index.size() && r.index[run_end + 1] > r.index[run_end]) ++run_end;
  ++run_end;
  std::size_t first_alone = 0;
  while (first_alone < run_end && r.index[first_alone] < 180) ++first_alone;
  const std::size_t alone = run_end - first_alone;
  // 2 s alone at 30 fps, and what a slow start of the second replay adds.
  EXPECT_GE(alone, 30u) << s.dump();
  EXPECT_LE(alone, 150u) << s.dump();
  ASSERT_LT(run_end, r.index.size());
  EXPECT_LT(r.index[run_end], 10) << "the second part starts from its own frame 0";
  std::size_t second = 0;
  for (std::size_t i = run_end; i < r.index.size() && r.index[i] < 180; ++i) ++second;
  EXPECT_GE(second, 170u) << "every frame of the leader back is answered";
  Received spell;
  spell.frames.assign(r.frames.begin() + static_cast<std::ptrdiff_t>(first_alone), r.frames.begin() + static_cast<std::ptrdiff_t>(run_end));
  EXPECT_GT(mean_speed(spell, 0), 0.1) << "alone, it dances on";
}

TEST(Live, ASoloModelRespondsToAPauseAndStopsWhenTheDancerMovesAgain) {
  test::TempDir tmp;
  const fs::path clip = dance_with_a_pause(tmp.path, 3, 3, 2);
  // 8 s of dance: it responds 1.5 s into the stillness and stops when the dancer moves again; live ends before a
  // second pause (the stream's end) has passed.
  const LiveRun run = run_live(10, "{chor} replay " + clip.string() + " --osc 127.0.0.1:{port} -q",
                               "--mode respond --pause 1.5", kSolo);
  ASSERT_EQ(run.result.exit_code, 0) << run.result.output;
  const json& s = run.stats;
  EXPECT_EQ(s["mode"], "respond");
  EXPECT_EQ(s["frames_in"], 240) << s.dump();
  EXPECT_EQ(s["frames_out"], 0) << "it listens while the dancer dances\n" << s.dump();
  EXPECT_EQ(s["spells"], 1) << s.dump();
  // About 1.25 s of response: the still 3 s less the pause and the quarter second stillness is measured over.
  EXPECT_GE(s["frames_own"].get<long>(), 20) << s.dump();
  EXPECT_LE(s["frames_own"].get<long>(), 60) << "it stopped when the dancer moved\n" << s.dump();
  const Received r = frames_of(run.received);
  ASSERT_EQ(r.frames.size(), s["frames_own"].get<std::size_t>());
  for (std::size_t t = 1; t < r.index.size(); ++t) EXPECT_EQ(r.index[t], r.index[0] + static_cast<long>(t));
  EXPECT_GT(mean_speed(r, 0), 0.1) << "it dances, where the dancer stands still";
  // It continues the phrase from where the dancer stopped.
  const Clip paused = load_clip(clip);
  const float* stood = paused.frame(100);
  EXPECT_LT(std::hypot(r.frames[0][0] - stood[0], r.frames[0][2] - stood[2]), 0.3);
}

TEST(Live, AShadowDancesBesideTheDancerAndOnAloneWhenTheDancerLeaves) {
  test::TempDir tmp;
  const fs::path clip = dance_with_a_pause(tmp.path, 4, 0, 0);
  const LiveRun run = run_live(7, "{chor} replay " + clip.string() + " --osc 127.0.0.1:{port} -q",
                               "--mode shadow --hold 1", kSolo);
  ASSERT_EQ(run.result.exit_code, 0) << run.result.output;
  const json& s = run.stats;
  EXPECT_EQ(s["mode"], "shadow");
  EXPECT_EQ(s["frames_in"], 120) << s.dump();
  EXPECT_GE(s["frames_out"].get<long>(), 120 - 31) << "every frame after its first second\n" << s.dump();
  EXPECT_GE(s["frames_own"].get<long>(), 25) << "1 s alone\n" << s.dump();
  EXPECT_EQ(s["spells"], 1) << s.dump();
  const Received r = frames_of(run.received);
  const Clip dancer = load_clip(clip);
  std::vector<double> apart;
  for (std::size_t t = 0; t < static_cast<std::size_t>(s["frames_out"].get<long>()); ++t) {
    const float* d = dancer.frame(static_cast<std::size_t>(r.index[t]));
    apart.push_back(std::hypot(r.frames[t][0] - d[0], r.frames[t][2] - d[2]));
  }
  EXPECT_LT(median(apart), 0.3) << "it keeps to the dancer";
  EXPECT_GT(mean_speed(r, s["frames_out"].get<std::size_t>()), 0.1) << "alone, it dances on";
}

// The KinectV2-OSC bridge's layout, from chor replay --as and from liblo's oscsend (a message a joint, with the
// tracking state): frames of a body, a second body foreign, the hands' state passed by.
TEST(Live, KinectV2OscJointsAreALeader) {
  const LiveRun run = run_live(5, "{chor} replay " + test::salsa("02.bvh") +
                                      ":0-180 --fps-in 60 --as kinectv2-osc --osc 127.0.0.1:{port} -q",
                               "--input kinectv2-osc");
  ASSERT_EQ(run.result.exit_code, 0) << run.result.output;
  EXPECT_EQ(run.stats["frames_in"], 180) << run.stats.dump();
  EXPECT_EQ(run.stats["malformed_in"], 0) << run.stats.dump();
  EXPECT_GE(run.stats["frames_out"].get<long>(), 180 - 62) << run.stats.dump();

  // Each oscsend is a sender of its own: none holds the stream until a frame is whole, so the hands' state and a
  // second body's joint sent halfway through body 7's frame meet only the body's rule.
  std::string sends = "sleep 1; ";  // a second more for chor live to listen: a lost first joint loses the frame
  const std::vector<std::string>& names = kinect25_skeleton().names;
  for (std::size_t j = 0; j < names.size(); ++j) {
    if (j == 12) {
      sends += "/usr/bin/oscsend 127.0.0.1 {port} /bodies/7/hands/Left ss Open High; ";
      sends += "/usr/bin/oscsend 127.0.0.1 {port} /bodies/9/joints/Head fffs 0 1 2 Tracked; ";
    }
    sends += fmt::format("/usr/bin/oscsend 127.0.0.1 {{port}} /bodies/7/joints/{} fffs 0.1 1.0 2.0 Tracked; ", names[j]);
  }
  sends += "true";
  const LiveRun one = run_live(4, sends, "--input kinectv2-osc");
  ASSERT_EQ(one.result.exit_code, 0) << one.result.output;
  EXPECT_EQ(one.stats["frames_in"], 1) << one.stats.dump();
  EXPECT_EQ(one.stats["malformed_in"], 0) << one.stats.dump();
  EXPECT_EQ(one.stats["foreign_in"], 1) << one.stats.dump();
}

TEST(Live, AModeTheModelCannotDanceOrABadAddressIsRefused) {
  const auto solo = test::run_chor(fmt::format("live --model {} --mode partner --osc 127.0.0.1:9000 --listen 0 --seconds 1", kSolo));
  EXPECT_EQ(solo.exit_code, 2) << solo.output;
  EXPECT_NE(solo.output.find("is a solo model: chor live dances with a partner model"), std::string::npos) << solo.output;
  const auto duet = test::run_chor(fmt::format("live --model {} --mode shadow --osc 127.0.0.1:9000 --listen 0", kDuet));
  EXPECT_EQ(duet.exit_code, 2) << duet.output;
  EXPECT_NE(duet.output.find("is a partner model: it dances --mode partner"), std::string::npos) << duet.output;
  const auto follow = test::run_chor(fmt::format("live --model {} --mode shadow --follow 2 --osc 127.0.0.1:9000 --listen 0", kSolo));
  EXPECT_EQ(follow.exit_code, 2) << follow.output;
  EXPECT_NE(follow.output.find("--follow: 2 is not from 0 to 1"), std::string::npos) << follow.output;
  const auto listen = test::run_chor(fmt::format("live --model {} --osc 127.0.0.1:9000 --listen 99999", kDuet));
  EXPECT_EQ(listen.exit_code, 2) << listen.output;
  EXPECT_NE(listen.output.find("--listen: '99999' has port '99999'"), std::string::npos) << listen.output;
  const auto osc = test::run_chor(fmt::format("live --model {} --osc nowhere --listen 0", kDuet));
  EXPECT_EQ(osc.exit_code, 2) << osc.output;
  EXPECT_NE(osc.output.find("--osc: 'nowhere' is not HOST:PORT"), std::string::npos) << osc.output;
}

}  // namespace
}  // namespace chor

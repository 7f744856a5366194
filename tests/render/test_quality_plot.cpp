// chor plot quality: the benchmark's page from an eval.json, and errors that
// name the file and the field of a malformed one.

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "eval/quality.hpp"
#include "render/quality_plot.hpp"
#include "test_util.hpp"

namespace chor::render {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Three minutes of a model against real dance: stretch 1-3 cm against real's 1 cm.
json small_eval() {
  eval::MethodQuality model{"model", "MDN model", {2, 1.2, 0, 0, 150, 0.05, 0.2, 60, 20}, {}};
  for (int m = 1; m <= 3; ++m) {
    eval::MinuteFigures f;
    f.minute = m;
    f.seconds = 120;
    f.clips = 2;
    f.figures = {static_cast<double>(m), 1.0 + 0.1 * m, 0, 0, 140, 0.05, 0.2, 50.0 + m, 20};
    model.minutes.push_back(f);
  }
  const eval::QualityFigures real{1, 1, 0, 0, 100, 0.05, 0.1, 40, 20};
  json minutes = json::array(), checks = json::array();
  for (const auto& m : model.minutes) minutes.push_back(eval::to_json(m));
  for (const auto& t : eval::quality_targets(model, real, nullptr, nullptr)) checks.push_back(eval::to_json(t));
  return {{"format", "chor.eval"},
          {"model", {{"run", "models/test"}, {"checkpoint", "best"}, {"step", 1}}},
          {"date", "2026-01-02"},
          {"settings",
           {{"primes", 1}, {"variations", 2}, {"seconds", 180}, {"rigid", true}, {"hold_bones", false},
            {"sampling", {{"temperature", 1}, {"sigma_scale", 1}, {"most_likely", false}, {"noise_frames", 12}}}}},
          {"methods",
           {{"model", {{"label", "MDN model"}, {"over_minutes", minutes}}},
            {"real", {{"label", "real held-out"}, {"over_minutes", nullptr}, {"distribution", {{"fid_k", 40}, {"fid_g", 20}}}}}}},
          {"targets", {{"method", "model"}, {"checks", checks}}}};
}

TEST(PlotQuality, APanelPerMeasureWithRealDanceAndTheTarget) {
  const Figure f = quality_figure(small_eval(), "eval.json");
  ASSERT_EQ(f.panels.size(), 8u);
  EXPECT_EQ(f.columns, 2);
  EXPECT_NE(f.title.find("models/test"), std::string::npos) << f.title;
  EXPECT_NE(f.title.find("2026-01-02"), std::string::npos) << f.title;
  EXPECT_NE(f.subtitle.find("--rigid --noise-frames 12"), std::string::npos) << f.subtitle;
  const Panel& stretch = f.panels[0];
  EXPECT_EQ(stretch.title, "Rigid-body stretch");
  ASSERT_EQ(stretch.lines.size(), 2u) << "the model's line and real's level";
  EXPECT_EQ(stretch.lines[0].y, (std::vector<double>{1, 2, 3}));
  EXPECT_TRUE(stretch.lines[1].dashed);
  EXPECT_EQ(stretch.lines[1].y, (std::vector<double>{1, 1}));
  ASSERT_EQ(stretch.bands.size(), 1u);
  EXPECT_DOUBLE_EQ(stretch.bands[0].hi, 2) << "at most 2x real's 1 cm";
  EXPECT_NE(stretch.note.find("not met (2/3 min met, worst minute 3)"), std::string::npos) << stretch.note;
  EXPECT_GE(stretch.y.hi, 3);
  const Panel& speed = f.panels[1];
  ASSERT_EQ(speed.bands.size(), 1u);
  EXPECT_DOUBLE_EQ(speed.bands[0].lo, 0.7);
  EXPECT_DOUBLE_EQ(speed.bands[0].hi, 1.5);
  EXPECT_EQ(speed.note, "met");
  for (double t : axis_ticks(stretch.x, 2)) EXPECT_EQ(t, std::round(t)) << "minutes are whole";
  EXPECT_EQ(axis_ticks(stretch.x, 2), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(stretch.y.scale, Scale::Linear);
  const Panel& fid_k = f.panels[4];
  EXPECT_NE(fid_k.note.find("not measured"), std::string::npos) << fid_k.note;
  EXPECT_EQ(fid_k.lines.back().y, (std::vector<double>{40, 40})) << "real dance's FID as context";
}

TEST(PlotQuality, TheClassifierTestGetsAPanelWhereTheReportHasIt) {
  json eval = small_eval();
  const auto test = [](double all, double pose) {
    return json{{"windows", 100}, {"accuracy", all},
                {"groups", {{"pose", pose}, {"speed", 0.8}, {"acceleration", 0.9}, {"jerk", 0.95}, {"root_path", 0.6}}}};
  };
  eval["methods"]["model"]["classifier"] = test(0.97, 0.92);
  eval["methods"]["real"]["classifier"] = test(0.70, 0.71);
  const Figure f = quality_figure(eval, "eval.json");
  ASSERT_EQ(f.panels.size(), 9u);
  const Panel& p = f.panels[8];
  ASSERT_EQ(p.lines.size(), 2u);
  EXPECT_EQ(p.lines[0].y, (std::vector<double>{0.97, 0.92, 0.8, 0.9, 0.95, 0.6}));
  EXPECT_DOUBLE_EQ(p.lines[1].y[0], 0.70);
  EXPECT_EQ(p.bands.at(0).hi, 0.85);
  EXPECT_NE(p.note.find("not met"), std::string::npos);
  eval["methods"]["model"]["classifier"]["groups"].erase("jerk");
  EXPECT_THROW(
      try { quality_figure(eval, "eval.json"); } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("methods.model.classifier.groups.jerk"), std::string::npos) << e.what();
        throw;
      },
      InputError);
}

TEST(PlotQuality, AMinuteThatDwarfsTheRestTurnsTheAxisLogarithmic) {
  json eval = small_eval();
  eval["methods"]["model"]["over_minutes"][1]["fid_k"] = 5000;  // 100x the other minutes' 51-53
  const Figure f = quality_figure(eval, "eval.json");
  EXPECT_EQ(f.panels[4].y.scale, Scale::Symlog);
  EXPECT_GE(f.panels[4].y.hi, 5000);
  EXPECT_EQ(f.panels[5].y.scale, Scale::Linear) << "FID_g is untouched";
}

TEST(PlotQuality, CliWritesThePngOfTheAskedSizeAndNamesBadFields) {
  test::TempDir tmp;
  const fs::path good = tmp.file("eval.json", small_eval().dump());
  const std::string png = (tmp.path / "quality.png").string();
  test::CliResult r = test::run_chor("plot quality " + good.string() + " -o " + png + " --size 900x700");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string bytes = read_file(png);
  ASSERT_GT(bytes.size(), 24u);
  ASSERT_EQ(bytes.substr(1, 3), "PNG");
  auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned char>(bytes[at]) << 24) | (static_cast<unsigned char>(bytes[at + 1]) << 16) |
           (static_cast<unsigned char>(bytes[at + 2]) << 8) | static_cast<unsigned char>(bytes[at + 3]);
  };
  EXPECT_EQ(be32(16), 900u) << "IHDR width";
  EXPECT_EQ(be32(20), 700u) << "IHDR height";

  json bad = small_eval();
  bad["methods"]["model"]["over_minutes"][1]["speed_mps"] = "fast";
  const fs::path broken = tmp.file("broken.json", bad.dump());
  r = test::run_chor("plot quality " + broken.string() + " -o " + png);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(broken.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("methods.model.over_minutes[1].speed_mps"), std::string::npos) << r.output;

  json old = small_eval();
  old.erase("targets");
  const fs::path untargeted = tmp.file("old.json", old.dump());
  r = test::run_chor("plot quality " + untargeted.string() + " -o " + png);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("targets"), std::string::npos) << r.output;

  r = test::run_chor("plot quality " + tmp.file("text.json", "{cut").string() + " -o " + png);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("text.json"), std::string::npos) << r.output;
  r = test::run_chor("plot quality " + good.string() + " -o " + (tmp.path / "q.pdf").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

}  // namespace
}  // namespace chor::render

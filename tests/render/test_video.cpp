// Videos and contact sheets as files: what ffprobe reports of an mp4 and a gif
// matches the clip, a sheet has the asked layout, outputs appear whole or not
// at all, and the verb's errors exit as the CLI promises.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "render/video.hpp"
#include "render_util.hpp"

namespace chor::render {
namespace {

namespace fs = std::filesystem;
using test::run_chor;

// stdout of a shell command.
std::string capture(const std::string& cmd) {
  std::unique_ptr<FILE, int (*)(FILE*)> p(popen(cmd.c_str(), "r"), pclose);
  std::string out;
  char buf[512];
  while (p && fgets(buf, sizeof buf, p.get())) out += buf;
  return out;
}

// "frames,rate" of the first video stream, by decoding every frame.
std::string probe(const fs::path& file) {
  std::string s = capture(fmt::format("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                      "stream=nb_read_frames,r_frame_rate,width,height -of csv=p=0 '{}'",
                                      file.string()));
  while (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

// Only the expected names in `dir`: no temporaries left behind.
std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(RenderVideo, AnMp4AndAGifHaveTheClipsFramesAndRate) {
  const test::TempDir tmp;
  const auto clip = test::saved_clip(tmp.path, 25, 1.2);  // 30 frames; 25 fps is exact in a gif's centiseconds
  const auto out = tmp.path / "out";
  fs::create_directories(out);
  for (const char* ext : {"mp4", "gif"}) {
    const auto file = out / fmt::format("wave.{}", ext);
    const auto r = run_chor(fmt::format("render {} -o {} --size 160x120 --trails -q", clip.string(), file.string()));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(probe(file), "160,120,25/1,30") << ext;
  }
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"wave.gif", "wave.mp4"}));
}

TEST(RenderVideo, EncodingInProcessWritesEveryFrameOrNothing) {
  const test::TempDir tmp;
  const auto mp4 = tmp.path / "grey.mp4";
  auto grey = [](cairo_t* cr, std::size_t t) {
    cairo_set_source_rgb(cr, 0.1 * static_cast<double>(t), 0.5, 0.5);
    cairo_paint(cr);
  };
  encode_video(mp4, OutputKind::Mp4, {32, 32, 10, 5}, grey);
  EXPECT_EQ(probe(mp4), "32,32,10/1,5");
  // A frame that cannot be drawn stops the encoder and leaves no file, not half a video.
  const auto broken = tmp.path / "broken.gif";
  EXPECT_THROW(encode_video(broken, OutputKind::Gif, {32, 32, 10, 5},
                            [&](cairo_t* cr, std::size_t t) {
                              if (t == 3) throw std::runtime_error("no frame 3");
                              grey(cr, t);
                            }),
               std::runtime_error);
  EXPECT_EQ(names_in(tmp.path), (std::vector<std::string>{"grey.mp4"}));
  EXPECT_THROW(encode_video(tmp.path / "odd.mp4", OutputKind::Mp4, {33, 32, 10, 5}, grey), ParameterError);
  EXPECT_THROW(encode_video(tmp.path / "x.mp4", OutputKind::Mp4, {32, 32, 10, 5, "/nonexistent/ffmpeg"}, grey),
               EncoderError);
}

TEST(RenderVideo, AContactSheetHasTheAskedLayout) {
  EXPECT_EQ(sheet_frames(100, 5), (std::vector<std::size_t>{0, 25, 50, 74, 99}));
  EXPECT_EQ(sheet_frames(3, 12), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_EQ(sheet_frames(40, 1), (std::vector<std::size_t>{0}));
  const test::TempDir tmp;
  const auto clip = test::saved_clip(tmp.path, 30, 2);
  const auto png = tmp.path / "sheet.png";
  const auto r = run_chor(fmt::format("render {} -o {} --size 160x120 --sheet 6", clip.string(), png.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  Surface sheet(cairo_image_surface_create_from_png(png.c_str()));
  ASSERT_EQ(cairo_surface_status(sheet.get()), CAIRO_STATUS_SUCCESS);
  EXPECT_EQ(cairo_image_surface_get_width(sheet.get()), 3 * 160);
  EXPECT_EQ(cairo_image_surface_get_height(sheet.get()), 2 * 120);
  // Every cell holds a figure in the first file's colour.
  cairo_surface_t* s = sheet.get();
  if (cairo_image_surface_get_format(s) != CAIRO_FORMAT_RGB24 && cairo_image_surface_get_format(s) != CAIRO_FORMAT_ARGB32)
    FAIL() << "unexpected PNG format";
  for (int cell = 0; cell < 6; ++cell) {
    int ink = 0;
    for (int y = 20; y < 100; ++y)  // below the legend, above the clock
      for (int x = 0; x < 160; ++x) ink += test::near(test::pixel(s, cell % 3 * 160 + x, cell / 3 * 120 + y), palette(0));
    EXPECT_GT(ink, 30) << "cell " << cell;
  }
}

TEST(RenderCli, BadParametersExit2AndBadInputsExit1) {
  const test::TempDir tmp;
  const auto clip = test::saved_clip(tmp.path, 30, 1);
  auto run = [&](const std::string& args) { return run_chor("render " + clip.string() + " " + args); };
  auto r = run("-o " + (tmp.path / "out.avi").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("-o"), std::string::npos) << r.output;
  r = run("-o " + (tmp.path / "no-such-folder" / "out.mp4").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("no-such-folder"), std::string::npos) << r.output;
  for (const char* size : {"10x10", "640", "5000x480", "axb"}) {
    r = run(fmt::format("-o {} --size {}", (tmp.path / "out.png").string(), size));
    EXPECT_EQ(r.exit_code, 2) << size;
    EXPECT_NE(r.output.find("--size"), std::string::npos) << r.output;
  }
  r = run("-o " + (tmp.path / "out.mp4").string() + " --size 161x120");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = run("-o " + (tmp.path / "out.png").string() + " --sheet 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  for (const char* cut : {"--start 5", "--start -1", "--start 1e300", "--start 0.5 --end 0.2"}) {
    r = run("-o " + (tmp.path / "out.png").string() + " " + cut);
    EXPECT_EQ(r.exit_code, 2) << cut << ": " << r.output;
  }
  r = run("-o " + (tmp.path / "cut.png").string() + " --start 0.2 --end 0.5");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("9 frames"), std::string::npos) << r.output;
  const auto missing = tmp.path / "nope.bvh";
  r = run_chor(fmt::format("render {} -o {}", missing.string(), (tmp.path / "out.png").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(missing.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(tmp.path / "out.png"));
}

// Runs chor with PATH replaced, to stand in for a missing or failing ffmpeg.
test::CliResult run_with_path(const std::string& path, const std::string& args) {
  return test::run_shell(fmt::format("PATH='{}' {} {}", path, CHOR_BINARY, args));
}

TEST(RenderCli, AMissingOrFailingFfmpegSaysSoAndLeavesNoFile) {
  const test::TempDir tmp;
  const auto clip = test::saved_clip(tmp.path, 30, 1);
  const auto out = tmp.path / "out";
  fs::create_directories(out);
  const auto mp4 = out / "out.mp4";
  auto r = run_with_path((tmp.path / "empty").string(), fmt::format("render {} -o {} --size 160x120", clip.string(), mp4.string()));
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("not found on PATH"), std::string::npos) << r.output;
  // An ffmpeg that reads a little, complains and fails.
  const auto bin = tmp.path / "bin";
  fs::create_directories(bin);
  std::ofstream(bin / "ffmpeg") << "#!/bin/sh\nhead -c 1000 >/dev/null\necho 'Unknown encoder libx264' >&2\nexit 1\n";
  fs::permissions(bin / "ffmpeg", fs::perms::owner_all);
  r = run_with_path(bin.string() + ":/usr/bin:/bin", fmt::format("render {} -o {} --size 160x120", clip.string(), mp4.string()));
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("Unknown encoder libx264"), std::string::npos) << r.output;
  EXPECT_TRUE(names_in(out).empty()) << fmt::format("{}", fmt::join(names_in(out), " "));
}

}  // namespace
}  // namespace chor::render

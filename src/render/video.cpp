#include "render/video.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"

extern char** environ;

namespace chor::render {

namespace fs = std::filesystem;

namespace {

// ffmpeg's name for cairo's RGB24 pixels: 32-bit words 0x00RRGGBB in native byte order.
const char* raw_pixel_format() { return std::endian::native == std::endian::little ? "bgr0" : "0rgb"; }

// The last lines of a text (ffmpeg's stderr), enough to say what went wrong.
std::string tail(const std::string& text, std::size_t max_chars = 1500) {
  std::string t = text.size() > max_chars ? "..." + text.substr(text.size() - max_chars) : text;
  while (!t.empty() && (t.back() == '\n' || t.back() == '\r')) t.pop_back();
  return t;
}

// One ffmpeg process reading raw frames on its stdin; its stderr goes to an
// unnamed temporary file (read after it exits, so a chatty ffmpeg cannot
// block on a full pipe while we block writing frames to it).
class FfmpegProcess {
 public:
  FfmpegProcess(const std::string& program, const std::vector<std::string>& args) : program_(program) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw EncoderError(fmt::format("ffmpeg: cannot make a pipe: {}", std::strerror(errno)));
    stdin_ = fds[1];
    log_ = std::tmpfile();
    if (!log_) {
      ::close(fds[0]);
      throw EncoderError("ffmpeg: cannot make a temporary file for its messages");
    }
    ::fcntl(::fileno(log_), F_SETFD, FD_CLOEXEC);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[0], 0);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, ::fileno(log_), 2);
    std::vector<char*> argv{const_cast<char*>(program.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int rc = ::posix_spawnp(&pid_, program.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[0]);
    if (rc != 0) {
      cleanup();
      throw EncoderError(rc == ENOENT ? fmt::format("{}: {}: mp4 and gif need the ffmpeg program "
                                                    "(apt-get install ffmpeg); a .png contact sheet does not",
                                                    program, program.find('/') == std::string::npos
                                                                 ? "not found on PATH" : "no such program")
                                      : fmt::format("{}: cannot start: {}", program, std::strerror(rc)));
    }
    // A dead ffmpeg should fail our write with EPIPE, not kill us.
    std::signal(SIGPIPE, SIG_IGN);
  }
  FfmpegProcess(const FfmpegProcess&) = delete;
  FfmpegProcess& operator=(const FfmpegProcess&) = delete;
  ~FfmpegProcess() {
    if (pid_ > 0) {  // abandoned (an exception): stop it and reap it
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    cleanup();
  }

  void write(const unsigned char* data, std::size_t size) {
    while (size > 0) {
      const ssize_t n = ::write(stdin_, data, size);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {  // it stopped reading: its exit status and messages say why
        finish();
        throw EncoderError(fmt::format("{} stopped reading frames", program_));
      }
      data += n, size -= static_cast<std::size_t>(n);
    }
  }

  // Closes its input and waits; EncoderError with its messages unless it succeeded.
  void finish() {
    if (stdin_ >= 0) ::close(stdin_), stdin_ = -1;
    if (pid_ <= 0) throw EncoderError(fmt::format("{} has already exited", program_));
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
    const std::string how = WIFEXITED(status) ? fmt::format("exit status {}", WEXITSTATUS(status))
                                              : fmt::format("signal {}", WTERMSIG(status));
    throw EncoderError(fmt::format("{} failed ({}): {}", program_, how, tail(messages())));
  }

 private:
  std::string messages() {
    std::string text;
    std::rewind(log_);
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, log_)) > 0;) text.append(buf, n);
    return text;
  }
  void cleanup() {
    if (stdin_ >= 0) ::close(stdin_), stdin_ = -1;
    if (log_) std::fclose(log_), log_ = nullptr;
  }

  std::string program_;
  pid_t pid_ = -1;
  int stdin_ = -1;
  std::FILE* log_ = nullptr;
};

std::vector<std::string> raw_input_args(const VideoSettings& s) {
  return {"-hide_banner", "-loglevel", "error", "-y",
          "-f", "rawvideo", "-pix_fmt", raw_pixel_format(),
          "-video_size", fmt::format("{}x{}", s.width, s.height), "-framerate", fmt::format("{:.10g}", s.fps),
          "-i", "-"};
}

// Draws every frame and hands its pixels to ffmpeg.
void pipe_frames(FfmpegProcess& ffmpeg, const VideoSettings& s, const DrawFrame& draw) {
  Surface surface = make_surface(s.width, s.height);
  cairo_t* cr = cairo_create(surface.get());
  const int stride = cairo_image_surface_get_stride(surface.get());
  try {
    for (std::size_t t = 0; t < s.frames; ++t) {
      draw(cr, t);
      cairo_surface_flush(surface.get());
      const unsigned char* data = cairo_image_surface_get_data(surface.get());
      for (int y = 0; y < s.height; ++y)
        ffmpeg.write(data + static_cast<std::size_t>(y) * stride, static_cast<std::size_t>(s.width) * 4);
    }
  } catch (...) {
    cairo_destroy(cr);
    throw;
  }
  cairo_destroy(cr);
  ffmpeg.finish();
}

std::vector<std::string> with(std::vector<std::string> args, const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

void encode_mp4(const fs::path& tmp, const VideoSettings& s, const DrawFrame& draw) {
  FfmpegProcess ffmpeg(s.ffmpeg, with(raw_input_args(s), {"-c:v", "libx264", "-preset", "veryfast", "-crf", "20",
                                                           "-pix_fmt", "yuv420p", "-movflags", "+faststart",
                                                           tmp.string()}));
  pipe_frames(ffmpeg, s, draw);
}

// Two passes, so that memory stays bounded however long the clip: the palette
// from every frame, then the frames mapped onto it.
void encode_gif(const fs::path& tmp, const VideoSettings& s, const DrawFrame& draw) {
  const fs::path palette = tmp.string() + ".palette.png";
  try {
    FfmpegProcess first(s.ffmpeg, with(raw_input_args(s), {"-vf", "palettegen=stats_mode=full", palette.string()}));
    pipe_frames(first, s, draw);
    FfmpegProcess second(s.ffmpeg, with(raw_input_args(s), {"-i", palette.string(), "-lavfi",
                                                             "[0:v][1:v]paletteuse=dither=sierra2_4a", "-loop", "0",
                                                             tmp.string()}));
    pipe_frames(second, s, draw);
  } catch (...) {
    std::error_code ec;
    fs::remove(palette, ec);
    throw;
  }
  std::error_code ec;
  fs::remove(palette, ec);
}

cairo_status_t append_bytes(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

OutputKind output_kind(const fs::path& out, const std::string& flag) {
  std::string ext = out.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".mp4") return OutputKind::Mp4;
  if (ext == ".gif") return OutputKind::Gif;
  if (ext == ".png") return OutputKind::Png;
  throw ParameterError(fmt::format("{} {}: the extension picks the output: .mp4 (video), .gif (animation) or .png "
                                   "(contact sheet)",
                                   flag, out.string()));
}

Surface make_surface(int width, int height) {
  Surface s(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height));
  if (cairo_surface_status(s.get()) != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(fmt::format("cairo: cannot make a {}x{} image: {}", width, height,
                                         cairo_status_to_string(cairo_surface_status(s.get()))));
  return s;
}

void encode_video(const fs::path& out, OutputKind kind, const VideoSettings& s, const DrawFrame& draw) {
  if (kind == OutputKind::Mp4 && (s.width % 2 || s.height % 2))
    throw ParameterError(fmt::format("--size {}x{}: mp4 (yuv420p) needs an even width and height", s.width, s.height));
  if (s.frames == 0) throw ParameterError("nothing to render: the scene has no frames");
  write_via_temp(out, [&](const fs::path& tmp) {
    if (kind == OutputKind::Mp4) encode_mp4(tmp, s, draw);
    else encode_gif(tmp, s, draw);
  });
}

std::vector<std::size_t> sheet_frames(std::size_t frames, std::size_t count) {
  count = std::min(count, frames);
  std::vector<std::size_t> picks;
  for (std::size_t i = 0; i < count; ++i)
    picks.push_back(count == 1 ? 0 : static_cast<std::size_t>(std::llround(static_cast<double>(i) * (frames - 1) / (count - 1))));
  return picks;
}

SheetLayout sheet_layout(std::size_t count, int width, int height) {
  SheetLayout best;
  double best_err = 1e300;
  for (int c = static_cast<int>(count); c >= 1; --c) {  // wider first: a tie goes to landscape
    const int r = static_cast<int>((count + c - 1) / c);
    if (static_cast<std::size_t>((c) * (r - 1)) >= count) continue;  // a whole empty row
    const double aspect = static_cast<double>(c) * width / (static_cast<double>(r) * height);
    const double err = std::abs(std::log(aspect / (4.0 / 3.0)));
    if (err < best_err - 1e-9) best = {c, r}, best_err = err;
  }
  return best;
}

void write_contact_sheet(const fs::path& out, const std::vector<std::size_t>& frames, int width, int height,
                         const DrawFrame& draw) {
  if (frames.empty()) throw ParameterError("nothing to render: the scene has no frames");
  const SheetLayout layout = sheet_layout(frames.size(), width, height);
  Surface sheet = make_surface(layout.columns * width, layout.rows * height);
  cairo_t* cr = cairo_create(sheet.get());
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    cairo_save(cr);
    cairo_translate(cr, static_cast<double>(i % layout.columns) * width, static_cast<double>(i / layout.columns) * height);
    draw(cr, frames[i]);
    cairo_restore(cr);
  }
  cairo_destroy(cr);
  write_png(out, sheet.get());
}

void write_png(const fs::path& out, cairo_surface_t* surface) {
  std::string bytes;
  if (cairo_surface_write_to_png_stream(surface, append_bytes, &bytes) != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(fmt::format("{}: cairo could not encode the PNG", out.string()));
  write_file_atomic(out, bytes);
}

}  // namespace chor::render

// chor studio: a local web app (served by this program) in which a
// choreographer opens recordings and sessions, plays them in 3D, primes the
// model with a phrase, generates and compares continuations, keeps one into a
// session and exports the piece.
#include <pthread.h>

#include <csignal>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "common/errors.hpp"
#include "serve/server.hpp"
#include "serve/studio.hpp"

namespace chor::cli {

namespace fs = std::filesystem;

namespace {

struct StudioArgs {
  std::string model, checkpoint = "best", host = "127.0.0.1", assets, vocabulary;
  std::vector<std::string> data;
  int port = 8080;
  bool no_model = false;
};

// A shipped model (models/NAME) in the working folder or the source tree; empty when neither has it.
std::string shipped(const std::string& name) {
  for (const fs::path& p : {fs::path("models") / name, fs::path(CHOR_SOURCE_DIR) / "models" / name})
    if (fs::exists(p / "config.json")) return p.string();
  return "";
}

void run_studio(const StudioArgs& a) {
  serve::StudioConfig config;
  config.model = a.no_model ? "" : (a.model.empty() ? shipped("cmu-dance") : a.model);
  config.vocabulary = a.no_model ? "" : (a.vocabulary.empty() ? shipped("cmu-vocabulary") : a.vocabulary);
  config.checkpoint = a.checkpoint;
  for (const std::string& d : a.data) config.data.emplace_back(d);
  if (config.data.empty()) config.data.emplace_back("out");
  config.assets = a.assets.empty() ? fs::path(CHOR_WEB_ASSETS) : fs::path(a.assets);
  if (!fs::exists(config.assets / "index.html"))
    throw ParameterError(fmt::format("--assets: {} holds no index.html (the web front end)", config.assets.string()));
  if (!fs::exists(config.assets / "node_modules/three/build/three.module.js"))
    fmt::print(stderr, "chor studio: warning: {} has no node_modules/three (run npm ci --prefix web); the 3D view will not load\n",
               config.assets.string());

  // SIGINT and SIGTERM go to one watcher thread, which stops the server: the
  // jobs are cancelled and joined, the sessions stay as their last complete step.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);  // before any thread starts: they inherit it

  serve::Studio studio(config);
  serve::Server server(studio);
  const int port = server.bind(a.host, a.port);
  if (studio.model())
    fmt::print("model  {} ({} checkpoint, step {})\n", studio.model()->run.string(), studio.model()->checkpoint,
               studio.model()->network.step);
  else
    fmt::print("model  none: viewing only (give --model RUN to generate)\n");
  if (studio.vocabulary().model)
    fmt::print("vocabulary {}: {} symbols\n", studio.vocabulary().model->run.string(),
               studio.vocabulary().symbols.symbols.size());
  for (std::size_t i = 0; i < config.data.size(); ++i)
    fmt::print("data   {} as {}\n", config.data[i].string(), studio.data_labels()[i]);
  fmt::print("sessions in {}\n", studio.sessions_folder().string());
  fmt::print("chor studio: open http://{}:{}/  (Ctrl-C stops it)\n", a.host, port);
  std::fflush(stdout);

  std::thread watcher([&] {
    int signal = 0;
    sigwait(&stop_signals, &signal);
    server.stop();
  });
  server.run();
  pthread_kill(watcher.native_handle(), SIGTERM);  // wakes the watcher if the server stopped on its own
  watcher.join();
  studio.jobs().shutdown();
  fmt::print("chor studio: stopped\n");
}

}  // namespace

void add_studio_command(CLI::App& app) {
  auto a = std::make_shared<StudioArgs>();
  CLI::App* cmd = app.add_subcommand("studio", "A local web studio: view, generate, compare, keep into sessions, export");
  cmd->add_option("--model", a->model, "Run folder to generate with (default: the shipped models/cmu-dance)");
  cmd->add_option("--checkpoint", a->checkpoint, "best or latest")->capture_default_str()->check(CLI::IsMember({"best", "latest"}));
  cmd->add_option("--vocabulary", a->vocabulary,
                  "Vocabulary run for the score strip, the palette and composing (default: the shipped "
                  "models/cmu-vocabulary)");
  cmd->add_flag("--no-model", a->no_model, "Viewing only: load no model and no vocabulary");
  cmd->add_option("--data", a->data,
                  "Folder of recordings, corpora and sessions the studio may open (repeatable; default out/); "
                  "sessions are made in the first one's sessions/");
  cmd->add_option("--host", a->host, "Address to listen on (anything but 127.0.0.1 exposes your files)")
      ->capture_default_str();
  cmd->add_option("--port", a->port, "Port to listen on (0: any free port)")->capture_default_str();
  cmd->add_option("--assets", a->assets, "Folder of the web front end (default: the source tree's web/)");
  cmd->callback([a] { run_studio(*a); });
}

}  // namespace chor::cli

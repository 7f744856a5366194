// chor: learn a choreographer's movement language and generate dance in it.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "common/errors.hpp"
#include "train/collective.hpp"
#include "train/trainer.hpp"

int main(int argc, char** argv) {
  CLI::App app{"chor: learns a choreographer's movement language from motion capture and generates new dance in it"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "chor 0.1.0");
  chor::cli::add_import_command(app);
  chor::cli::add_info_command(app);
  chor::cli::add_train_command(app);
  chor::cli::add_bench_command(app);
  chor::cli::add_generate_command(app);
  chor::cli::add_session_command(app);
  chor::cli::add_eval_command(app);
  chor::cli::add_plot_command(app);
  chor::cli::add_studio_command(app);
  chor::cli::add_render_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const chor::train::PeerFailed&) {
    return 1;  // another rank of the job failed and said why
  } catch (const chor::InputError& e) {
    fmt::print(stderr, "{}: error: {}\n", chor::error_source(), e.what());
    return 1;
  } catch (const chor::ParameterError& e) {
    fmt::print(stderr, "{}: error: {}\n", chor::error_source(), e.what());
    return 2;
  } catch (const chor::train::TrainingError& e) {
    fmt::print(stderr, "{}: error: {}\n", chor::error_source(), e.what());
    return 4;
  } catch (const std::exception& e) {
    fmt::print(stderr, "{}: error: {}\n", chor::error_source(), e.what());
    return 3;
  }
  return 0;
}

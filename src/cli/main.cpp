// chor: learn a choreographer's movement language and generate dance in it.
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "common/errors.hpp"
#include "train/collective.hpp"
#include "train/trainer.hpp"

namespace chor::cli {

int report_error(std::exception_ptr error) {
  auto print = [](const std::exception& e) { fmt::print(stderr, "{}: error: {}\n", error_source(), e.what()); };
  try {
    std::rethrow_exception(error);
  } catch (const train::PeerFailed&) {
    return 1;  // another rank of the job failed and said why
  } catch (const InputError& e) {
    print(e);
    return 1;
  } catch (const ParameterError& e) {
    print(e);
    return 2;
  } catch (const train::TrainingError& e) {
    print(e);
    return 4;
  } catch (const std::exception& e) {
    print(e);
    return 3;
  }
}

}  // namespace chor::cli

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
  chor::cli::add_replay_command(app);
  chor::cli::add_live_command(app);
  chor::cli::add_vocab_command(app);
  chor::cli::add_notate_command(app);
  chor::cli::add_compose_command(app);
  // Only training (and its benchmark) spreads over the ranks of an mpirun
  // job; every other verb would run N times over the same files.
  const std::string verb = argc > 1 ? argv[1] : "";
  if (chor::train::launcher_job_size() > 1 && verb != "train" && verb != "bench" && verb.rfind('-', 0) != 0) {
    fmt::print(stderr, "chor: error: chor {} runs as one process: start it without mpirun (only train and bench "
                       "run data-parallel)\n",
               verb);
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const chor::cli::ExitCode& e) {
    return e.code;
  } catch (...) {
    return chor::cli::report_error(std::current_exception());
  }
  return 0;
}

// The chor verbs. Each adds its subcommand to the app; the work is done by
// the library, the CLI only parses flags and prints.
#pragma once
#include <exception>

#include <CLI/CLI.hpp>

namespace chor::cli {

// Prints an error as "<source>: error: <message>" and gives its exit code:
// 1 bad input, 2 bad parameters, 3 anything else, 4 training stopped (NaN).
// Another rank's failure (train::PeerFailed) prints nothing and gives 1.
int report_error(std::exception_ptr error);

// Thrown by a verb that has already reported its error: main exits with it.
struct ExitCode {
  int code;
};

void add_import_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_generate_command(CLI::App& app);
void add_session_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_studio_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_replay_command(CLI::App& app);
void add_live_command(CLI::App& app);
void add_vocab_command(CLI::App& app);
void add_notate_command(CLI::App& app);
void add_compose_command(CLI::App& app);

}  // namespace chor::cli

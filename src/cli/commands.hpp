// The chor verbs. Each adds its subcommand to the app; the work is done by
// the library, the CLI only parses flags and prints.
#pragma once
#include <CLI/CLI.hpp>

namespace chor::cli {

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

}  // namespace chor::cli

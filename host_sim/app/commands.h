// Subcommands of the `slowfeat` program. Each lives in its own cmd_<name>.cpp and registers
// itself on the app; its callback does the work and throws std::runtime_error (or
// sf::host::UsageError) with a message naming the flag, file or value at fault.
// main() prints "slowfeat: error: <message>" and exits 1 (2 for usage errors).
#pragma once

#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace sf {
namespace app {

// A bad flag value or combination (exit status 2, like CLI11's own parse errors).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Where a command stores its process exit status when it is not plain success.
struct ExitStatus {
  int code = 0;
};

// A settings file given on the command line: unreadable -> std::runtime_error (exit 1),
// not JSON -> UsageError (exit 2), both naming the file.
nlohmann::json read_config_file(const std::string& path);

void add_info_command(CLI::App& app, ExitStatus& exit);
void add_selftest_command(CLI::App& app, ExitStatus& exit);
void add_render_command(CLI::App& app, ExitStatus& exit);
void add_rollout_command(CLI::App& app, ExitStatus& exit);
void add_features_command(CLI::App& app, ExitStatus& exit);
void add_net_command(CLI::App& app, ExitStatus& exit);
void add_train_command(CLI::App& app, ExitStatus& exit);
void add_evaluate_command(CLI::App& app, ExitStatus& exit);
void add_collect_command(CLI::App& app, ExitStatus& exit);
void add_run_command(CLI::App& app, ExitStatus& exit);
void add_plan_command(CLI::App& app, ExitStatus& exit);
void add_analyze_command(CLI::App& app, ExitStatus& exit);
void add_report_command(CLI::App& app, ExitStatus& exit);
void add_export_command(CLI::App& app, ExitStatus& exit);
void add_quant_command(CLI::App& app, ExitStatus& exit);
void add_hil_command(CLI::App& app, ExitStatus& exit);

}  // namespace app
}  // namespace sf

// Registration of the safeqp subcommands. Each Add* function adds one
// subcommand to `app`; its callback stores the process exit code in *exit_code.
#ifndef SAFEQP_APPS_COMMANDS_H_
#define SAFEQP_APPS_COMMANDS_H_

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace safeqp::app {

void AddQpCommand(CLI::App& app, int* exit_code);
void AddMapCommand(CLI::App& app, int* exit_code);
void AddRunCommand(CLI::App& app, int* exit_code);
void AddReproduceCommand(CLI::App& app, int* exit_code);
void AddVerifyCommand(CLI::App& app, int* exit_code);
void AddIdentifyCommand(CLI::App& app, int* exit_code);
void AddReplayCommand(CLI::App& app, int* exit_code);
void AddSweepCommand(CLI::App& app, int* exit_code);
void AddBenchCommand(CLI::App& app, int* exit_code);
void AddCompareCommand(CLI::App& app, int* exit_code);

/// The `--set PATH=VALUE` option (repeatable) of every subcommand that reads a
/// scenario: overrides applied by LoadScenarioFile before validation.
void AddSetOption(CLI::App* cmd, std::vector<std::string>* sets);

}  // namespace safeqp::app

#endif  // SAFEQP_APPS_COMMANDS_H_

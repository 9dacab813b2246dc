// safeqp replay CONFIG.yaml -o OUT.h5 [--json] [--model NAME=FILE]...: replays a
// logged multi-agent flight against the simulation (closed loop from the measured
// start, open-loop prediction with the logged v*, the filter recomputed from the
// logged positions and commands). Schema: scenarios/README.md, "Replay configs".
// Exit 0 on success, 1 when the output cannot be written, 2 for bad input.
#include <iostream>
#include <memory>

#include "commands.h"
#include "common.h"
#include "safeqp/ident/replay.h"
#include "safeqp/io/output_guard.h"

namespace safeqp::app {

namespace {

struct ReplayCmdOptions {
  std::string config;
  std::string output;
  std::vector<std::string> models;
  bool json = false;
};

int RunReplay(const ReplayCmdOptions& opt) {
  ident::ReplayConfig config;
  std::vector<LoadMessage> errors, warnings;
  if (!ident::ReadReplayConfig(opt.config, &config, &errors)) {
    for (const LoadMessage& e : errors) std::cerr << e.ToString() << "\n";
    return kExitBadInput;
  }
  for (const std::string& m : opt.models) {
    std::string why;
    if (!ident::AddReplayModel(m, &config, &why)) {
      std::cerr << "safeqp replay: " << why << "\n";
      return kExitBadInput;
    }
  }
  std::vector<std::string> inputs = {opt.config};
  inputs.insert(inputs.end(), opt.models.begin(), opt.models.end());
  if (!CheckOutput(opt.output, inputs)) return kExitBadInput;
  const OutputLock lock(opt.output);
  if (!lock.ok()) {
    std::cerr << lock.error() << "\n";
    return kExitBadInput;
  }
  std::vector<ident::ReplayModel> models;
  std::vector<ident::PhaseLog> logs;
  const bool models_ok = ident::BuildReplayModels(config, &models, &errors);
  const bool log_ok = ident::ReadReplayLog(config, &logs, &errors, &warnings);
  for (const LoadMessage& w : warnings) std::cerr << w.ToString() << "\n";
  if (!models_ok || !log_ok) {
    for (const LoadMessage& e : errors) std::cerr << e.ToString() << "\n";
    return kExitBadInput;
  }
  std::vector<ident::PhaseReplay> phases;
  for (const ident::PhaseLog& log : logs) phases.push_back(ident::ReplayPhase(config, log, models));
  std::string why;
  if (!ident::WriteReplayH5(opt.output, config, phases, &why)) {
    std::cerr << opt.output << ": " << why << "\n";
    return kExitRunFailed;
  }
  if (opt.json) {
    std::cout << ident::ReplayJson(config, phases) << "\n";
  } else {
    std::cout << ident::ReplayText(config, phases) << "written to " << opt.output << "\n";
  }
  return kExitOk;
}

}  // namespace

void AddReplayCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<ReplayCmdOptions>();
  CLI::App* cmd = app.add_subcommand(
      "replay",
      "Replay a logged flight against the simulation: closed loop from the measured start with the "
      "logged "
      "references, open-loop prediction with the logged v*, the filter recomputed from the log");
  cmd->add_option("config", opt->config, "Replay config YAML (scenarios/README.md, Replay configs)")
      ->required();
  cmd->add_option("-o,--output", opt->output,
                  "HDF5 file to write (measured, simulated and recomputed signals)")
      ->required();
  cmd->add_option(
      "--model", opt->models,
      "Also fly this actuation model: NAME=FILE (a linear model file, e.g. from identify), "
      "NAME=paper or NAME=ideal; repeatable");
  cmd->add_flag("--json", opt->json, "Print one JSON object instead of text");
  cmd->callback([opt, exit_code]() { *exit_code = RunReplay(*opt); });
}

}  // namespace safeqp::app

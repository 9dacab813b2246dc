// safeqp identify CONFIG.yaml -o MODEL.yaml [--json] [--report REPORT.h5]:
// identifies a linear actuation model from logged data (identification/README.md)
// and writes it as a model file that scenarios load with
// `actuation: {type: linear, model: MODEL.yaml}`. Exit 0 when a model was written
// (a selected fit that did not converge is a warning, and the model file says
// so), 1 when the model or report could not be written, 2 for bad input
// (config, data, too few samples, non-exciting input).
#include <iostream>
#include <memory>

#include "commands.h"
#include "common.h"
#include "safeqp/ident/identify.h"
#include "safeqp/io/output_guard.h"

namespace safeqp::app {

namespace {

struct IdentifyCmdOptions {
  std::string config;
  std::string output;
  std::string report;
  bool json = false;
};

int RunIdentify(const IdentifyCmdOptions& opt) {
  ident::IdentConfig config;
  std::vector<LoadMessage> errors, warnings;
  if (!ident::ReadIdentConfig(opt.config, &config, &errors, &warnings)) {
    for (const LoadMessage& w : warnings) std::cerr << w.ToString() << "\n";
    for (const LoadMessage& e : errors) std::cerr << e.ToString() << "\n";
    return kExitBadInput;
  }
  // Before fitting (tens of seconds): the outputs overwrite no input and can be written.
  std::vector<std::string> inputs = {opt.config, config.data.file};
  inputs.insert(inputs.end(), config.compare.begin(), config.compare.end());
  if (!CheckOutput(opt.output, inputs)) return kExitBadInput;
  if (!opt.report.empty()) {
    if (opt.report == opt.output || SameFile(opt.report, opt.output)) {
      std::cerr << "--report " << opt.report << ": is the model file -o; choose another name\n";
      return kExitBadInput;
    }
    if (!CheckOutput(opt.report, inputs, "--report")) return kExitBadInput;
  }
  const OutputLock lock(opt.output);
  if (!lock.ok()) {
    std::cerr << lock.error() << "\n";
    return kExitBadInput;
  }
  ident::IdentifyReport report;
  const ident::IdentifyOutcome outcome = ident::Identify(config, &report, &errors);
  for (const LoadMessage& w : warnings) std::cerr << w.ToString() << "\n";
  for (const LoadMessage& w : report.warnings) std::cerr << w.ToString() << "\n";
  if (outcome == ident::IdentifyOutcome::kBadInput) {
    for (const LoadMessage& e : errors) std::cerr << e.ToString() << "\n";
    return kExitBadInput;
  }
  std::string why;
  if (!ident::WriteIdentifiedModel(opt.output, report, &why)) {
    std::cerr << opt.output << ": " << why << "\n";
    return kExitRunFailed;
  }
  if (!opt.report.empty() && !ident::WriteIdentifyH5(opt.report, report, &why)) {
    std::cerr << opt.report << ": " << why << "\n";
    return kExitRunFailed;
  }
  if (opt.json) {
    std::cout << ident::IdentifyJson(report) << "\n";
  } else {
    std::cout << ident::IdentifyText(report) << "model written to " << opt.output << "\n";
    if (!opt.report.empty()) std::cout << "report written to " << opt.report << "\n";
  }
  return kExitOk;
}

}  // namespace

void AddIdentifyCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<IdentifyCmdOptions>();
  CLI::App* cmd =
      app.add_subcommand("identify",
                         "Identify a linear actuation model (v* -> v) from logged data: subspace "
                         "initialisation, stable modal "
                         "form, Ceres output-error fit; writes a model file scenarios can load");
  cmd->add_option("config", opt->config, "Identification config YAML (identification/README.md)")
      ->required();
  cmd->add_option("-o,--output", opt->output,
                  "Model file to write (YAML: name, description, A, B, C)")
      ->required();
  cmd->add_option("--report", opt->report,
                  "Also write an HDF5 report with measured and simulated signals");
  cmd->add_flag("--json", opt->json, "Print one JSON object instead of text");
  cmd->callback([opt, exit_code]() { *exit_code = RunIdentify(*opt); });
}

}  // namespace safeqp::app

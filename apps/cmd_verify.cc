// safeqp verify MODEL.yaml [--json]: checks a linear actuation model file
// against Assumption 1 (Hurwitz A, unit DC gain) and reports the IOS bounds of
// identification/safeqp/ident/verify.h. Exit 0 when Assumption 1 holds, 1 when it
// fails (the report is still printed), 2 for an unreadable or malformed file.
#include <iostream>
#include <memory>

#include "commands.h"
#include "common.h"
#include "safeqp/ident/json.h"
#include "safeqp/ident/model_file.h"
#include "safeqp/ident/verify.h"

namespace safeqp::app {

namespace {

struct VerifyCmdOptions {
  std::string model;
  bool json = false;
  double dc_tolerance = 5e-3;
  double xi_fraction = 0.5;
};

int RunVerify(const VerifyCmdOptions& opt) {
  if (!(opt.dc_tolerance >= 0)) {
    std::cerr << "--dc-tolerance: must be >= 0\n";
    return kExitBadInput;
  }
  if (!(opt.xi_fraction >= 0 && opt.xi_fraction < 1)) {
    std::cerr << "--xi-fraction: must be in [0, 1)\n";
    return kExitBadInput;
  }
  ident::LinearModelFile m;
  std::vector<LoadMessage> errors;
  if (!ident::ReadModelFile(opt.model, &m, &errors)) {
    for (const LoadMessage& e : errors) std::cerr << e.ToString() << "\n";
    return kExitBadInput;
  }
  ident::VerifyOptions vo;
  vo.dc_gain_tolerance = opt.dc_tolerance;
  vo.xi_fraction = opt.xi_fraction;
  const ident::VerifyReport r = ident::VerifyLinearModel(m.A, m.B, m.C, vo);
  if (opt.json) {
    const Json j = {
        {"model", opt.model}, {"name", m.name}, {"verification", ident::VerifyReportJson(r)}};
    std::cout << DumpJson(j) << "\n";
  } else {
    std::cout << opt.model << (m.name.empty() ? "" : " (" + m.name + ")") << "\n"
              << ident::VerifyText(r, "  ");
  }
  return r.passes() ? kExitOk : kExitRunFailed;
}

}  // namespace

void AddVerifyCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<VerifyCmdOptions>();
  CLI::App* cmd = app.add_subcommand(
      "verify",
      "Check a linear actuation model file against Assumption 1 (Hurwitz, unit DC gain) and report "
      "its IOS bounds: Lyapunov gain, peak-to-peak gain, H-infinity norm");
  cmd->add_option("model", opt->model, "Model YAML file (name, description, A, B, C)")->required();
  cmd->add_flag("--json", opt->json, "Print one JSON object instead of text");
  cmd->add_option("--dc-tolerance", opt->dc_tolerance,
                  "Largest accepted |I + C A^-1 B| (default 5e-3, as in scenarios)");
  cmd->add_option(
      "--xi-fraction", opt->xi_fraction,
      "xi of the Lyapunov bound as a fraction of lambda_min(Q), in [0, 1) (default 0.5)");
  cmd->callback([opt, exit_code]() { *exit_code = RunVerify(*opt); });
}

}  // namespace safeqp::app

// safeqp: QP safety filters for multi-agent systems under uncertain actuation.
// Exit codes: 0 ok, 1 run failed, 2 bad input (including bad command lines).
#include <CLI/CLI.hpp>
#include <iostream>

#include "commands.h"
#include "common.h"
#include "safeqp/core/version.h"
#include "safeqp/io/h5_writer.h"

int main(int argc, char** argv) {
  // SIGINT/SIGTERM remove the temporary file of an output being written.
  safeqp::InstallTemporaryCleanup();
  CLI::App app{
      "safeqp: QP-based safety filters (conventional, RP, RPRF) for multi-agent systems "
      "under uncertain actuation dynamics"};
  app.set_version_flag("--version", std::string("safeqp ") + safeqp::kVersion);
  app.require_subcommand(1);
  int exit_code = safeqp::app::kExitOk;
  safeqp::app::AddQpCommand(app, &exit_code);
  safeqp::app::AddMapCommand(app, &exit_code);
  safeqp::app::AddRunCommand(app, &exit_code);
  safeqp::app::AddReproduceCommand(app, &exit_code);
#ifdef SAFEQP_WITH_IDENT
  safeqp::app::AddVerifyCommand(app, &exit_code);
  safeqp::app::AddIdentifyCommand(app, &exit_code);
  safeqp::app::AddReplayCommand(app, &exit_code);
#else
  // Built without the identification module: say so instead of "unknown command".
  for (const char* name : {"verify", "identify", "replay"}) {
    CLI::App* cmd =
        app.add_subcommand(name, "(not built: needs -DSAFEQP_BUILD_IDENT=ON and libceres-dev)");
    cmd->allow_extras();
    cmd->callback([&exit_code, name]() {
      std::cerr << "safeqp " << name
                << ": this safeqp was built without the identification module; "
                << "configure with -DSAFEQP_BUILD_IDENT=ON (needs libceres-dev)\n";
      exit_code = safeqp::app::kExitBadInput;
    });
  }
#endif
  safeqp::app::AddSweepCommand(app, &exit_code);
  safeqp::app::AddBenchCommand(app, &exit_code);
  safeqp::app::AddCompareCommand(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return safeqp::app::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "safeqp: run failed: " << e.what() << "\n";
    return safeqp::app::kExitRunFailed;
  }
  return exit_code;
}

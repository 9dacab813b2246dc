#include "commands.h"
namespace safeqp::app {
void AddIdentifyCommand(CLI::App&, int*) {}
}  // namespace safeqp::app

// A child process spoken to by lines: its stdin and stdout are pipes, its
// stderr is this process's. Used by `safeqp bench --against` to drive the
// benchmark workers of two binaries. Not thread-safe.
#ifndef SAFEQP_APPS_SUBPROCESS_H_
#define SAFEQP_APPS_SUBPROCESS_H_

#include <sys/types.h>

#include <string>
#include <vector>

namespace safeqp::app {

class LineProcess {
 public:
  LineProcess() = default;
  /// Ends the child: closes its stdin, waits up to 2 s, then kills it.
  ~LineProcess();
  LineProcess(const LineProcess&) = delete;
  LineProcess& operator=(const LineProcess&) = delete;

  /// Starts `binary` with `args` (argv[1...]); false with *error when it
  /// cannot be started (not found, not executable).
  bool Start(const std::string& binary, const std::vector<std::string>& args, std::string* error);
  /// Writes `line` and a newline to the child's stdin; false when it is gone.
  bool Send(const std::string& line);
  /// Reads one line (without the newline) from the child's stdout, waiting at
  /// most `timeout_s` seconds; false on end of file or timeout (*timed_out).
  bool ReadLine(std::string* line, double timeout_s, bool* timed_out);
  /// How the child ended ("exited with code 3", "killed by signal 11 (...)"),
  /// after waiting for it up to 2 s (killing it then); "still running" when it has not
  /// ended and could not be waited for.
  std::string EndStatus();

 private:
  pid_t pid_ = -1;
  int to_child_ = -1, from_child_ = -1;
  std::string buffer_;
  bool reaped_ = false;
  int status_ = 0;
};

}  // namespace safeqp::app

#endif  // SAFEQP_APPS_SUBPROCESS_H_

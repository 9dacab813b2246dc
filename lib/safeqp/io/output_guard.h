// Checks on a command's output path before any work, and an exclusive lock
// on it while the command writes.
//
// OutputPathProblem refuses, before fitting or simulating, an output that
// would overwrite one of the command's inputs (the same file, by device and
// inode, whatever the spelling), that is a directory, or whose directory is
// missing or not writable. OutputLock holds flock(LOCK_EX) on "<output>.lock"
// while a command writes <output> (and, for a sweep, its journal): a second
// safeqp writing the same output is refused with a clear message instead of
// mixing its results in. The lock file is removed when the lock is released;
// acquiring it also removes the temporary files ("<output>.tmp-<pid>") that a
// killed writer (SIGKILL, power loss) left beside the output, when that
// process no longer exists.
#ifndef SAFEQP_IO_OUTPUT_GUARD_H_
#define SAFEQP_IO_OUTPUT_GUARD_H_

#include <string>
#include <vector>

namespace safeqp {

/// Empty when `output` can be written; else why not, e.g. "-o x.yaml: is the
/// input x.yaml; choose another output file" or "-o out/x.h5: directory out
/// does not exist". `option` names the option in the message ("-o").
std::string OutputPathProblem(const std::string& output, const std::vector<std::string>& inputs,
                              const std::string& option = "-o");

/// True when `a` and `b` name the same existing file.
bool SameFile(const std::string& a, const std::string& b);

/// An exclusive lock on "<output>.lock" for the lifetime of the object.
/// Not copyable; check ok() / error().
class OutputLock {
 public:
  explicit OutputLock(const std::string& output);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  bool ok() const { return fd_ >= 0; }
  const std::string& error() const { return error_; }

 private:
  std::string lock_path_;
  int fd_ = -1;
  int slot_ = -1;  // RegisterRemoveOnSignal: SIGINT/SIGTERM remove the lock file too.
  std::string error_;
};

}  // namespace safeqp

#endif  // SAFEQP_IO_OUTPUT_GUARD_H_

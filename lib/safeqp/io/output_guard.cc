#include "safeqp/io/output_guard.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>

#include "safeqp/io/h5_writer.h"

namespace safeqp {

namespace {

std::string DirOf(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string BaseOf(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// Removes "<base>.tmp-<pid>" files of `dir` whose process no longer exists.
void RemoveStaleTemporaries(const std::string& output) {
  const std::string dir = DirOf(output), prefix = BaseOf(output) + ".tmp-";
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.rfind(prefix, 0) != 0 || name.size() == prefix.size()) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) continue;
    const long pid = std::strtol(digits.c_str(), nullptr, 10);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      ::unlink((dir + "/" + name).c_str());
    }
  }
  ::closedir(d);
}

}  // namespace

bool SameFile(const std::string& a, const std::string& b) {
  struct stat sa, sb;
  if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

std::string OutputPathProblem(const std::string& output, const std::vector<std::string>& inputs,
                              const std::string& option) {
  const std::string head = option + " " + output + ": ";
  if (output.empty()) return head + "empty output path";
  for (const std::string& in : inputs) {
    if (!in.empty() && SameFile(output, in)) {
      return head + "is the input " + in +
             "; writing it would destroy the input; choose another output file";
    }
  }
  struct stat st;
  if (::stat(output.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    return head + "is a directory; give a file name";
  }
  const std::string dir = DirOf(output);
  if (::stat(dir.c_str(), &st) != 0) {
    return head + "directory " + dir + " does not exist (" + std::strerror(errno) + ")";
  }
  if (!S_ISDIR(st.st_mode)) return head + dir + " is not a directory";
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    return head + "directory " + dir + " is not writable (" + std::strerror(errno) + ")";
  }
  if (::access(output.c_str(), F_OK) == 0 && ::access(output.c_str(), W_OK) != 0) {
    // The file is replaced by a rename, which needs only the directory; say so anyway,
    // a read-only file is usually meant to be kept.
    return head + "exists and is read-only; remove it or choose another output file";
  }
  return "";
}

OutputLock::OutputLock(const std::string& output) : lock_path_(output + ".lock") {
  for (int attempt = 0; attempt < 5; ++attempt) {
    const int fd = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      error_ = lock_path_ + ": cannot create the output's lock file (" + std::strerror(errno) + ")";
      return;
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      ::close(fd);
      error_ = e == EWOULDBLOCK
                   ? output + ": another safeqp process is writing this output (lock " +
                         lock_path_ + " is held); wait for it to finish or choose another output"
                   : lock_path_ + ": cannot lock (" + std::strerror(e) + ")";
      return;
    }
    // The holder before us may have removed the file after we opened it:
    // the lock only counts on the file that is still at lock_path_.
    struct stat held, now;
    if (::fstat(fd, &held) == 0 && ::stat(lock_path_.c_str(), &now) == 0 &&
        held.st_dev == now.st_dev && held.st_ino == now.st_ino) {
      fd_ = fd;
      error_.clear();
      slot_ = RegisterRemoveOnSignal(lock_path_);
      RemoveStaleTemporaries(output);
      return;
    }
    ::close(fd);
  }
  error_ = lock_path_ + ": cannot lock (the lock file keeps changing)";
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  ::unlink(lock_path_.c_str());
  UnregisterRemoveOnSignal(slot_);
  ::close(fd_);
}

}  // namespace safeqp

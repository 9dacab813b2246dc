#include "subprocess.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

namespace safeqp::app {

namespace {

void CloseFd(int* fd) {
  if (*fd >= 0) ::close(*fd);
  *fd = -1;
}

}  // namespace

LineProcess::~LineProcess() {
  CloseFd(&to_child_);
  if (pid_ > 0) EndStatus();
  CloseFd(&from_child_);
}

bool LineProcess::Start(const std::string& binary, const std::vector<std::string>& args,
                        std::string* error) {
  if (::access(binary.c_str(), X_OK) != 0) {
    *error = binary + ": not an executable file (" + std::strerror(errno) + ")";
    return false;
  }
  int in[2], out[2], report[2];
  if (::pipe(in) != 0 || ::pipe(out) != 0 || ::pipe(report) != 0) {
    *error = std::string("pipe: ") + std::strerror(errno);
    return false;
  }
  // `report` tells the parent whether exec failed (it closes on a successful exec).
  ::fcntl(report[1], F_SETFD, FD_CLOEXEC);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(binary.c_str()));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_ = ::fork();
  if (pid_ < 0) {
    *error = std::string("fork: ") + std::strerror(errno);
    return false;
  }
  if (pid_ == 0) {
    ::dup2(in[0], STDIN_FILENO);
    ::dup2(out[1], STDOUT_FILENO);
    ::close(in[0]);
    ::close(in[1]);
    ::close(out[0]);
    ::close(out[1]);
    ::close(report[0]);
    ::execv(binary.c_str(), argv.data());
    const int e = errno;
    (void)!::write(report[1], &e, sizeof e);
    ::_exit(127);
  }
  ::close(in[0]);
  ::close(out[1]);
  ::close(report[1]);
  to_child_ = in[1];
  from_child_ = out[0];
  int e = 0;
  const ssize_t got = ::read(report[0], &e, sizeof e);
  ::close(report[0]);
  if (got == static_cast<ssize_t>(sizeof e)) {
    *error = binary + ": cannot run (" + std::strerror(e) + ")";
    EndStatus();
    return false;
  }
  return true;
}

bool LineProcess::Send(const std::string& line) {
  if (to_child_ < 0) return false;
  const std::string s = line + "\n";
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(to_child_, s.data() + done, s.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;  // EPIPE: the child is gone (SIGPIPE is ignored by the caller)
    done += static_cast<std::size_t>(n);
  }
  return true;
}

bool LineProcess::ReadLine(std::string* line, double timeout_s, bool* timed_out) {
  *timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    const std::size_t nl = buffer_.find('\n');
    if (nl != std::string::npos) {
      *line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      return true;
    }
    if (from_child_ < 0) return false;
    const double left =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      *timed_out = true;
      return false;
    }
    pollfd p{from_child_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left * 1000) + 1);
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) continue;  // the deadline check above ends the wait
    char buf[4096];
    const ssize_t n = ::read(from_child_, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      CloseFd(&from_child_);
      return false;
    }
    buffer_.append(buf, static_cast<std::size_t>(n));
  }
}

std::string LineProcess::EndStatus() {
  if (pid_ > 0 && !reaped_) {
    CloseFd(&to_child_);
    for (int k = 0; k < 200 && !reaped_; ++k) {
      if (::waitpid(pid_, &status_, WNOHANG) == pid_) {
        reaped_ = true;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    if (!reaped_) {
      ::kill(pid_, SIGKILL);
      reaped_ = ::waitpid(pid_, &status_, 0) == pid_;
      if (!reaped_) return "still running";
      return "did not end; killed";
    }
  }
  if (!reaped_) return "not started";
  if (WIFEXITED(status_)) return "exited with code " + std::to_string(WEXITSTATUS(status_));
  if (WIFSIGNALED(status_)) {
    return "killed by signal " + std::to_string(WTERMSIG(status_)) + " (" +
           strsignal(WTERMSIG(status_)) + ")";
  }
  return "ended";
}

}  // namespace safeqp::app

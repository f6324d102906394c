// The drive process of `vforce-sim devices --drive-process N`, as the devices hold it.
#pragma once

#include <signal.h>
#include <time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <string>

namespace vforce::sim::cli {

// The drive's child process as the devices hold it: reaped when it dies, ended when they end.
class DriveChild {
 public:
  explicit DriveChild(pid_t pid) : pid_(pid) {}
  ~DriveChild() { stop(); }
  DriveChild(const DriveChild&) = delete;
  DriveChild& operator=(const DriveChild&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }
  // Reaps it if it has ended, waiting at most wait_ms for that: how it ended ("was killed by
  // signal 9 (SIGKILL)", "ended with exit status 0"), or "" (still running).
  std::string reap(int wait_ms) {
    for (int waited = 0; !reaped_; ++waited) {
      const pid_t r = waitpid(pid_, &status_, WNOHANG);
      if (r == pid_ || (r < 0 && errno != EINTR)) {
        reaped_ = true;
        if (r < 0) status_ = -1;
        break;
      }
      if (waited >= wait_ms) return "";
      const timespec pause{0, 1'000'000};
      nanosleep(&pause, nullptr);
    }
    if (status_ < 0) return "is gone";
    if (WIFSIGNALED(status_)) {
      const int sig = WTERMSIG(status_);
      return "was killed by signal " + std::to_string(sig) +
             (sig == SIGKILL ? " (SIGKILL)" : (sig == SIGTERM ? " (SIGTERM)" : ""));
    }
    return "ended with exit status " + std::to_string(WEXITSTATUS(status_));
  }
  // SIGTERM, up to 1 s for it to end, then SIGKILL; reaped either way.
  void stop() {
    if (reaped_) return;
    (void)kill(pid_, SIGTERM);
    if (!reap(1000).empty()) return;
    (void)kill(pid_, SIGKILL);
    while (reap(1000).empty()) {
    }
  }

 private:
  pid_t pid_;
  bool reaped_ = false;
  int status_ = 0;
};

}  // namespace vforce::sim::cli

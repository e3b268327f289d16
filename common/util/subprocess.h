#pragma once
// A child process started from argv (fork + execv), optionally with its stdout on a pipe.
// RAII: a child still running when the object dies is sent SIGTERM, then SIGKILL.
// Used to start helper processes (bench peers, actors under `navrl train`, tests).

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace navrl {

struct SpawnOptions {
  bool capture_stdout = false;         // read it with read_stdout()
  bool quiet_stderr = false;           // send the child's stderr to /dev/null
  std::vector<std::string> extra_env;  // "NAME=value" added to the environment
  int pin_cpu = -1;                    // >= 0: pin the child to that core
  std::string log_file;                // non-empty: the child's stdout and stderr append here
  int nice = 0;                        // > 0: the child runs at this lower priority
};

class ChildProcess {
 public:
  // Throws std::runtime_error if the process cannot be started.
  ChildProcess(const std::vector<std::string>& argv, const SpawnOptions& options = {});
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  // Reads the child's stdout until EOF (the child closed it or exited).
  std::string read_stdout();
  // Waits for exit; the exit code (128+signal if killed), or nullopt on timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  bool running();
  void signal(int sig);
  // SIGTERM, a grace period, then SIGKILL; returns the exit code.
  int terminate(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::optional<int> exit_code_;
};

}  // namespace navrl

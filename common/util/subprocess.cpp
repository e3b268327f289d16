#include "util/subprocess.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "util/cpu_affinity.h"

extern char** environ;

namespace navrl {

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const SpawnOptions& options) {
  if (argv.empty()) throw std::runtime_error("spawn: empty argv");
  for (const std::string& e : options.extra_env) {
    if (e.find('=') == std::string::npos || e.front() == '=') {
      throw std::runtime_error("spawn: environment entry '" + e + "' is not NAME=value");
    }
  }
  int pipe_fds[2] = {-1, -1};
  if (options.capture_stdout && pipe2(pipe_fds, O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("spawn: pipe failed: ") + std::strerror(errno));
  }
  // Build everything before fork: only async-signal-safe calls in the child.
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::vector<std::string> env_strings;
  auto overridden = [&](const char* e) {
    for (const std::string& x : options.extra_env) {
      const auto eq = x.find('=');
      if (std::strncmp(e, x.c_str(), eq + 1) == 0) return true;
    }
    return false;
  };
  for (char** e = environ; *e; ++e) {
    if (!overridden(*e)) env_strings.emplace_back(*e);
  }
  for (const std::string& e : options.extra_env) env_strings.push_back(e);
  std::vector<char*> env;
  for (std::string& e : env_strings) env.push_back(e.data());
  env.push_back(nullptr);

  int log_fd = -1;
  if (!options.log_file.empty()) {
    log_fd = open(options.log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log_fd < 0) {
      throw std::runtime_error("spawn: cannot open log file '" + options.log_file +
                               "': " + std::strerror(errno));
    }
  }

  pid_ = fork();
  if (pid_ < 0) {
    const int err = errno;
    if (log_fd >= 0) close(log_fd);
    if (options.capture_stdout) {
      close(pipe_fds[0]);
      close(pipe_fds[1]);
    }
    throw std::runtime_error(std::string("spawn: fork failed: ") + std::strerror(err));
  }
  if (pid_ == 0) {
    // The parent's stop handlers survive fork but not exec: a SIGINT or SIGTERM that arrived
    // in between (navrl train forwards a Ctrl-C to the learner it has just started) would set
    // a flag the new program never sees. With the default action restored it ends the child.
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigaction(SIGINT, &dfl, nullptr);
    sigaction(SIGTERM, &dfl, nullptr);
    if (log_fd >= 0) {
      dup2(log_fd, STDOUT_FILENO);
      dup2(log_fd, STDERR_FILENO);
    }
    if (options.capture_stdout) dup2(pipe_fds[1], STDOUT_FILENO);
    if (options.quiet_stderr) {
      const int devnull = open("/dev/null", O_WRONLY);
      if (devnull >= 0) dup2(devnull, STDERR_FILENO);
    }
    if (options.pin_cpu >= 0) try_pin_to_core(options.pin_cpu);
    if (options.nice > 0 && nice(options.nice) == -1) {
      // Running at the normal priority is the only consequence; nothing to report from here.
    }
    execve(args[0], args.data(), env.data());
    _exit(127);
  }
  if (log_fd >= 0) close(log_fd);

  if (options.capture_stdout) {
    close(pipe_fds[1]);
    stdout_fd_ = pipe_fds[0];
  }
}

ChildProcess::~ChildProcess() {
  if (running()) terminate();
  if (stdout_fd_ >= 0) close(stdout_fd_);
}

std::string ChildProcess::read_stdout() {
  std::string out;
  if (stdout_fd_ < 0) return out;
  char buf[65536];
  for (;;) {
    const ssize_t n = read(stdout_fd_, buf, sizeof buf);
    if (n > 0) {
      out.append(buf, static_cast<std::size_t>(n));
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      break;
    }
  }
  return out;
}

std::optional<int> ChildProcess::wait(std::chrono::milliseconds timeout) {
  if (exit_code_) return exit_code_;
  const auto until = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return exit_code_;
    }
    if (r < 0 && errno != EINTR) {
      exit_code_ = -1;
      return exit_code_;
    }
    if (std::chrono::steady_clock::now() >= until) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

bool ChildProcess::running() { return !wait(std::chrono::milliseconds(0)).has_value(); }

void ChildProcess::signal(int sig) {
  if (running()) kill(pid_, sig);
}

int ChildProcess::terminate(std::chrono::milliseconds grace) {
  signal(SIGTERM);
  if (auto code = wait(grace)) return *code;
  signal(SIGKILL);
  return wait(std::chrono::milliseconds(10000)).value_or(-1);
}

}  // namespace navrl

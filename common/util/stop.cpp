#include "util/stop.h"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <thread>

namespace navrl {
namespace {
std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

void install_stop_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void request_stop() { g_stop.store(true); }
bool stop_requested() { return g_stop.load(); }
void reset_stop() { g_stop.store(false); }

bool sleep_unless_stopped(std::chrono::nanoseconds d) {
  constexpr auto kPoll = std::chrono::milliseconds(20);
  const auto until = std::chrono::steady_clock::now() + d;
  while (!stop_requested()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= until) return true;
    std::this_thread::sleep_for(std::min<std::chrono::nanoseconds>(kPoll, until - now));
  }
  return false;
}

}  // namespace navrl

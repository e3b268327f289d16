#pragma once
// Process-wide stop request: SIGINT/SIGTERM (or code) set it; every long wait in navrl polls
// it so Ctrl-C ends a process cleanly within one poll period (DDS entities are then
// destroyed by their RAII owners on the way out of run()).

#include <chrono>

namespace navrl {

// Installs SIGINT and SIGTERM handlers that call request_stop(). Idempotent.
void install_stop_signal_handlers();
void request_stop();
bool stop_requested();
// Clears the flag (tests that run several apps in one process).
void reset_stop();

// Sleeps up to `d`, returning early (false) when a stop is requested.
bool sleep_unless_stopped(std::chrono::nanoseconds d);

}  // namespace navrl

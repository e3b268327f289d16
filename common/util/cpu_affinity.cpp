#include "util/cpu_affinity.h"

#include <sched.h>
#include <unistd.h>

#include <stdexcept>

namespace navrl {

bool try_pin_to_core(int core) noexcept {
  if (core < 0 || core >= CPU_SETSIZE) return false;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(core, &set);
  return sched_setaffinity(0, sizeof set, &set) == 0;
}

void pin_to_core(int core, const std::string& who) {
  const long cores = sysconf(_SC_NPROCESSORS_CONF);
  if (core < 0 || core >= cores || core >= CPU_SETSIZE) {
    throw std::runtime_error(who + ": core " + std::to_string(core) +
                             " does not exist; this machine has cores 0-" +
                             std::to_string(cores - 1));
  }
  if (!try_pin_to_core(core)) {
    throw std::runtime_error(who + ": cannot pin to core " + std::to_string(core) +
                             " (not in this process' allowed set?)");
  }
}

void pin_to_cores(const std::vector<int>& cores, const std::string& who) {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::string names;
  for (int c : cores) {
    if (c >= 0 && c < CPU_SETSIZE) CPU_SET(c, &set);
    names += (names.empty() ? "" : ",") + std::to_string(c);
  }
  if (cores.empty() || sched_setaffinity(0, sizeof set, &set) != 0) {
    throw std::runtime_error(who + ": cannot run on cores {" + names +
                             "} (not in this process' allowed set?)");
  }
}

int current_core() { return sched_getcpu(); }

std::vector<int> allowed_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cores;
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    for (int c = 0; c < CPU_SETSIZE; ++c) {
      if (CPU_ISSET(c, &set)) cores.push_back(c);
    }
  }
  if (cores.empty()) cores.push_back(0);
  return cores;
}

}  // namespace navrl

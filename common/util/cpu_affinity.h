#pragma once
// Pinning a process to one core: actors and learners one per core (navrl train), workers
// of navrl dataset/eval, and the single-core benchmarks.

#include <string>
#include <vector>

namespace navrl {

// Pins the calling thread, and the threads it starts afterwards, to `core`. Throws
// std::runtime_error naming `who`, the core and the cores this machine has.
void pin_to_core(int core, const std::string& who);

// Lets the calling thread, and the threads it starts afterwards, run on any of `cores`.
// Throws std::runtime_error naming `who` if the kernel refuses the set.
void pin_to_cores(const std::vector<int>& cores, const std::string& who);

// The same without throwing or allocating, for a forked child before exec; false if the
// kernel refused.
bool try_pin_to_core(int core) noexcept;

// The core the calling thread runs on now.
int current_core();

// The cores this process may run on (its affinity mask, e.g. a container's cpuset), in
// increasing order; {0} if the kernel will not say.
std::vector<int> allowed_cores();

}  // namespace navrl

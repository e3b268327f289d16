#include "util/heap.h"

#include <malloc.h>

#include <climits>
#include <mutex>

namespace navrl {

void keep_freed_memory_for_reuse() {
  static std::once_flag once;
  std::call_once(once, [] {
    mallopt(M_MMAP_MAX, 0);              // no block gets its own mapping
    mallopt(M_TRIM_THRESHOLD, INT_MAX);  // free memory at the heap's top is kept
    mallopt(M_TOP_PAD, 64 << 20);        // and the heap grows 64 MiB at a time
  });
}

}  // namespace navrl

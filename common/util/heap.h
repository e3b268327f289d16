#pragma once
// How this process's heap hands big blocks back to the kernel.

namespace navrl {

// glibc serves blocks above its mmap threshold (128 KiB, growing to at most 32 MiB) with a
// fresh mmap and unmaps them on free, so every training step of a 480x270 VAE faults its
// activations and gradients (~1 GiB at batch 8) in again page by page, and the kernel zeroes
// each page. After this call every block comes from the heap, and freed memory stays in the
// process for the next step: the process keeps its peak. Measured on the 2-core Zen 5 with
// the same settings through glibc's environment variables (`navrl bench nets`, one core):
// the 480x270 VAE training step went from 3.0 to 11.5 images/s, 128x72 from 112 to 162.
// Idempotent; VaeTrainer calls it, so vae-train, the learner and bench nets have it.
void keep_freed_memory_for_reuse();

}  // namespace navrl

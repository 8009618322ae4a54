// Large per-frame buffers (a spray frame's labels, cell index and encoded file are 16–40 MB each) are allocated
// and freed once per output frame. glibc serves blocks above its mmap threshold (at most 32 MB, adjusted as it
// goes) with fresh mappings and trims its heap when the top is free, so each frame faulted those pages in
// again: 8 % of the VDB export bench's time was the kernel's page faults. Raising both limits keeps them in the
// heap, reused frame after frame (measured: the first touch of a 1M spray frame's labels, 45-50 ms in every frame
// before, 0.8-0.9 ms after the first; docs/performance.md). A process-wide setting, so the swirl binary and the
// benchmarks call it, not the library (the Python module leaves its host's allocator alone). No effect without
// glibc.
#pragma once

namespace swirl {

void reuseLargeAllocationsAcrossFrames();

}  // namespace swirl

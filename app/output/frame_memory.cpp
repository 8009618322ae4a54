#include "app/output/frame_memory.h"

#include <cstdlib>  // defines __GLIBC__ where it applies: the test below needs a C library header before it

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace swirl {

void reuseLargeAllocationsAcrossFrames() {
#if defined(__GLIBC__)
    constexpr int kLimit = 1 << 30;  // bytes: blocks up to 1 GiB come from the heap, and the heap keeps 1 GiB free
    mallopt(M_MMAP_THRESHOLD, kLimit);
    mallopt(M_TRIM_THRESHOLD, kLimit);
#endif
}

}  // namespace swirl

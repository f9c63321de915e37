#include "atlas/core/uninitialised_allocator.h"

#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace cryoatlas {

void adviseHugePages(void* p, size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr size_t kMinimum = size_t(4) << 20;
    if (!p || bytes < kMinimum) return;
    // madvise wants a page-aligned start; the allocator's block starts just past its header.
    const uintptr_t page = uintptr_t(sysconf(_SC_PAGESIZE));
    const uintptr_t begin = uintptr_t(p) & ~(page - 1);
    (void)::madvise(reinterpret_cast<void*>(begin), uintptr_t(p) + bytes - begin, MADV_HUGEPAGE);
#else
    (void)p;
    (void)bytes;
#endif
}

}  // namespace cryoatlas

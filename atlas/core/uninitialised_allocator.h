// UninitialisedAllocator: std::allocator, except that value-less construction default-initialises
// (so resizing a vector of trivial values leaves them unwritten instead of zeroing them), and
// blocks of 4 MiB or more are advised for transparent huge pages. Dense producers that write
// every element themselves, often in a threaded loop, use it to skip a zero fill that would be a
// single-threaded pass over the buffer, and huge pages cut the first-touch page faults of a fresh
// block by 512 (with 4 KiB pages a 512 MiB label volume takes about 130000 faults, most of its
// cost on a virtual machine). Mask and Volume store their data with it.
#pragma once

#include <cstddef>
#include <memory>
#include <type_traits>
#include <utility>

namespace cryoatlas {

/// Asks the kernel to back [p, p + bytes) with transparent huge pages (madvise MADV_HUGEPAGE)
/// when bytes >= 4 MiB; a no-op where that is unsupported. Never fails.
void adviseHugePages(void* p, size_t bytes) noexcept;

template <typename T>
struct UninitialisedAllocator : std::allocator<T> {
    template <typename U>
    struct rebind {
        using other = UninitialisedAllocator<U>;
    };
    UninitialisedAllocator() = default;
    template <typename U>
    UninitialisedAllocator(const UninitialisedAllocator<U>&) noexcept {}

    T* allocate(size_t n) {
        T* p = std::allocator<T>::allocate(n);
        adviseHugePages(p, n * sizeof(T));
        return p;
    }
    template <typename U>
    void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
        ::new (static_cast<void*>(p)) U;
    }
    template <typename U, typename... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

}  // namespace cryoatlas

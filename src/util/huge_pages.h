// Large scratch buffers backed by transparent huge pages where the kernel offers them (Debian's
// default mode is "madvise": only regions that ask get them). A 2048 × 1024 panorama's casts
// fill about 60 MB of fresh memory; in 4 KiB pages that is 15 000 page faults, a third of a
// camera's first query on a virtual machine. Reserving through ReserveHuge asks for 2 MiB pages
// before the buffer is first touched; where the kernel says no, nothing changes.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sg3d {

// Asks for huge pages over the whole 2 MiB pages inside [p, p + bytes).
inline void AdviseHugePages(void* p, size_t bytes) {
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// v.reserve(n), advising huge pages when it had to grow by at least 4 MiB (fresh, untouched
// memory: glibc maps such blocks on their own).
template <typename T, typename A>
void ReserveHuge(std::vector<T, A>* v, size_t n) {
  if (n <= v->capacity()) return;
  v->reserve(n);
  if (n * sizeof(T) >= (size_t{4} << 20)) AdviseHugePages(v->data(), v->capacity() * sizeof(T));
}

}  // namespace sg3d

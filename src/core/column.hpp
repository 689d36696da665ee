// The storage of one SoA column (particles, contacts): a std::vector whose allocations start
// at staggered offsets within a 4 KiB page.
//
// Why: a loop that walks a dozen columns at the same index (the integrator reads 12 and
// writes 6; a contact writes 7 history columns) runs into 4K aliasing when every column
// starts at the same offset within a page, which is what malloc gives large equal-sized
// arrays (each one its own mmap, 16 B past a page boundary): a store to one column and a load
// from another at the same index look alike to the CPU's memory disambiguation, and loads
// wait on stores they do not depend on. On a full wall resumed from a checkpoint that made
// the step 1.4× slower than the same step with the columns at distinct offsets.
//
// Each allocation is 64-byte aligned (a cache line) and placed at the next of 61 offsets
// 64 B … 3.9 KiB into a 4 KiB-aligned block; the base pointer is kept just before the data.
// Only where the data live changes, never a value: results are bitwise the same.
#pragma once
#include <atomic>
#include <cstddef>
#include <new>
#include <vector>

namespace pm2d {

template <class T>
struct ColumnAllocator {
  using value_type = T;
  ColumnAllocator() = default;
  template <class U>
  ColumnAllocator(const ColumnAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    static std::atomic<unsigned> next{0};
    const std::size_t offset = kLine * (1 + next.fetch_add(1, std::memory_order_relaxed) % kSlots);
    if (n > (static_cast<std::size_t>(-1) - offset) / sizeof(T)) throw std::bad_array_new_length();
    char* base = static_cast<char*>(::operator new(offset + n * sizeof(T), std::align_val_t{kPage}));
    char* data = base + offset;
    reinterpret_cast<char**>(data)[-1] = base;
    return reinterpret_cast<T*>(data);
  }
  void deallocate(T* p, std::size_t) noexcept {
    ::operator delete(reinterpret_cast<char**>(p)[-1], std::align_val_t{kPage});
  }
  template <class U>
  bool operator==(const ColumnAllocator<U>&) const noexcept { return true; }

 private:
  static constexpr std::size_t kLine = 64, kPage = 4096, kSlots = 61;  // 61 · 64 B < 4 KiB
};

/// One SoA column.
template <class T>
using Column = std::vector<T, ColumnAllocator<T>>;

}  // namespace pm2d

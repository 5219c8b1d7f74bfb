// Counts heap allocations made by this process while a CountAllocations scope is alive.
// alloc_counter.cpp replaces the global operator new/delete (all forms) and interposes
// malloc/calloc/realloc/aligned allocation, so both C++ and C allocations are seen; in
// ASan and TSan builds it counts through the sanitizer's allocation hook instead.
#pragma once

#include <cstddef>

namespace softwalk::test {

/// Allocations counted so far (all threads, while counting is on).
std::size_t allocationCount();

class CountAllocations {
 public:
  CountAllocations();
  ~CountAllocations();
  /// Allocations since this scope began.
  std::size_t count() const;

 private:
  std::size_t start_;
};

}  // namespace softwalk::test

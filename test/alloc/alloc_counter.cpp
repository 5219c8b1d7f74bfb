#include "alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

// Under AddressSanitizer or ThreadSanitizer the sanitizer owns malloc and operator new (a
// second interposition crashes at start-up); it calls an installed hook on every allocation
// instead, which counts the same allocations.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SOFTWALK_ALLOC_HOOKS 1
// The sanitizer runtimes' hook (compiler-rt's sanitizer/allocator_interface.h, which GCC does
// not install): every allocation through the sanitizer's allocator calls malloc_hook.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
#endif

namespace {

std::atomic<int> g_counting{0};
std::atomic<std::size_t> g_count{0};

inline void note() {
  if (g_counting.load(std::memory_order_relaxed) > 0) g_count.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

#ifdef SOFTWALK_ALLOC_HOOKS

namespace {

void onAllocation(const volatile void*, std::size_t) { note(); }
void onFree(const volatile void*) {}
[[maybe_unused]] const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(onAllocation, onFree);

}  // namespace

#else

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);
}

namespace {

void* allocate(std::size_t size) {
  note();
  void* p = __libc_malloc(size == 0 ? 1 : size);
  if (!p) throw std::bad_alloc();
  return p;
}

void* allocateAligned(std::size_t size, std::align_val_t al) {
  note();
  void* p = __libc_memalign(static_cast<std::size_t>(al), size == 0 ? 1 : size);
  if (!p) throw std::bad_alloc();
  return p;
}

}  // namespace

extern "C" {
void* malloc(std::size_t size) {
  note();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  note();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  note();
  return __libc_realloc(p, size);
}
void free(void* p) { __libc_free(p); }
}

void* operator new(std::size_t size) { return allocate(size); }
void* operator new[](std::size_t size) { return allocate(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  note();
  return __libc_malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  note();
  return __libc_malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t al) { return allocateAligned(size, al); }
void* operator new[](std::size_t size, std::align_val_t al) { return allocateAligned(size, al); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }

#endif  // SOFTWALK_ALLOC_HOOKS

namespace softwalk::test {

std::size_t allocationCount() { return g_count.load(); }

CountAllocations::CountAllocations() : start_(g_count.load()) { g_counting.fetch_add(1); }
CountAllocations::~CountAllocations() { g_counting.fetch_sub(1); }
std::size_t CountAllocations::count() const { return g_count.load() - start_; }

}  // namespace softwalk::test

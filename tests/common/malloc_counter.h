// A counting malloc for the "no allocation" tests. Include this header in exactly ONE source
// file of a test binary: it replaces malloc, calloc, realloc, memalign, aligned_alloc,
// posix_memalign and free for the whole program, so that `g_allocations` counts every heap
// allocation (Eigen's aligned ones, operator new, std containers).
#pragma once

#include <atomic>
#include <cstdlib>

#include <gtest/gtest.h>

// Counting happens at the malloc level (glibc's __libc_* entry points), so Eigen's aligned
// allocations, operator new and std containers are all seen. Sanitizer runtimes own malloc
// themselves, so under ASan the override is compiled out and the tests skip.
#if defined(__SANITIZE_ADDRESS__)
#define SRMPC_COUNT_MALLOC 0
#else
#define SRMPC_COUNT_MALLOC 1
#endif

inline std::atomic<long> g_allocations{0};

#if SRMPC_COUNT_MALLOC
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
void* memalign(std::size_t align, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(align, size);
}
void* aligned_alloc(std::size_t align, std::size_t size) { return memalign(align, size); }
int posix_memalign(void** out, std::size_t align, std::size_t size) {
  *out = memalign(align, size);
  return *out ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}  // extern "C"
#define SRMPC_REQUIRE_MALLOC_COUNTER() \
  do {                                 \
  } while (0)
#else
#define SRMPC_REQUIRE_MALLOC_COUNTER() \
  GTEST_SKIP() << "malloc counting is disabled under sanitizers"
#endif

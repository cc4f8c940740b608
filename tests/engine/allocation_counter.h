#pragma once
/// @file allocation_counter.h
/// Counts heap allocations: replaces the global operator new and delete of the test binary whose
/// one translation unit includes it (each tests/engine/<module>_test.cc is a binary of its own).
/// g_allocations is the number of operator new calls so far.

#include <atomic>
#include <cstdlib>
#include <new>

inline std::atomic<long> g_allocations{0};

// The replacements are not inlined, so that the compiler does not pair malloc or free with the
// operator new or delete it sees at a call site.
[[gnu::noinline]] void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

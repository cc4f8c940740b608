#pragma once
/// @file fuzz_check.h
/// What the libFuzzer targets share: a property check that stops the run (libFuzzer then keeps
/// the input as a crash artifact) and the input as text.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

namespace nonholo::fuzz {

/// Aborts with `what` unless `ok`: a broken property is reported like a crash.
inline void Require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "property violated: %s\n", what);
  std::abort();
}

/// The fuzzer's bytes as a string view.
inline std::string_view Text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace nonholo::fuzz

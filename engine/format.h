#pragma once
/// @file format.h
/// Numbers in messages.

#include <charconv>
#include <string>

namespace nonholo {

/// Shortest text that reads back as `v`, in %g style ("-3", "0.0001", "1e-10", "inf").
inline std::string FormatNumber(double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general);
  return std::string(buf, res.ptr);
}

}  // namespace nonholo

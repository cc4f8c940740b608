#pragma once
/// @file text.h
/// Small string helpers for header values, paths and query parameters.

#include <string>
#include <string_view>
#include <vector>

namespace nonholo {

/// ASCII lower case of `s`.
std::string Lower(std::string_view s);

/// `s` without leading and trailing spaces and tabs.
std::string_view Trim(std::string_view s);

/// The parts of `s` between the separators `sep` (n separators give n + 1 parts, empty ones
/// included).
std::vector<std::string_view> Split(std::string_view s, char sep);

}  // namespace nonholo

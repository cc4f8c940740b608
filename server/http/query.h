#pragma once
/// @file query.h
/// Parsing of query parameter values, and the problem that names a bad one.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "server/http/problem.h"

namespace nonholo {

/// The invalid-parameter problem: "query parameter 'NAME': MESSAGE", with `name` as the field.
Problem BadParameter(const std::string& name, const std::string& message);

/// The decimal integer `s` is, entirely; empty if it is none (or out of range).
std::optional<std::int64_t> ParseInteger(std::string_view s);

/// The finite decimal number `s` is, entirely; empty if it is none.
std::optional<double> ParseFinite(std::string_view s);

/// A page size: `fallback` when absent, else an integer in [1, max] (BadParameter otherwise).
std::size_t ParseLimit(const std::string& name, const std::optional<std::string>& value,
                       std::size_t fallback, std::size_t max);

/// A boolean parameter: false when absent; true for "true" or "1", false for "false" or "0";
/// anything else throws BadParameter(name, "must be true or false").
bool ParseFlag(const std::string& name, const std::optional<std::string>& value);

}  // namespace nonholo

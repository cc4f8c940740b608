#pragma once
/// @file format.h
/// The one number formatter of messages (validation issues, run failures, service limits), the
/// list of allowed names in a message, and the escaping of a name into a JSON pointer of a
/// message.

#include <string>
#include <string_view>
#include <vector>

namespace nonholo {

/// Text that reads back as exactly `v`: an integer below 2^53 in full ("500000001",
/// "500000000"), any other number in the shortest %g style that round-trips ("0.0001",
/// "1e-10", "2.5e+300"), and "nan", "inf", "-inf".
std::string FormatNumber(double v);

/// The names separated by ", " ("grid, monte_carlo, sobol"); "" for none.
std::string JoinNames(const std::vector<std::string>& names);

/// One reference token of a JSON pointer (RFC 6901): "~" -> "~0", "/" -> "~1".
std::string EscapeToken(std::string_view key);

}  // namespace nonholo

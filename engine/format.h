#pragma once
/// @file format.h
/// The one number formatter of messages (validation issues, run failures, service limits).

#include <string>

namespace nonholo {

/// Text that reads back as exactly `v`: an integer below 2^53 in full ("500000001",
/// "500000000"), any other number in the shortest %g style that round-trips ("0.0001",
/// "1e-10", "2.5e+300"), and "nan", "inf", "-inf".
std::string FormatNumber(double v);

}  // namespace nonholo

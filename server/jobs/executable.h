#pragma once
/// @file executable.h
/// Where nonholo's executables are: side by side, in the directory of the running one (`nonholo`
/// and `nonholo-serve`, which `nonholo serve` runs).

#include <string>
#include <string_view>

namespace nonholo {

/// The absolute path of executable `name` in the directory of the running process's own
/// (/proc/self/exe); `name` alone (looked up in PATH) if that cannot be read.
std::string SiblingExecutable(std::string_view name);

}  // namespace nonholo

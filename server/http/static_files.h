#pragma once
/// @file static_files.h
/// Reading files below a root directory without following symlinks (the dashboard's files, the
/// presets).

#include <optional>
#include <string>
#include <vector>

namespace nonholo {

/// Regular file at `root`/`rel`, with no symlink anywhere below root; empty if not.
std::optional<std::string> SafeFile(const std::string& root, const std::vector<std::string>& rel);

/// Why the dashboard cannot draw a chart (uPlot's files are missing from
/// `web_dir`/node_modules/uplot/dist/, e.g. before server/install_deps.sh), or nullopt when
/// they are there.
std::optional<std::string> MissingUplot(const std::string& web_dir);

/// The bytes of the file at `path`; empty if it cannot be read.
std::optional<std::string> ReadFile(const std::string& path);

}  // namespace nonholo

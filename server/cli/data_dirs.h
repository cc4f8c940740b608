#pragma once
/// @file data_dirs.h
/// Where the commands look for the project's data folders (data/presets, data/plants) when none
/// is given, so that `nonholo simulate`, `nonholo study` and `nonholo serve` run from any
/// directory.

#include <string>
#include <string_view>
#include <vector>

namespace nonholo {

/// The folders that may hold the data of `kind` ("presets", "plants"), in the order they are
/// looked in, each once: data/KIND of the working directory; when a file is given (not empty,
/// not "-" for standard input), KIND beside it (FILE's folder/KIND) and beside its folder
/// (data/studies/x.json -> data/KIND); data/KIND beside the executable's folder
/// (build/nonholo -> data/KIND).
std::vector<std::string> DataDirs(std::string_view kind, const std::string& file = {});

/// The first of DataDirs(kind) that is a folder; data/KIND when none is (serve's defaults).
std::string DefaultDataDir(std::string_view kind);

}  // namespace nonholo

#include "server/cli/data_dirs.h"

#include <algorithm>
#include <filesystem>

#include "server/jobs/executable.h"

namespace nonholo {

namespace fs = std::filesystem;

std::vector<std::string> DataDirs(std::string_view kind, const std::string& file) {
  std::vector<fs::path> candidates = {fs::path("data") / kind};
  if (!file.empty() && file != "-") {
    std::error_code ec;
    const fs::path folder = fs::absolute(file, ec).parent_path();
    candidates.push_back(folder / kind);
    candidates.push_back(folder.parent_path() / kind);
  }
  const fs::path exe = fs::path(SiblingExecutable("nonholo")).parent_path();
  if (!exe.empty()) candidates.push_back(exe.parent_path() / "data" / kind);

  std::vector<std::string> dirs;
  std::vector<fs::path> seen;  // the same folder reached two ways is listed once
  for (const fs::path& dir : candidates) {
    std::error_code ec;
    const fs::path same = fs::weakly_canonical(dir, ec);
    if (std::find(seen.begin(), seen.end(), same) != seen.end()) continue;
    seen.push_back(same);
    dirs.push_back(dir.string());
  }
  return dirs;
}

std::string DefaultDataDir(std::string_view kind) {
  for (const std::string& dir : DataDirs(kind)) {
    std::error_code ec;
    if (fs::is_directory(dir, ec)) return dir;
  }
  return (fs::path("data") / kind).string();
}

}  // namespace nonholo

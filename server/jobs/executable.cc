#include "server/jobs/executable.h"

#include <filesystem>
#include <system_error>

namespace nonholo {

std::string SiblingExecutable(std::string_view name) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec || self.empty()) return std::string(name);
  return (self.parent_path() / name).string();
}

}  // namespace nonholo

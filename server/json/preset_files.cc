#include "server/json/preset_files.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "server/json/scenario_json.h"

namespace nonholo {

namespace fs = std::filesystem;

bool IsPresetName(const std::string& name) {
  return !name.empty() && name.size() <= 100 && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
  });
}

std::string PresetFiles::Where() const {
  std::string out;
  for (const std::string& dir : dirs_) out += (out.empty() ? "" : ", ") + dir;
  return out;
}

std::vector<std::string> PresetFiles::Names() const {
  std::vector<std::string> names;
  for (const std::string& dir : dirs_) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      const fs::path& p = entry.path();
      const std::string name = p.stem().string();
      if (entry.is_regular_file() && !entry.is_symlink() && p.extension() == ".json" &&
          IsPresetName(name) && std::find(names.begin(), names.end(), name) == names.end()) {
        names.push_back(name);
      }
    }
  }
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    const bool pa = a.starts_with("paper"), pb = b.starts_with("paper");
    return pa != pb ? pa : a < b;
  });
  return names;
}

std::optional<std::string> PresetFiles::PathOf(const std::string& name) const {
  if (!IsPresetName(name)) return std::nullopt;
  for (const std::string& dir : dirs_) {
    const fs::path path = fs::path(dir) / (name + ".json");
    std::error_code ec;
    if (fs::is_regular_file(fs::symlink_status(path, ec))) return path.string();
  }
  return std::nullopt;
}

std::optional<nlohmann::json> PresetFiles::Find(const std::string& name) const {
  const std::optional<std::string> path = PathOf(name);
  if (!path) return std::nullopt;
  std::ifstream in(*path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  ParseResult doc = ParseJsonLimited(text.str());
  if (!doc.value || !doc.value->is_object()) return std::nullopt;
  return std::move(doc.value);
}

std::vector<std::pair<std::string, nlohmann::json>> PresetFiles::All() const {
  std::vector<std::pair<std::string, nlohmann::json>> out;
  for (const std::string& name : Names()) {
    if (std::optional<nlohmann::json> doc = Find(name)) out.emplace_back(name, *std::move(doc));
  }
  return out;
}

}  // namespace nonholo

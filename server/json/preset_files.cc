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

std::vector<std::string> PresetFiles::Names() const {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    const fs::path& p = entry.path();
    if (entry.is_regular_file() && !entry.is_symlink() && p.extension() == ".json" &&
        IsPresetName(p.stem().string())) {
      names.push_back(p.stem().string());
    }
  }
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    const bool pa = a.starts_with("paper"), pb = b.starts_with("paper");
    return pa != pb ? pa : a < b;
  });
  return names;
}

std::optional<nlohmann::json> PresetFiles::Find(const std::string& name) const {
  if (!IsPresetName(name)) return std::nullopt;
  const fs::path path = fs::path(dir_) / (name + ".json");
  std::error_code ec;
  if (!fs::is_regular_file(fs::symlink_status(path, ec))) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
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

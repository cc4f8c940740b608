#pragma once
/// @file preset_files.h
/// A directory of JSON documents, one NAME.json per document: the scenario presets
/// (data/presets) and the study presets (data/studies). Symlinks are never followed.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace nonholo {

/// The documents of one directory.
class PresetFiles {
 public:
  explicit PresetFiles(std::string dir) : dir_(std::move(dir)) {}

  const std::string& dir() const { return dir_; }

  /// Names (file stems) of the regular NAME.json files whose NAME is a valid preset name, those
  /// starting with "paper" first (the paper's scenario), then by name.
  std::vector<std::string> Names() const;

  /// The document NAME (a JSON object), or nothing when NAME is not a valid preset name, has no
  /// regular file, or the file is not a JSON object.
  std::optional<nlohmann::json> Find(const std::string& name) const;

  /// Every readable document, in Names() order.
  std::vector<std::pair<std::string, nlohmann::json>> All() const;

 private:
  std::string dir_;
};

/// Whether `name` can name a preset: 1 to 100 letters, digits, '-' or '_'.
bool IsPresetName(const std::string& name);

}  // namespace nonholo

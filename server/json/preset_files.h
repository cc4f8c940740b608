#pragma once
/// @file preset_files.h
/// A directory of JSON documents, one NAME.json per document: the scenario presets
/// (data/presets), the study presets (data/studies) and the plant descriptions (data/plants);
/// or several directories looked in in order, the first that holds NAME.json giving it.
/// Symlinks are never followed.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace nonholo {

/// The documents of one directory, or of several looked in in order.
class PresetFiles {
 public:
  explicit PresetFiles(std::string dir) : dirs_{std::move(dir)} {}
  explicit PresetFiles(std::vector<std::string> dirs) : dirs_(std::move(dirs)) {}

  /// The directories, in the order they are looked in.
  const std::vector<std::string>& dirs() const { return dirs_; }
  /// The directories for messages: "data/plants" or "a, b, c".
  std::string Where() const;

  /// Names (file stems) of the regular NAME.json files whose NAME is a valid preset name, in any
  /// of the directories (each name once), those starting with "paper" first (the paper's
  /// scenario), then by name.
  std::vector<std::string> Names() const;

  /// The file NAME.json of the first directory that holds it as a regular file, or nothing
  /// (also when NAME is not a valid preset name).
  std::optional<std::string> PathOf(const std::string& name) const;

  /// The document NAME (a JSON object) from PathOf(name), or nothing when there is no such
  /// file or it is not a JSON object.
  std::optional<nlohmann::json> Find(const std::string& name) const;

  /// Every readable document, in Names() order.
  std::vector<std::pair<std::string, nlohmann::json>> All() const;

 private:
  std::vector<std::string> dirs_;
};

/// Whether `name` can name a preset: 1 to 100 letters, digits, '-' or '_'.
bool IsPresetName(const std::string& name);

}  // namespace nonholo

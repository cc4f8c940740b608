// GET /api/health, GET /api/presets, GET /api/presets/{name}[?resolved=true].
#include <algorithm>
#include <filesystem>

#include "server/http/query.h"
#include "server/http/route_context.h"
#include "server/http/static_files.h"
#include "server/json/run_json.h"
#include "server/json/scenario_json.h"

namespace nonholo {

using nlohmann::json;

void HttpServer::Impl::Health(Exchange& ex) {
  WriteJson(ex, 200, EncodeHealth(store.path(), service.workers(), store.CountStates()));
}

void HttpServer::Impl::ListPresets(Exchange& ex) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(options.presets_dir, ec)) {
    const std::filesystem::path& p = entry.path();
    if (entry.is_regular_file() && !entry.is_symlink() && p.extension() == ".json") {
      names.push_back(p.stem().string());
    }
  }
  // The paper's presets first, then the others by name.
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    const bool pa = a.starts_with("paper"), pb = b.starts_with("paper");
    return pa != pb ? pa : a < b;
  });
  std::vector<std::pair<std::string, json>> presets;
  for (const std::string& name : names) {
    const std::optional<std::string> text = ReadFile(options.presets_dir + "/" + name + ".json");
    if (!text) continue;
    const ParseResult doc = ParseJsonLimited(*text);
    if (!doc.value || !doc.value->is_object()) continue;
    presets.emplace_back(name, *doc.value);
  }
  WriteJson(ex, 200, EncodePresetList(presets));
}

void HttpServer::Impl::GetPreset(Exchange& ex) {
  const std::string& name = ex.captures.at(0);
  const std::optional<std::string> path = SafeFile(options.presets_dir, {name + ".json"});
  const std::optional<std::string> text = path ? ReadFile(*path) : std::nullopt;
  const ParseResult doc = text ? ParseJsonLimited(*text) : ParseResult{};
  if (!doc.value) throw Problem(ProblemKind::kNotFound, "no preset named '" + name + "'");
  if (!ParseFlag("resolved", ex.Param("resolved"))) {
    WriteJson(ex, 200, *doc.value);
    return;
  }
  // As a run of it would store it: every default applied.
  const DecodeResult decoded = DecodeScenario(*doc.value);
  if (!decoded.issues.empty()) {
    throw Problem(ProblemKind::kInternal,
                  "preset '" + name + "' is not a valid scenario: " + decoded.issues[0].pointer +
                      ": " + decoded.issues[0].message);
  }
  WriteJson(ex, 200, EncodeScenario(decoded.scenario));
}

}  // namespace nonholo

// GET /api/health, GET /api/presets, GET /api/presets/{name}[?resolved=true].
#include <filesystem>

#include "server/http/query.h"
#include "server/http/route_context.h"
#include "server/http/static_files.h"
#include "server/json/preset_files.h"
#include "server/json/run_json.h"
#include "server/json/scenario_json.h"

namespace nonholo {

using nlohmann::json;

void HttpServer::Impl::Health(Exchange& ex) {
  std::vector<std::string> warnings;
  if (std::optional<std::string> uplot = MissingUplot(options.web_dir)) warnings.push_back(*uplot);
  // The file name only: the absolute path would tell any client the server's directories.
  WriteJson(ex, 200,
            EncodeHealth(std::filesystem::path(store.path()).filename().string(), service.workers(),
                         store.CountStates(), warnings));
}

void HttpServer::Impl::ListPresets(Exchange& ex) {
  WriteJson(ex, 200, EncodePresetList(PresetFiles(options.presets_dir).All()));
}

void HttpServer::Impl::GetPreset(Exchange& ex) {
  const std::string& name = ex.captures.at(0);
  const std::optional<json> doc = PresetFiles(options.presets_dir).Find(name);
  if (!doc) throw Problem(ProblemKind::kNotFound, "no preset named '" + name + "'");
  if (!ParseFlag("resolved", ex.Param("resolved"))) {
    WriteJson(ex, 200, *doc);
    return;
  }
  // As a run of it would store it: every default applied.
  const DecodeResult decoded = DecodeScenario(*doc, PresetFiles(options.plants_dir));
  if (!decoded.issues.empty()) {
    throw Problem(ProblemKind::kInternal,
                  "preset '" + name + "' is not a valid scenario: " + decoded.issues[0].pointer +
                      ": " + decoded.issues[0].message);
  }
  WriteJson(ex, 200, EncodeScenario(decoded.scenario));
}

}  // namespace nonholo

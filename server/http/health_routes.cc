// GET /api/health, GET /api/presets, GET /api/presets/{name}.
#include "server/http/route_context.h"
#include "server/json/preset_files.h"
#include "server/json/run_json.h"

namespace nonholo {

using nlohmann::json;

void HttpServer::Impl::Health(Exchange& ex) {
  WriteJson(ex, 200, EncodeHealth(store.path(), service.workers(), store.CountStates()));
}

void HttpServer::Impl::ListPresets(Exchange& ex) {
  WriteJson(ex, 200, EncodePresetList(PresetFiles(options.presets_dir).All()));
}

void HttpServer::Impl::GetPreset(Exchange& ex) {
  const std::string& name = ex.captures.at(0);
  const std::optional<json> doc = PresetFiles(options.presets_dir).Find(name);
  if (!doc) throw Problem(ProblemKind::kNotFound, "no preset named '" + name + "'");
  WriteJson(ex, 200, *doc);
}

}  // namespace nonholo

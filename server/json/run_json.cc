#include "server/json/run_json.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <ctime>
#include <map>
#include <set>

namespace nonholo {
namespace {

using nlohmann::json;

json Timestamp(const std::optional<std::int64_t>& ms) {
  return ms ? json(FormatTimestamp(*ms)) : json(nullptr);
}

json ParsedOrNull(const std::string& text) {
  return text.empty() ? json(nullptr) : json::parse(text);
}

/// Appends every leaf of `value` as (JSON pointer, value), the pointers prefixed by `prefix`.
void AppendLeaves(const json& value, const std::string& prefix,
                  std::vector<std::pair<std::string, json>>& out) {
  const json leaves = value.flatten();
  for (const auto& [pointer, leaf] : leaves.items()) out.emplace_back(prefix + pointer, leaf);
}

/// Where a described plant's resolved description is in a run's parameters (RunParameters):
/// its name at the pointer, its fields under it.
constexpr std::string_view kModel = "/plant/model";

}  // namespace

std::string FormatTimestamp(std::int64_t ms) {
  const std::time_t seconds = static_cast<std::time_t>(ms / 1000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char buffer[40];
  const std::size_t n = std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%S", &utc);
  char millis[8];
  std::snprintf(millis, sizeof millis, ".%03dZ", static_cast<int>(ms % 1000));
  return std::string(buffer, n) + millis;
}

double RunProgress(const RunRecord& run, std::optional<double> live) {
  switch (run.state) {
    case RunState::kQueued:
      return 0.0;
    case RunState::kRunning:
      return live.value_or(0.0);
    case RunState::kSucceeded:
      return 1.0;
    default:
      if (run.duration <= 0 || !run.t_reached) return 0.0;
      return std::clamp(*run.t_reached / run.duration, 0.0, 1.0);
  }
}

json EncodeRun(const RunRecord& run, std::optional<double> live_progress,
               const std::string* scenario_json) {
  json j = {{"id", run.id},
            {"job_id", run.job_id},
            {"name", run.name},
            {"controller", run.controller},
            {"label", run.label},
            {"controller_index", run.controller_index},
            {"status", ToString(run.state)},
            {"progress", RunProgress(run, live_progress)},
            {"horizon", run.duration},
            {"created_at", FormatTimestamp(run.created_ms)},
            {"started_at", Timestamp(run.started_ms)},
            {"finished_at", Timestamp(run.finished_ms)}};
  if (scenario_json) j["scenario"] = json::parse(*scenario_json);
  j["metrics"] = ParsedOrNull(run.metrics_json);
  j["assumptions"] = ParsedOrNull(run.assumptions_json);
  if (run.error_reason.empty()) {
    j["error"] = nullptr;
  } else {
    j["error"] = {{"reason", run.error_reason},
                  {"message", run.error_message},
                  {"t_reached", run.t_reached ? json(*run.t_reached) : json(nullptr)}};
  }
  const auto seconds = [](std::optional<std::int64_t> from, std::optional<std::int64_t> to) {
    return from && to ? json(static_cast<double>(*to - *from) / 1000.0) : json(nullptr);
  };
  j["timings"] = {{"queued_s", seconds(run.created_ms, run.started_ms)},
                  {"run_s", seconds(run.started_ms, run.finished_ms)},
                  {"wall_time", run.stats.wall_time},
                  {"rhs_evals", run.stats.rhs_evals},
                  {"steps", run.stats.steps},
                  {"rejected_steps", run.stats.rejected_steps}};
  if (scenario_json) {
    j["series"] = {{"rate", run.series_rate},
                   {"rows", run.series_rows},
                   {"channels", run.series_names},
                   {"units", run.series_units}};
  }
  return j;
}

std::string CompareLink(const std::vector<std::int64_t>& run_ids) {
  std::string link = "/compare?runs=";
  for (std::size_t i = 0; i < run_ids.size(); ++i) {
    if (i) link += ',';
    link += std::to_string(run_ids[i]);
  }
  return link;
}

json EncodeJob(const JobRecord& job, const std::vector<RunRecord>& runs,
               const std::vector<json>& summaries,
               const std::optional<std::pair<std::int64_t, std::uint64_t>>& sample) {
  const bool any_running = std::any_of(
      runs.begin(), runs.end(), [](const RunRecord& r) { return r.state == RunState::kRunning; });
  const bool all_done =
      std::all_of(runs.begin(), runs.end(), [](const RunRecord& r) { return IsTerminal(r.state); });
  return {{"id", job.id},
          {"name", job.name},
          {"created_at", FormatTimestamp(job.created_ms)},
          {"status", all_done      ? "finished"
                     : any_running ? "running"
                                   : "queued"},
          {"run_ids", job.run_ids},
          {"compare", CompareLink(job.run_ids)},
          {"runs", summaries},
          {"study",
           sample ? json({{"id", sample->first}, {"sample", sample->second}}) : json(nullptr)}};
}

std::vector<std::pair<std::string, json>> RunParameters(const json& scenario,
                                                        int controller_index) {
  std::vector<std::pair<std::string, json>> out;
  json shared = scenario;
  shared.erase("controllers");
  // A described plant's model is stored resolved (the whole description): its name is one row,
  // its expressions and labels rows under it (CompareParameters shows those only where two
  // descriptions differ).
  json* plant = shared.contains("plant") ? &shared["plant"] : nullptr;
  json model;
  if (plant && plant->is_object() && plant->contains("model") && (*plant)["model"].is_object()) {
    model = std::move((*plant)["model"]);
    (*plant)["model"] = model.value("name", "");
  }
  AppendLeaves(shared, "", out);
  if (model.is_object()) AppendLeaves(model, std::string(kModel), out);
  const json& controllers = scenario.at("controllers");
  if (controller_index >= 0 && static_cast<std::size_t>(controller_index) < controllers.size()) {
    AppendLeaves(controllers[static_cast<std::size_t>(controller_index)], "/controller", out);
  }
  return out;
}

json CompareParameters(const std::vector<std::vector<std::pair<std::string, json>>>& per_run,
                       bool all) {
  std::vector<std::string> order;
  std::vector<std::map<std::string, json>> lookup(per_run.size());
  std::set<std::string> seen;
  for (std::size_t r = 0; r < per_run.size(); ++r) {
    for (const auto& [pointer, value] : per_run[r]) {
      lookup[r].emplace(pointer, value);
      if (seen.insert(pointer).second) order.push_back(pointer);
    }
  }
  json rows = json::array();
  for (const std::string& pointer : order) {
    json values = json::array();
    bool differs = false;
    for (std::size_t r = 0; r < per_run.size(); ++r) {
      auto it = lookup[r].find(pointer);
      values.push_back(it == lookup[r].end() ? json(nullptr) : it->second);
      if (r > 0 && values[r] != values[0]) differs = true;
    }
    // A description's own fields: only where every run has one and they differ (the same
    // description, or runs of other plants, compare by the name alone).
    const bool model_field = pointer.size() > kModel.size() && pointer.starts_with(kModel) &&
                             pointer[kModel.size()] == '/';
    const bool shown = model_field ? differs && std::find(values.begin(), values.end(),
                                                          json(nullptr)) == values.end()
                                   : all || differs;
    if (shown) {
      rows.push_back({{"pointer", pointer}, {"values", std::move(values)}, {"differs", differs}});
    }
  }
  return rows;
}

json EncodeComparison(const std::vector<json>& summaries,
                      const std::vector<std::vector<std::pair<std::string, json>>>& per_run,
                      bool all) {
  return {{"runs", summaries}, {"parameters", CompareParameters(per_run, all)}};
}

json EncodeRunList(const std::vector<json>& summaries,
                   const std::optional<std::string>& next_cursor) {
  return {{"runs", summaries}, {"next_cursor", next_cursor ? json(*next_cursor) : json(nullptr)}};
}

json EncodeHealth(const std::string& database, int workers, const StateCounts& counts,
                  const std::vector<std::string>& warnings) {
  return {
      {"status", "ok"},
      {"version", NONHOLO_VERSION},
      {"database", database},
      {"workers", workers},
      {"runs", {{"queued", counts.queued}, {"running", counts.running}, {"total", counts.total}}},
      {"warnings", warnings}};
}

json EncodePresetList(const std::vector<std::pair<std::string, json>>& presets) {
  json list = json::array();
  for (const auto& [name, doc] : presets) {
    list.push_back({{"name", name},
                    {"title", doc.value("name", name)},
                    {"description", doc.value("description", "")}});
  }
  return {{"presets", std::move(list)}};
}

void AppendJsonNumber(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  out.append(buffer, result.ptr);
}

void AppendJsonString(std::string& out, const std::string& s) { out += json(s).dump(); }

void AppendCsvNumber(std::string& out, double v) {
  if (std::isfinite(v)) {
    AppendJsonNumber(out, v);
  } else {
    out += std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf";
  }
}

std::string SeriesCsvHeader(const RunRecord& run, const std::vector<int>& columns) {
  std::string line;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    line += (i ? "," : "") + run.series_names[columns[i]];
  }
  return line + '\n';
}

void AppendSeriesCsv(std::string& out, std::span<const std::span<const double>> block) {
  const std::size_t rows = block.empty() ? 0 : block[0].size();
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t i = 0; i < block.size(); ++i) {
      if (i) out += ',';
      AppendCsvNumber(out, block[i][r]);
    }
    out += '\n';
  }
}

std::string EncodeSeriesJson(const SeriesPage& page) {
  const RunRecord& run = page.run;
  const std::vector<int>& columns = page.columns;
  const std::size_t rows = page.data.empty() ? 0 : page.data[0].size();
  std::string body;
  body.reserve(rows * columns.size() * 22 + 512);
  body += "{\"run\":" + std::to_string(run.id) + ",\"rate\":";
  AppendJsonNumber(body, run.series_rate);
  body += ",\"t0\":";
  AppendJsonNumber(body, page.t0);
  body += ",\"t1\":";
  AppendJsonNumber(body, page.t1);
  body +=
      ",\"window_rows\":" + std::to_string(page.window_rows) + ",\"rows\":" + std::to_string(rows);
  body += std::string(",\"decimated\":") + (rows < page.window_rows ? "true" : "false");
  body += ",\"columns\":[";
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) body += ',';
    AppendJsonString(body, run.series_names[columns[i]]);
  }
  body += "],\"units\":[";
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) body += ',';
    AppendJsonString(body, static_cast<std::size_t>(columns[i]) < run.series_units.size()
                               ? run.series_units[columns[i]]
                               : std::string());
  }
  body += "],\"data\":[";
  for (std::size_t i = 0; i < page.data.size(); ++i) {
    if (i) body += ',';
    body += '[';
    for (std::size_t k = 0; k < page.data[i].size(); ++k) {
      if (k) body += ',';
      AppendJsonNumber(body, page.data[i][k]);
    }
    body += ']';
  }
  body += "]}";
  return body;
}

}  // namespace nonholo

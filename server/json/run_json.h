#pragma once
/// @file run_json.h
/// JSON shapes of the API's resources (README, "API contract"): run objects, job objects,
/// compare parameter tables, and the fast columnar/CSV writers of series. The scenario,
/// metrics and assumption shapes come from the codec (scenario_json.h); here they are embedded.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "server/store/store.h"

namespace nonholo {

/// "2026-12-14T10:00:00.123Z" for milliseconds since the Unix epoch.
std::string FormatTimestamp(std::int64_t ms);

/// Fraction of simulated time done: live progress for a running run, 0 when queued, 1 when
/// succeeded, t_reached / duration otherwise.
double RunProgress(const RunRecord& run, std::optional<double> live);

/// A run object. With `scenario_json` (the job's resolved scenario) the full object of
/// GET /api/runs/{id}, including "scenario" and "series"; without it, the summary used in
/// listings, jobs and comparisons.
nlohmann::json EncodeRun(const RunRecord& run, std::optional<double> live_progress,
                         const std::string* scenario_json);

/// "/compare?runs=7,8".
std::string CompareLink(const std::vector<std::int64_t>& run_ids);

/// A job object: {"id", "name", "created_at", "status" (queued | running | finished),
/// "run_ids", "compare", "runs": [summaries]}.
nlohmann::json EncodeJob(const JobRecord& job, const std::vector<RunRecord>& runs,
                         const std::vector<nlohmann::json>& summaries);

/// One run's resolved parameters for comparison: the scenario's shared fields at their own
/// JSON pointers ("/plant/m", "/simulation/duration", ...) and the run's own controller under
/// "/controller/..." ("/controller/K/0"). Arrays are flattened to their elements.
std::vector<std::pair<std::string, nlohmann::json>> RunParameters(const nlohmann::json& scenario,
                                                                  int controller_index);

/// The compare table: for every pointer of any run, the value per run (null where a run has
/// none) and whether they differ; only differing rows unless `all`.
nlohmann::json CompareParameters(
    const std::vector<std::vector<std::pair<std::string, nlohmann::json>>>& per_run, bool all);

/// The comparison object {"runs": summaries, "parameters": CompareParameters(per_run, all)}.
nlohmann::json EncodeComparison(
    const std::vector<nlohmann::json>& summaries,
    const std::vector<std::vector<std::pair<std::string, nlohmann::json>>>& per_run, bool all);

/// A page of runs: {"runs": summaries, "next_cursor": the cursor of the next page or null}.
nlohmann::json EncodeRunList(const std::vector<nlohmann::json>& summaries,
                             const std::optional<std::string>& next_cursor);

/// GET /api/health: {"status": "ok", "version", "database", "workers", "runs": {"queued",
/// "running", "total"}}.
nlohmann::json EncodeHealth(const std::string& database, int workers, const StateCounts& counts);

/// The preset list {"presets": [{"name", "title", "description"}]} of (name, scenario document)
/// pairs; the title is the document's "name" (the preset's name without one).
nlohmann::json EncodePresetList(const std::vector<std::pair<std::string, nlohmann::json>>& presets);

/// Appends the shortest round-trip decimal form of v, or "null" for a non-finite value.
void AppendJsonNumber(std::string& out, double v);

/// Appends a JSON string literal.
void AppendJsonString(std::string& out, const std::string& s);

/// Appends the shortest round-trip decimal form of v, or nan, inf or -inf (for CSV).
void AppendCsvNumber(std::string& out, double v);

/// A window of a run's stored series: rows [begin, end) of the columns `columns` (indices into
/// run.series_names, t first), whose values are `data` (full columns, in the same order).
struct SeriesWindow {
  const RunRecord& run;
  const std::vector<int>& columns;
  const std::vector<Store::Column>& data;
  std::size_t begin;
  std::size_t end;
};

/// The window as CSV: a header of column names, then one line per row; non-finite values are
/// nan, inf or -inf.
std::string EncodeSeriesCsv(const SeriesWindow& window);

/// The window as the columnar series object {"run", "rate", "t0", "t1", "window_rows", "rows",
/// "decimated", "columns", "units", "data"} with the rows `keep` only (ascending row indices in
/// [begin, end), e.g. from DecimateMinMax).
std::string EncodeSeriesJson(const SeriesWindow& window, const std::vector<std::size_t>& keep);

}  // namespace nonholo

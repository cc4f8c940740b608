#pragma once
/// @file run_json.h
/// JSON shapes of the API's resources (README, "API contract"): run objects, job objects,
/// compare parameter tables, and the fast columnar/CSV writers of series. The scenario,
/// metrics and assumption shapes come from the codec (scenario_json.h); here they are embedded.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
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
/// listings, jobs and comparisons. Both carry "horizon", the simulated horizon T of the
/// scenario (s), which "progress" is a fraction of.
nlohmann::json EncodeRun(const RunRecord& run, std::optional<double> live_progress,
                         const std::string* scenario_json);

/// "/compare?runs=7,8".
std::string CompareLink(const std::vector<std::int64_t>& run_ids);

/// A job object: {"id", "name", "created_at", "status" (queued | running | finished),
/// "run_ids", "compare", "runs": [summaries], "study": {"id", "sample"} (the study and sample a
/// re-simulated sample's job comes from) | null}.
nlohmann::json EncodeJob(const JobRecord& job, const std::vector<RunRecord>& runs,
                         const std::vector<nlohmann::json>& summaries,
                         const std::optional<std::pair<std::int64_t, std::uint64_t>>& sample);

/// One run's resolved parameters for comparison: the scenario's shared fields at their own
/// JSON pointers ("/plant/m", "/simulation/duration", ...) and the run's own controller under
/// "/controller/..." ("/controller/K/0"). Arrays are flattened to their elements; a described
/// plant's resolved model (its whole description) is the row "/plant/model" (its name) and its
/// fields under "/plant/model/..." ("/plant/model/friction/3").
std::vector<std::pair<std::string, nlohmann::json>> RunParameters(const nlohmann::json& scenario,
                                                                  int controller_index);

/// The compare table: for every pointer of any run, the value per run (null where a run has
/// none) and whether they differ; only differing rows unless `all`. A description's fields
/// ("/plant/model/...") only where every run has a description and they differ: runs of one
/// plant or of different plants compare by its name, two versions of one by what was edited.
nlohmann::json CompareParameters(
    const std::vector<std::vector<std::pair<std::string, nlohmann::json>>>& per_run, bool all);

/// The comparison object {"runs": summaries, "parameters": CompareParameters(per_run, all)}.
nlohmann::json EncodeComparison(
    const std::vector<nlohmann::json>& summaries,
    const std::vector<std::vector<std::pair<std::string, nlohmann::json>>>& per_run, bool all);

/// A page of runs: {"runs": summaries, "next_cursor": the cursor of the next page or null}.
nlohmann::json EncodeRunList(const std::vector<nlohmann::json>& summaries,
                             const std::optional<std::string>& next_cursor);

/// GET /api/health: {"status": "ok", "version", "database" (its file name), "workers", "runs":
/// {"queued", "running", "total"}, "warnings": [text]}.
nlohmann::json EncodeHealth(const std::string& database, int workers, const StateCounts& counts,
                            const std::vector<std::string>& warnings);

/// The preset list {"presets": [{"name", "title", "description"}]} of (name, scenario document)
/// pairs; the title is the document's "name" (the preset's name without one).
nlohmann::json EncodePresetList(const std::vector<std::pair<std::string, nlohmann::json>>& presets);

/// Appends the shortest round-trip decimal form of v, or "null" for a non-finite value.
void AppendJsonNumber(std::string& out, double v);

/// Appends a JSON string literal.
void AppendJsonString(std::string& out, const std::string& s);

/// Appends the shortest round-trip decimal form of v, or nan, inf or -inf (for CSV).
void AppendCsvNumber(std::string& out, double v);

/// The first line of a series CSV: the names of `columns` (indices into run.series_names),
/// comma-separated, and a newline.
std::string SeriesCsvHeader(const RunRecord& run, const std::vector<int>& columns);

/// Appends one CSV line per row of `block` (block[i][k]: column i at its k-th row); numbers in
/// their shortest round-trip form, non-finite values as nan, inf or -inf.
void AppendSeriesCsv(std::string& out, std::span<const std::span<const double>> block);

/// A decimated window of a run's series, as the columnar series object shows it.
struct SeriesPage {
  const RunRecord& run;
  const std::vector<int>& columns;               ///< indices into run.series_names, t first
  double t0;                                     ///< start of the window asked for (s)
  double t1;                                     ///< end of the window asked for (s)
  std::size_t window_rows;                       ///< recorded rows in [t0, t1]
  const std::vector<std::vector<double>>& data;  ///< the rows kept, one vector per column
};

/// The columnar series object {"run", "rate", "t0", "t1", "window_rows", "rows", "decimated",
/// "columns", "units", "data"}.
std::string EncodeSeriesJson(const SeriesPage& page);

}  // namespace nonholo

// POST /api/studies, GET /api/studies, GET and DELETE /api/studies/{id},
// GET /api/studies/compare, GET /api/studies/{id}/samples, GET /api/studies/{id}/scatter,
// POST /api/studies/{id}/samples/{k}/runs, POST /api/studies/{id}/cancel and /resume,
// GET /api/study-presets[/{name}], GET and POST /api/scenario-fields.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <memory>

#include "engine/plants/described_plant.h"
#include "engine/scenario/scenario_fields.h"
#include "server/http/cursor.h"
#include "server/http/list_query.h"
#include "server/http/query.h"
#include "server/http/route_context.h"
#include "server/http/text.h"
#include "server/json/preset_files.h"
#include "server/json/run_json.h"
#include "server/json/scenario_json.h"
#include "server/json/study_json.h"

namespace nonholo {
namespace {

using nlohmann::json;

constexpr std::size_t kDefaultSampleLimit = 100;
constexpr std::size_t kMaxSampleLimit = 500;
constexpr std::size_t kDefaultScatterPoints = 2000;
constexpr std::size_t kMaxScatterPoints = 20000;
constexpr std::size_t kCsvPage = 1000;
constexpr std::size_t kMaxCompareStudies = 8;

std::vector<FieldError> StudyErrors(const std::vector<StudyIssue>& issues) {
  std::vector<FieldError> errors;
  for (const StudyIssue& i : issues)
    errors.push_back({i.pointer, "", i.message, i.sample, i.field});
  return errors;
}

std::string MetricNames() {
  std::string names;
  for (const SampleMetric& m : SampleMetrics())
    names += (names.empty() ? "" : ", ") + std::string(m.name);
  return names;
}

/// A metric named by query parameter `name`, or a problem listing the metrics.
std::size_t MetricParameter(const std::string& name, const std::string& value) {
  const std::optional<std::size_t> m = FindSampleMetric(value);
  if (!m) throw BadParameter(name, "unknown metric '" + value + "'; use one of " + MetricNames());
  return *m;
}

/// The cursor after `row` of a page sorted by `sort`:
/// "s2:<sort>:<MetricRank>:<value bits or n>:<k>:<c>".
std::string SampleCursor(const std::string& sort, const std::optional<std::size_t>& metric,
                         const SampleRow& row) {
  const StudyRowKey key = StudyRowKey::Of(row, metric);
  std::string value = "n";
  if (key.value) {
    char hex[17];
    const auto end =
        std::to_chars(hex, hex + sizeof hex, std::bit_cast<std::uint64_t>(*key.value), 16);
    value.assign(hex, end.ptr);
  }
  return EncodeOpaque("s2:" + sort + ":" + std::to_string(static_cast<int>(key.rank)) + ":" +
                      value + ":" + std::to_string(row.sample) + ":" +
                      std::to_string(row.controller));
}

std::optional<StudyRowKey> ParseSampleCursor(const std::string& cursor, const std::string& sort) {
  const std::optional<std::string> raw = DecodeOpaque(cursor);
  if (!raw) return std::nullopt;
  const std::vector<std::string_view> parts = Split(*raw, ':');
  if (parts.size() != 6 || parts[0] != "s2" || parts[1] != sort) return std::nullopt;
  StudyRowKey key;
  const std::optional<std::int64_t> rank = ParseInteger(parts[2]);
  if (!rank || *rank < 0 || *rank > static_cast<int>(MetricRank::kFailed)) return std::nullopt;
  key.rank = static_cast<MetricRank>(*rank);
  if (parts[3] != "n") {
    std::uint64_t bits = 0;
    const auto r = std::from_chars(parts[3].data(), parts[3].data() + parts[3].size(), bits, 16);
    if (r.ec != std::errc() || r.ptr != parts[3].data() + parts[3].size()) return std::nullopt;
    key.value = std::bit_cast<double>(bits);
  }
  if ((key.rank == MetricRank::kNumber) != key.value.has_value()) return std::nullopt;
  const std::optional<std::int64_t> sample = ParseInteger(parts[4]);
  const std::optional<std::int64_t> controller = ParseInteger(parts[5]);
  if (!sample || !controller || *sample < 0 || *controller < 0) return std::nullopt;
  key.sample = static_cast<std::uint64_t>(*sample);
  key.controller = static_cast<std::size_t>(*controller);
  return key;
}

/// read(record) (StudyService::StoredStudy or Expansion), or a problem (409 study-unreadable)
/// when the stored document cannot be read (a damaged database, or one of another version).
template <class Read>
auto Readable(const StudyRecord& record, Read read) {
  try {
    return read(record);
  } catch (const std::exception& e) {
    throw Problem(ProblemKind::kStudyUnreadable,
                  "study " + std::to_string(record.id) + " cannot be read: " + e.what());
  }
}

Study ReadableStudy(const StudyRecord& record) {
  return Readable(record, StudyService::StoredStudy);
}

/// The summary of a stored study; one whose document cannot be read is still listed, with
/// error {"reason": "unreadable"} saying why.
json SummaryOf(const StudyRecord& record) {
  try {
    return EncodeStudySummary(record, StudyService::StoredStudy(record));
  } catch (const std::exception& e) {
    return EncodeUnreadableStudySummary(record, e.what());
  }
}

/// Indices of `count` of n items evenly spread, first and last included (all when count >= n).
std::vector<std::size_t> Spread(std::size_t n, std::size_t count) {
  std::vector<std::size_t> out;
  if (n <= count) {
    for (std::size_t i = 0; i < n; ++i) out.push_back(i);
    return out;
  }
  for (std::size_t j = 0; j < count; ++j) out.push_back(j * (n - 1) / (count - 1));
  return out;
}

}  // namespace

StudyRecord HttpServer::Impl::RequireStudy(std::int64_t id) {
  std::optional<StudyRecord> study = store.GetStudy(id);
  if (!study) {
    throw Problem(ProblemKind::kNotFound, "study " + std::to_string(id) + " does not exist");
  }
  return *std::move(study);
}

void HttpServer::Impl::CreateStudy(Exchange& ex) {
  const bool wait = ParseFlag("wait", ex.Param("wait"));
  const json doc = ParseBody(ex);
  const PresetFiles presets(options.presets_dir);
  const StudyDecodeResult decoded = DecodeStudy(
      doc, [&](const std::string& name) { return presets.Find(name); }, studies.limits(),
      PresetFiles(options.plants_dir));
  if (!decoded.issues.empty()) {
    throw Problem(ProblemKind::kInvalidStudy,
                  decoded.issues.size() == 1
                      ? decoded.issues[0].pointer + ": " + decoded.issues[0].message
                      : std::to_string(decoded.issues.size()) + " fields of the study are invalid",
                  StudyErrors(decoded.issues));
  }
  const StudySubmitOutcome out = studies.Submit(decoded.study);
  switch (out.kind) {
    case StudySubmitOutcome::Kind::kOverLimit:
      throw Problem(ProblemKind::kLimitExceeded, out.issues.front().message,
                    StudyErrors(out.issues));
    case StudySubmitOutcome::Kind::kStopping:
      throw Problem(ProblemKind::kUnavailable, "the server is shutting down")
          .WithHeader("Retry-After", "5");
    case StudySubmitOutcome::Kind::kAccepted:
      break;
  }
  const WaitOutcome waited = WaitIfAsked(
      wait, [&](std::chrono::milliseconds timeout) { return studies.Wait(out.study_id, timeout); });
  const StudyRecord record = RequireStudy(out.study_id);
  const std::string location = "/api/studies/" + std::to_string(out.study_id);
  ex.res.set_header("Location", location);
  if (waited == WaitOutcome::kStopping) {
    // Shutting down: its finished samples are kept and the rest run at the next start.
    throw Problem(ProblemKind::kUnavailable,
                  "the server is shutting down; study " + std::to_string(out.study_id) +
                      " resumes when the server starts again: " + location)
        .WithHeader("Location", location)
        .WithHeader("Retry-After", "5");
  }
  WriteJson(ex, waited == WaitOutcome::kTimedOut ? 202 : 200,
            EncodeStudySummary(record, decoded.study));
}

void HttpServer::Impl::ListStudies(Exchange& ex) {
  StudyQuery query;
  query.limit = ParseListLimit(ex.Param("limit"));
  query.before_id = ParseListCursor(ex.Param("cursor"));
  query.states = ParseStates<StudyState>(ex.Param("status"), ParseStudyState,
                                         "queued, running, succeeded, failed, cancelled, "
                                         "interrupted or incomplete");
  query.name_contains = ParseNameFilter(ex.Param("q"));
  const std::size_t limit = query.limit;
  query.limit = limit + 1;
  std::vector<StudyRecord> records = store.ListStudies(query);
  json next = nullptr;
  if (records.size() > limit) {
    records.resize(limit);
    next = EncodeCursor(records.back().id);
  }
  json list = json::array();
  for (const StudyRecord& r : records) {
    list.push_back(SummaryOf(r));
  }
  WriteJson(ex, 200, {{"studies", std::move(list)}, {"next_cursor", std::move(next)}});
}

void HttpServer::Impl::GetStudy(Exchange& ex) {
  const StudyRecord record = RequireStudy(ex.Id());
  std::vector<std::size_t> grid_metrics;
  if (const std::optional<std::string> v = ex.Param("grid_metrics"); v && !v->empty()) {
    for (std::string_view name : Split(*v, ',')) {
      const std::size_t m = MetricParameter("grid_metrics", std::string(Trim(name)));
      if (std::find(grid_metrics.begin(), grid_metrics.end(), m) == grid_metrics.end()) {
        grid_metrics.push_back(m);
      }
    }
  } else {
    for (const char* name : {"e_q.table_norm", "e_u.table_norm", "tau.table_norm"}) {
      grid_metrics.push_back(*FindSampleMetric(name));
    }
  }
  // Whatever is stored, the study is shown: what cannot be read or computed is null, and
  // error (unreadable) or statistics_error says why.
  json body = SummaryOf(record);
  body["document"] = json::parse(record.document, nullptr, false);
  if (body["document"].is_discarded()) body["document"] = nullptr;
  body["statistics"] = nullptr;
  body["statistics_error"] = nullptr;
  try {
    const Study study = ReadableStudy(record);
    body["statistics"] = EncodeStudyStatistics(*studies.Report(record), study, grid_metrics);
    if (const std::vector<ShardStatus> shards = studies.Shards(record); !shards.empty()) {
      body["shards"] = EncodeShards(shards);
    }
  } catch (const std::exception& e) {
    body["statistics"] = nullptr;
    body["statistics_error"] = std::string("the statistics cannot be computed: ") + e.what();
  }
  if (IsTerminal(record.state)) return WriteValidated(ex, Dump(body), kJson);
  WriteJson(ex, 200, body);
}

void HttpServer::Impl::CompareStudies(Exchange& ex) {
  const std::string range = "2 to " + std::to_string(kMaxCompareStudies);
  const std::optional<std::string> ids_param = ex.Param("ids");
  if (!ids_param || ids_param->empty()) {
    throw BadParameter("ids", "list " + range + " study ids to compare, e.g. ids=1,2");
  }
  std::vector<std::int64_t> ids;
  for (std::string_view s : Split(*ids_param, ',')) {
    const std::optional<std::int64_t> id = ParseInteger(Trim(s));
    if (!id || *id < 1) throw BadParameter("ids", "'" + std::string(s) + "' is not a study id");
    if (std::find(ids.begin(), ids.end(), *id) != ids.end()) {
      throw BadParameter("ids", "study " + std::to_string(*id) + " is listed twice");
    }
    ids.push_back(*id);
  }
  if (ids.size() < 2 || ids.size() > kMaxCompareStudies) {
    throw BadParameter("ids", "compare " + range + " studies, not " + std::to_string(ids.size()));
  }
  const std::size_t metric =
      MetricParameter("metric", ex.Param("metric").value_or("e_q.table_norm"));
  std::vector<StudyRecord> records;
  for (std::int64_t id : ids) {
    records.push_back(RequireStudy(id));
    Readable(records.back(), StudyService::Expansion);
  }
  WriteJson(ex, 200,
            EncodeStudyComparison(nonholo::CompareStudies(studies, store, records, metric)));
}

void HttpServer::Impl::DeleteStudy(Exchange& ex) {
  if (!studies.Delete(ex.Id())) {
    throw Problem(ProblemKind::kNotFound, "study " + ex.captures[0] + " does not exist");
  }
  ex.res.status = 204;
}

void HttpServer::Impl::GetStudySamples(Exchange& ex) {
  const StudyRecord record = RequireStudy(ex.Id());
  const Study study = ReadableStudy(record);
  StudyRowQuery query;
  query.study_id = record.id;
  if (const std::optional<std::string> v = ex.Param("controller"); v && !v->empty()) {
    const std::optional<std::int64_t> c = ParseInteger(*v);
    if (!c || *c < 0 || *c >= record.controllers) {
      std::string known;
      for (std::size_t i = 0; i < study.base.controllers.size(); ++i) {
        known += (i ? ", " : "") + std::to_string(i) + " (" + study.base.controllers[i].label + ")";
      }
      throw BadParameter("controller", "must be the index of a controller: " + known);
    }
    query.controller = static_cast<std::size_t>(*c);
  }
  if (const std::optional<std::string> v = ex.Param("status"); v && !v->empty()) {
    if (*v != "succeeded" && *v != "failed") {
      throw BadParameter("status", "must be succeeded or failed");
    }
    query.status = *v == "succeeded" ? RunStatus::kSucceeded : RunStatus::kFailed;
  }
  std::string sort = ex.Param("sort").value_or("sample");
  if (sort.empty()) sort = "sample";
  query.descending = sort.starts_with('-');
  const std::string key = query.descending ? sort.substr(1) : sort;
  if (key != "sample") {
    if (!FindSampleMetric(key)) {
      throw BadParameter("sort", "unknown sort '" + sort + "'; use sample or a metric (" +
                                     MetricNames() + "), '-' first for descending");
    }
    query.metric = FindSampleMetric(key);
  }
  bool csv = false;
  if (const std::optional<std::string> f = ex.Param("format")) {
    if (*f == "csv") {
      csv = true;
    } else if (*f != "json") {
      throw BadParameter("format", "must be json or csv");
    }
  }
  const std::size_t limit =
      ParseLimit("limit", ex.Param("limit"), kDefaultSampleLimit, kMaxSampleLimit);
  if (const std::optional<std::string> v = ex.Param("cursor"); v && !v->empty()) {
    query.after = ParseSampleCursor(*v, sort);
    if (!query.after) {
      throw BadParameter("cursor", "is not a cursor this server issued for sort=" + sort);
    }
  }

  if (csv) {
    // Streamed a page at a time: constant memory for any number of rows.
    struct Stream {
      Store* store;
      StudyRowQuery query;
      Study study;
      bool header = true;
    };
    auto stream = std::make_shared<Stream>(Stream{&store, query, study});
    stream->query.limit = kCsvPage;
    ex.res.set_header("Content-Disposition",
                      "attachment; filename=\"study-" + std::to_string(record.id) + ".csv\"");
    ex.res.set_header("Cache-Control", "no-store");
    ex.res.set_chunked_content_provider(
        "text/csv; charset=utf-8", [stream](std::size_t, httplib::DataSink& sink) {
          std::string text;
          if (stream->header) {
            text = StudyCsvHeader(stream->study);
            stream->header = false;
          }
          std::size_t rows = 0;
          stream->store->ForEachStudyRow(stream->query, [&](const SampleRow& row) {
            AppendStudyCsvRow(text, row, stream->study);
            stream->query.after = StudyRowKey::Of(row, stream->query.metric);
            ++rows;
            return true;
          });
          if (!text.empty() && !sink.write(text.data(), text.size())) return false;
          if (rows < kCsvPage) sink.done();
          return true;
        });
    return;
  }
  query.limit = limit + 1;
  std::vector<SampleRow> rows = store.ReadStudyRows(query);
  std::optional<std::string> next;
  if (rows.size() > limit) {
    rows.resize(limit);
    next = SampleCursor(sort, query.metric, rows.back());
  }
  WriteJson(ex, 200, EncodeSamplePage(rows, study, next));
}

void HttpServer::Impl::GetStudyScatter(Exchange& ex) {
  const StudyRecord record = RequireStudy(ex.Id());
  const Study study = ReadableStudy(record);
  const std::string x = ex.Param("x").value_or("");
  std::size_t parameter = study.parameters.size();
  std::string pointers;
  for (std::size_t p = 0; p < study.parameters.size(); ++p) {
    if (study.parameters[p].pointer == x) parameter = p;
    pointers += (p ? ", " : "") + study.parameters[p].pointer;
  }
  if (parameter == study.parameters.size()) {
    throw BadParameter("x", "must be the pointer of a varied parameter: " + pointers);
  }
  const std::optional<std::string> y = ex.Param("y");
  if (!y) throw BadParameter("y", "name the metric to plot, e.g. y=e_q.table_norm");
  const std::size_t metric = MetricParameter("y", *y);
  const std::size_t max_points =
      ParseLimit("max_points", ex.Param("max_points"), kDefaultScatterPoints, kMaxScatterPoints);
  if (max_points < 2) throw BadParameter("max_points", "must be an integer from 2 to 20000");

  std::vector<ScatterSeries> series;
  for (std::size_t c = 0; c < study.base.controllers.size(); ++c) {
    struct Point {
      std::uint64_t sample;
      double x, y;
    };
    std::vector<Point> succeeded, failed;
    StudyRowQuery query;
    query.study_id = record.id;
    query.controller = c;
    store.ForEachStudyRow(query, [&](const SampleRow& row) {
      const Point p{row.sample, row.values.at(parameter), row.metrics[metric]};
      (row.status == RunStatus::kSucceeded ? succeeded : failed).push_back(p);
      return true;
    });
    std::vector<std::pair<const Point*, bool>> kept;
    for (std::size_t i : Spread(succeeded.size(), max_points))
      kept.emplace_back(&succeeded[i], false);
    for (std::size_t i : Spread(failed.size(), max_points)) kept.emplace_back(&failed[i], true);
    std::sort(kept.begin(), kept.end(),
              [](const auto& a, const auto& b) { return a.first->sample < b.first->sample; });
    ScatterSeries s;
    s.n_succeeded = succeeded.size();
    s.n_failed = failed.size();
    for (const auto& [p, is_failed] : kept) {
      s.sample.push_back(p->sample);
      s.x.push_back(p->x);
      s.y.push_back(p->y);
      s.failed.push_back(is_failed);
    }
    series.push_back(std::move(s));
  }
  WriteJson(ex, 200, EncodeScatter(x, *y, study, series));
}

void HttpServer::Impl::RerunStudySample(Exchange& ex) {
  const StudyRecord record = RequireStudy(ex.Id());
  const std::int64_t k = ex.Id(1);
  if (k >= record.samples) {
    throw Problem(ProblemKind::kNotFound, "study " + ex.captures[0] + " has samples 0 to " +
                                              std::to_string(record.samples - 1));
  }
  const StudyExpansion expansion = Readable(record, StudyService::Expansion);
  const Sample sample = expansion.Expand(static_cast<std::uint64_t>(k));
  Scenario scenario = expansion.Materialize(sample);
  scenario.name = record.name + " sample " + std::to_string(k);
  std::string values;
  for (std::size_t i = 0; i < sample.values.size(); ++i) {
    std::string number;
    AppendJsonNumber(number, sample.values[i]);
    values += (i ? ", " : "") + expansion.study().parameters[i].pointer + " = " + number;
  }
  scenario.description = "sample " + std::to_string(k) + " of study " + ex.captures[0] + " (" +
                         record.name + "): " + values;
  // The same sample's runs again are the same runs (deterministic): asking again gets the job
  // that has them instead of simulating again.
  const std::string key = StudyService::SampleJobKey(record, static_cast<std::uint64_t>(k));
  const SubmitOutcome out = service.Submit(scenario, key);
  CheckSubmitted(out, key);
  const std::optional<JobRecord> job = store.GetJob(out.job_id);
  if (!job) throw Problem(ProblemKind::kNotFound, "the job was deleted meanwhile");
  ex.res.set_header("Location", "/api/jobs/" + std::to_string(out.job_id));
  WriteJson(ex, 202, JobJson(*job));
}

void HttpServer::Impl::CancelStudy(Exchange& ex) {
  const std::int64_t id = ex.Id();
  const CancelOutcome outcome = studies.Cancel(id, options.cancel_wait);
  if (outcome == CancelOutcome::kNotFound) {
    throw Problem(ProblemKind::kNotFound, "study " + ex.captures[0] + " does not exist");
  }
  const StudyRecord record = RequireStudy(id);
  if (outcome == CancelOutcome::kFinished) {
    throw Problem(ProblemKind::kStudyFinished,
                  "study " + ex.captures[0] + " has already ended as " + ToString(record.state));
  }
  WriteJson(ex, outcome == CancelOutcome::kCancelled ? 200 : 202, SummaryOf(record));
}

void HttpServer::Impl::ResumeStudy(Exchange& ex) {
  const StudyRecord before = RequireStudy(ex.Id());
  if (!studies.Resume(before.id)) {
    throw Problem(ProblemKind::kStudyNotResumable,
                  "study " + ex.captures[0] + " is " + ToString(RequireStudy(before.id).state) +
                      "; only an incomplete, failed, cancelled or interrupted study resumes");
  }
  const StudyRecord record = RequireStudy(before.id);
  WriteJson(ex, 202, SummaryOf(record));
}

void HttpServer::Impl::ListStudyPresets(Exchange& ex) {
  WriteJson(ex, 200, EncodePresetList(PresetFiles(options.study_presets_dir).All()));
}

void HttpServer::Impl::GetStudyPreset(Exchange& ex) {
  const std::string& name = ex.captures.at(0);
  const std::optional<json> doc = PresetFiles(options.study_presets_dir).Find(name);
  if (!doc) throw Problem(ProblemKind::kNotFound, "no study preset named '" + name + "'");
  WriteJson(ex, 200, *doc);
}

void HttpServer::Impl::GetScenarioFields(Exchange& ex) {
  const std::optional<std::string> preset = ex.Param("preset");
  const std::optional<std::string> plant = ex.Param("plant");
  if (preset && plant) {
    throw BadParameter("plant", "give preset or plant, not both");
  }
  if (plant) {
    if (plant->empty()) throw BadParameter("plant", "name a plant description, e.g. plant=wmr");
    // The plant's parameters at the description's values (its other fields depend on a
    // scenario: name a preset or POST one).
    Scenario s;
    s.plant.type = kDescribedPlantType;
    try {
      s.plant.model = DescribedModel::Compile(RequirePlant(*plant));
    } catch (const DescriptionError& e) {
      throw Problem(ProblemKind::kInternal,
                    "plant description '" + *plant + "' does not compile: " + e.what());
    }
    s.plant.parameters = s.plant.model->TrueParameters();
    s.nominal.parameters = s.plant.model->NominalParameters(s.plant.parameters);
    WriteJson(ex, 200, EncodeNumericFields(PlantParameterFields(s)));
    return;
  }
  if (!preset || preset->empty()) {
    throw BadParameter("preset",
                       "name a scenario preset, e.g. preset=paper-cdc2022, or a plant, e.g. "
                       "plant=tractor-trailer (or POST a scenario)");
  }
  const std::optional<json> doc = PresetFiles(options.presets_dir).Find(*preset);
  if (!doc) throw Problem(ProblemKind::kNotFound, "no preset named '" + *preset + "'");
  const DecodeResult decoded = DecodeScenario(*doc, PresetFiles(options.plants_dir));
  if (!decoded.issues.empty()) {
    throw Problem(ProblemKind::kInternal, "preset '" + *preset + "' is not a valid scenario");
  }
  WriteJson(ex, 200, EncodeNumericFields(NumericFields(decoded.scenario)));
}

void HttpServer::Impl::PostScenarioFields(Exchange& ex) {
  WriteJson(ex, 200, EncodeNumericFields(NumericFields(ScenarioBody(ex))));
}

}  // namespace nonholo

// POST /api/runs, GET /api/runs, GET /api/runs/{id}, GET /api/runs/{id}/series,
// POST /api/runs/{id}/cancel, DELETE /api/runs/{id}.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "server/http/cursor.h"
#include "server/http/etag.h"
#include "server/http/list_query.h"
#include "server/http/query.h"
#include "server/http/route_context.h"
#include "server/http/text.h"
#include "server/json/run_json.h"
#include "server/json/scenario_json.h"
#include "server/store/series_codec.h"

namespace nonholo {
namespace {

using nlohmann::json;

constexpr std::size_t kDefaultMaxPoints = 2000;
constexpr std::size_t kMaxPoints = 200000;
constexpr std::size_t kMaxIdempotencyKey = 200;
constexpr std::size_t kCsvRowsPerWrite = 256;

}  // namespace

std::vector<FieldError> IssueErrors(const std::vector<ScenarioIssue>& issues) {
  std::vector<FieldError> errors;
  for (const ScenarioIssue& i : issues) errors.push_back({i.pointer, "", i.message});
  return errors;
}

RunRecord HttpServer::Impl::RequireRun(std::int64_t id) {
  std::optional<RunRecord> run = store.GetRun(id);
  if (!run) throw Problem(ProblemKind::kNotFound, "run " + std::to_string(id) + " does not exist");
  return *std::move(run);
}

json HttpServer::Impl::Summary(const RunRecord& run) {
  return EncodeRun(run, service.Progress(run.id), nullptr);
}

json HttpServer::Impl::ParseBody(Exchange& ex) {
  ParseResult parsed = ParseJsonLimited(ex.req.body, 32);
  if (!parsed.value) {
    std::vector<FieldError> errors;
    if (!parsed.pointer.empty()) errors.push_back({parsed.pointer, "", parsed.error});
    throw Problem(ProblemKind::kMalformedJson, parsed.error, std::move(errors));
  }
  return *std::move(parsed.value);
}

WaitOutcome HttpServer::Impl::WaitIfAsked(
    bool wait, const std::function<WaitOutcome(std::chrono::milliseconds)>& done) {
  if (!wait) return WaitOutcome::kTimedOut;
  // Each waiting request holds an HTTP thread: at most a quarter of them wait, so that the API
  // and the dashboard keep answering; past that the answer is the 202 without waiting.
  WaitOutcome waited = WaitOutcome::kTimedOut;
  if (waiters.fetch_add(1) < std::max(1, options.threads / 4)) waited = done(options.wait_timeout);
  waiters.fetch_sub(1);
  return waited;
}

Scenario HttpServer::Impl::ScenarioBody(Exchange& ex) {
  DecodeResult decoded = DecodeScenario(ParseBody(ex), PresetFiles(options.plants_dir));
  if (!decoded.issues.empty()) {
    // With this server's limits, so that one answer names everything there is to change.
    std::vector<ScenarioIssue> issues = decoded.issues;
    MergeIssues(issues, service.CheckLimits(decoded.scenario));
    const std::string over = issues.size() > decoded.issues.size() ? " or over its limits" : "";
    throw Problem(ProblemKind::kInvalidScenario,
                  std::to_string(issues.size()) + " field(s) of the scenario are invalid" + over,
                  IssueErrors(issues));
  }
  return std::move(decoded.scenario);
}

void HttpServer::Impl::CheckSubmitted(const SubmitOutcome& out, const std::string& key) {
  switch (out.kind) {
    case SubmitOutcome::Kind::kOverLimit:
      throw Problem(ProblemKind::kLimitExceeded, out.issues.front().message,
                    IssueErrors(out.issues));
    case SubmitOutcome::Kind::kQueueFull:
      throw Problem(ProblemKind::kQueueFull, out.message).WithHeader("Retry-After", "5");
    case SubmitOutcome::Kind::kKeyConflict:
      throw Problem(ProblemKind::kIdempotencyConflict,
                    "Idempotency-Key '" + key + "' was used for job " + std::to_string(out.job_id) +
                        " with a different scenario");
    case SubmitOutcome::Kind::kStopping:
      throw Problem(ProblemKind::kUnavailable, "the server is shutting down")
          .WithHeader("Retry-After", "5");
    case SubmitOutcome::Kind::kReplayed:
    case SubmitOutcome::Kind::kAccepted:
      break;
  }
}

void HttpServer::Impl::CreateRuns(Exchange& ex) {
  const bool wait = ParseFlag("wait", ex.Param("wait"));
  const std::string key = ex.req.get_header_value("Idempotency-Key");
  if (key.size() > kMaxIdempotencyKey ||
      !std::all_of(key.begin(), key.end(), [](char c) { return c > ' ' && c < 127; })) {
    throw Problem(ProblemKind::kBadRequest, "Idempotency-Key must be 1 to " +
                                                std::to_string(kMaxIdempotencyKey) +
                                                " visible ASCII characters");
  }

  const SubmitOutcome out = service.Submit(ScenarioBody(ex), key);
  if (out.kind == SubmitOutcome::Kind::kReplayed) ex.res.set_header("Idempotent-Replayed", "true");
  CheckSubmitted(out, key);
  const WaitOutcome waited = WaitIfAsked(wait, [&](std::chrono::milliseconds timeout) {
    return service.WaitForRuns(out.run_ids, timeout);
  });
  const std::optional<JobRecord> job = store.GetJob(out.job_id);
  if (!job) throw Problem(ProblemKind::kNotFound, "the job was deleted meanwhile");
  const std::string location = "/api/jobs/" + std::to_string(out.job_id);
  ex.res.set_header("Location", location);
  const json body = JobJson(*job);
  if (waited == WaitOutcome::kStopping && body.at("status") != "finished") {
    // Shutting down: the runs that did not run stay queued for the next start.
    throw Problem(ProblemKind::kUnavailable,
                  "the server is shutting down; job " + std::to_string(out.job_id) +
                      " stays queued and resumes when the server starts again: " + location)
        .WithHeader("Location", location)
        .WithHeader("Retry-After", "5");
  }
  WriteJson(ex, waited == WaitOutcome::kTimedOut ? 202 : 200, body);
}

void HttpServer::Impl::ListRuns(Exchange& ex) {
  RunQuery query;
  query.limit = ParseListLimit(ex.Param("limit"));
  query.before_id = ParseListCursor(ex.Param("cursor"));
  query.states = ParseStates<RunState>(ex.Param("status"), ParseRunState,
                                       "queued, running, succeeded, failed, cancelled or "
                                       "interrupted");
  if (const std::optional<std::string> v = ex.Param("controller"); v && !v->empty()) {
    const std::vector<std::string> types = ControllerTypes();
    if (std::find(types.begin(), types.end(), *v) == types.end()) {
      std::string known;
      for (const std::string& t : types) known += (known.empty() ? "" : ", ") + t;
      throw BadParameter("controller", "unknown controller '" + *v + "'; use " + known);
    }
    query.controller = *v;
  }
  query.name_contains = ParseNameFilter(ex.Param("q"));
  const std::size_t limit = query.limit;
  query.limit = limit + 1;
  std::vector<RunRecord> runs = store.ListRuns(query);
  std::optional<std::string> next;
  if (runs.size() > limit) {
    runs.resize(limit);
    next = EncodeCursor(runs.back().id);
  }
  std::vector<json> summaries;
  for (const RunRecord& run : runs) summaries.push_back(Summary(run));
  WriteJson(ex, 200, EncodeRunList(summaries, next));
}

void HttpServer::Impl::GetRun(Exchange& ex) {
  const RunRecord run = RequireRun(ex.Id());
  const std::optional<JobRecord> job = store.GetJob(run.job_id);
  if (!job) throw Problem(ProblemKind::kNotFound, "run " + ex.captures[0] + " does not exist");
  const json body = EncodeRun(run, service.Progress(run.id), &job->scenario_json);
  if (IsTerminal(run.state)) return WriteValidated(ex, Dump(body), kJson);
  WriteJson(ex, 200, body);
}

void HttpServer::Impl::GetSeries(Exchange& ex) {
  const RunRecord run = RequireRun(ex.Id());
  if (!IsTerminal(run.state)) {
    throw Problem(ProblemKind::kNotFinished, "run " + ex.captures[0] + " is " +
                                                 ToString(run.state) +
                                                 "; its series is stored when it ends");
  }
  if (run.series_names.empty() || run.series_rows == 0) {
    throw Problem(ProblemKind::kNotFound, "run " + ex.captures[0] + " ended as " +
                                              ToString(run.state) +
                                              " before it recorded any sample; it has no series");
  }
  bool csv = false;
  if (const std::optional<std::string> f = ex.Param("format")) {
    if (*f == "csv") {
      csv = true;
    } else if (*f != "json") {
      throw BadParameter("format", "must be json or csv");
    }
  }
  // Columns: t first, then the requested names or groups ("e_q" = e_q.x, e_q.y, e_q.phi).
  std::vector<int> columns = {0};
  const auto add = [&](int c) {
    if (std::find(columns.begin(), columns.end(), c) == columns.end()) columns.push_back(c);
  };
  const int n_columns = static_cast<int>(run.series_names.size());
  const std::optional<std::string> channels = ex.Param("channels");
  if (!channels || channels->empty()) {
    for (int c = 1; c < n_columns; ++c) add(c);
  } else {
    std::vector<FieldError> unknown;
    for (std::string_view token : Split(*channels, ',')) {
      token = Trim(token);
      bool found = false;
      for (int c = 0; c < n_columns; ++c) {
        const std::string& name = run.series_names[c];
        if (name == token ||
            (name.size() > token.size() && name.starts_with(token) && name[token.size()] == '.')) {
          add(c);
          found = true;
        }
      }
      if (!found) {
        unknown.push_back({"", "channels", "unknown channel '" + std::string(token) + "'"});
      }
    }
    if (!unknown.empty()) {
      std::string known;
      for (const std::string& name : run.series_names) known += (known.empty() ? "" : ", ") + name;
      throw Problem(ProblemKind::kInvalidParameter, "unknown channel(s); this run has: " + known,
                    std::move(unknown));
    }
  }
  // Window [begin, end) of rows: t_k = k / rate. t1 defaults to the last recorded time (or t0,
  // if that is later).
  const double rate = run.series_rate;
  const auto rows = static_cast<std::size_t>(run.series_rows);
  const auto time_param = [&](const char* name, double fallback) {
    const std::optional<std::string> v = ex.Param(name);
    if (!v) return fallback;
    const std::optional<double> t = ParseFinite(*v);
    if (!t) throw BadParameter(name, "must be a finite number of seconds");
    return *t;
  };
  const double t0 = time_param("t0", 0.0);
  const double t1 =
      time_param("t1", std::max(t0, rate > 0 ? static_cast<double>(rows - 1) / rate : 0.0));
  if (t1 < t0) throw BadParameter("t1", "must not be less than t0");
  std::size_t max_points = kDefaultMaxPoints;
  if (const std::optional<std::string> v = ex.Param("max_points")) {
    const std::optional<std::int64_t> n = ParseInteger(*v);
    if (!n || *n < 2 || *n > static_cast<std::int64_t>(kMaxPoints)) {
      throw BadParameter("max_points",
                         "must be an integer from 2 to " + std::to_string(kMaxPoints));
    }
    max_points = static_cast<std::size_t>(*n);
  }
  std::size_t begin = 0, end = 0;
  if (rate > 0) {
    const double first = std::ceil(t0 * rate - 1e-9);
    const double last = std::floor(std::min(t1 * rate, 1e18) + 1e-9);
    if (last >= 0 && first <= static_cast<double>(rows - 1) && first <= last) {
      begin = static_cast<std::size_t>(std::max(0.0, first));
      end = static_cast<std::size_t>(std::min(last, static_cast<double>(rows - 1))) + 1;
    }
  }

  if (csv) {
    ex.res.set_header("Content-Disposition",
                      "attachment; filename=\"run-" + std::to_string(run.id) + ".csv\"");
    // The rows of an ended run never change, so the tag names them: the body is streamed and
    // never in memory whole.
    std::string identity = "csv " + std::to_string(run.id) + " " +
                           std::to_string(run.finished_ms.value_or(0)) + " " +
                           std::to_string(begin) + " " + std::to_string(end) + " " NONHOLO_VERSION;
    for (int c : columns) identity.append(" ").append(std::to_string(c));
    if (NotModified(ex, EntityTag(identity))) return;
    return StreamCsv(ex, run, columns, begin, end);
  }
  MinMaxDecimator decimator(columns.size(), begin, end, max_points);
  SeriesCursor cursor(store, run.id, columns, begin, end);
  while (cursor.Next()) decimator.Feed(cursor.row(), cursor.block());
  const SeriesPage page{run, columns, t0, t1, end - begin, decimator.values()};
  WriteValidated(ex, EncodeSeriesJson(page), kJson);
}

void HttpServer::Impl::StreamCsv(Exchange& ex, const RunRecord& run, std::vector<int> columns,
                                 std::size_t begin, std::size_t end) {
  struct Stream {
    SeriesCursor cursor;
    std::string text;  // the header first, then the lines of a few rows at a time
    std::size_t done;  // rows of the cursor's block already sent
    std::size_t rows;  // rows of the cursor's block
  };
  auto stream = std::make_shared<Stream>(Stream{
      SeriesCursor(store, run.id, columns, begin, end, true), SeriesCsvHeader(run, columns), 0, 0});
  const std::int64_t id = run.id;
  ex.res.status = 200;
  // Called by the library while it sends the body, after this handler has returned. Each call
  // writes the lines of at most kCsvRowsPerWrite rows: memory stays that of one block of chunks
  // and a few hundred lines, whatever the run's size.
  ex.res.set_chunked_content_provider(
      "text/csv; charset=utf-8", [stream, id](std::size_t, httplib::DataSink& sink) {
        Stream& s = *stream;
        try {
          if (s.done == s.rows && s.cursor.Next()) {
            s.done = 0;
            s.rows = s.cursor.block().front().size();
          }
          if (s.done < s.rows) {
            const std::size_t n = std::min(kCsvRowsPerWrite, s.rows - s.done);
            std::vector<std::span<const double>> lines;
            for (std::span<const double> column : s.cursor.block()) {
              lines.push_back(column.subspan(s.done, n));
            }
            AppendSeriesCsv(s.text, lines);
            s.done += n;
          }
          if (s.text.empty()) {
            sink.done();
            return true;
          }
          const bool written = sink.write(s.text.data(), s.text.size());
          s.text.clear();
          return written;
        } catch (const std::exception& e) {
          // The status line is sent: all that is left is to cut the body short.
          std::fprintf(stderr, "nonholo: CSV of run %lld failed: %s\n", static_cast<long long>(id),
                       e.what());
          return false;
        }
      });
}

void HttpServer::Impl::CancelRun(Exchange& ex) {
  const std::int64_t id = ex.Id();
  const CancelOutcome outcome = service.Cancel(id, options.cancel_wait);
  if (outcome == CancelOutcome::kNotFound) {
    throw Problem(ProblemKind::kNotFound, "run " + ex.captures[0] + " does not exist");
  }
  const RunRecord run = RequireRun(id);
  if (outcome == CancelOutcome::kFinished) {
    throw Problem(ProblemKind::kConflict,
                  "run " + ex.captures[0] + " has already ended as " + ToString(run.state));
  }
  WriteJson(ex, outcome == CancelOutcome::kCancelled ? 200 : 202, Summary(run));
}

void HttpServer::Impl::DeleteRun(Exchange& ex) {
  if (!service.Delete(ex.Id())) {
    throw Problem(ProblemKind::kNotFound, "run " + ex.captures[0] + " does not exist");
  }
  ex.res.status = 204;
}

}  // namespace nonholo

#pragma once
/// @file route_context.h
/// Internal to http/: what every route handler shares. The server's state (Impl), the request
/// in flight (Exchange) and the ways to answer. Each resource's handlers live in their own
/// <resource>_routes.cc; the route table is in http_server.cc.

// clang-format off
// Eigen (through the engine's headers) must come before httplib.h: httplib.h pulls in
// <resolv.h>, whose _res macro breaks Eigen's headers.
#include "engine/plants/plant_description.h"
#include "engine/simulation/registry.h"
#include "server/jobs/run_service.h"
#include "server/jobs/study_service.h"
#include "server/store/store.h"
#include <httplib.h>
// clang-format on

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "server/http/http_server.h"
#include "server/http/problem.h"

namespace nonholo {

inline constexpr const char* kJson = "application/json";
inline constexpr const char* kProblemJson = "application/problem+json";

/// JSON text of `value`; invalid UTF-8 that a client sent (and a problem echoes) is replaced by
/// U+FFFD instead of throwing.
std::string Dump(const nlohmann::json& value);

/// Issues of a document (a scenario, a plant description) as the field errors of a problem
/// (run_routes.cc).
std::vector<FieldError> IssueErrors(const std::vector<ScenarioIssue>& issues);

/// One request in flight.
struct Exchange {
  const httplib::Request& req;
  httplib::Response& res;
  std::vector<std::string> captures;

  std::int64_t Id(std::size_t i = 0) const { return std::stoll(captures.at(i)); }
  std::optional<std::string> Param(const char* name) const {
    if (!req.has_param(name)) return std::nullopt;
    return req.get_param_value(name);
  }
};

struct HttpServer::Impl {
  RunService& service;
  StudyService& studies;
  Store& store;
  HttpOptions options;
  httplib::Server server;
  bool loopback = true;
  std::atomic<int> waiters{0};  ///< POST ?wait=true requests now holding an HTTP thread

  using Handler = void (Impl::*)(Exchange&);
  struct Route {
    const char* method;
    const char* path;
    /// What the route's JSON body is ("the scenario"), for the 415 that asks for it; nullptr
    /// for a route that takes no body.
    const char* body;
    Handler handler;
    /// A POST whose body is a question (what a scenario's fields are, whether a description
    /// checks): it changes nothing, so a server's token does not guard it.
    bool query;
  };
  /// Every API route, in registration order (http_server.cc).
  static const std::vector<Route>& Table();
  /// Whether `req` is one of the API's questions asked with a body (a route marked `query`).
  static bool IsQuery(const httplib::Request& req);

  Impl(RunService& s, StudyService& studies_, Store& st, HttpOptions o)
      : service(s), studies(studies_), store(st), options(std::move(o)) {}

  // --- plumbing (http_server.cc, pre_routing.cc) ---------------------------------------------

  void Configure();
  /// Host, token and body checks, then the route's handler or the static files.
  httplib::Server::HandlerResponse PreRoute(const httplib::Request& req, httplib::Response& res);
  /// The answer to Expect: 100-continue: 100, or 413 for a body that would be refused.
  int ExpectContinue(const httplib::Request& req, httplib::Response& res) const;
  void Dispatch(Handler handler, Exchange& ex);
  void Log(const httplib::Request& req, const httplib::Response& res) const;

  static void WriteProblem(httplib::Response& res, const Problem& p);
  static void WriteJson(Exchange& ex, int status, const nlohmann::json& body);
  /// Writes a body with a strong ETag that clients revalidate on every use (no-cache); 304 when
  /// the client has it. For finished runs (which never change) and static files.
  static void WriteValidated(Exchange& ex, std::string body, const std::string& content_type);
  /// Sets the strong ETag `etag` (revalidated on every use); answers 304 and returns true when
  /// the client has that representation already.
  static bool NotModified(Exchange& ex, const std::string& etag);

  // --- shared by several resources (run_routes.cc, job_routes.cc) ----------------------------

  /// The run, or a 404 problem.
  RunRecord RequireRun(std::int64_t id);
  /// The run's summary object with its live progress.
  nlohmann::json Summary(const RunRecord& run);
  /// The job object with its runs' summaries.
  nlohmann::json JobJson(const JobRecord& job);
  /// The JSON body parsed with ParseJsonLimited, or a malformed-json problem.
  nlohmann::json ParseBody(Exchange& ex);
  /// The body decoded as a scenario, or an invalid-scenario problem naming every bad field.
  Scenario ScenarioBody(Exchange& ex);
  /// Throws the problem of a submission that was not accepted (over a limit, queue full, ...).
  static void CheckSubmitted(const SubmitOutcome& out, const std::string& idempotency_key);
  /// Holds the request until `done(timeout)` returns for ?wait=true, for at most a quarter of
  /// the HTTP threads at once (past that, at once); how the wait ended (kTimedOut when it did
  /// not wait).
  WaitOutcome WaitIfAsked(bool wait,
                          const std::function<WaitOutcome(std::chrono::milliseconds)>& done);

  // --- studies (study_routes.cc) ---------------------------------------------------------------

  /// The study, or a 404 problem.
  StudyRecord RequireStudy(std::int64_t id);

  /// The plant description NAME of the --plants folder, or a 404 problem (plant_routes.cc).
  PlantDescription RequirePlant(const std::string& name);

  /// Answers rows [begin, end) of `columns` of an ended run as CSV, streamed a block at a time
  /// (run_routes.cc).
  void StreamCsv(Exchange& ex, const RunRecord& run, std::vector<int> columns, std::size_t begin,
                 std::size_t end);

  // --- static files (static_files.cc) --------------------------------------------------------

  void ServeStatic(Exchange& ex);
  void SendFile(Exchange& ex, const std::string& path);

  // --- handlers, one file per resource -------------------------------------------------------

  void Health(Exchange& ex);              // health_routes.cc
  void ListPresets(Exchange& ex);         // health_routes.cc
  void GetPreset(Exchange& ex);           // health_routes.cc
  void CreateRuns(Exchange& ex);          // run_routes.cc
  void ListRuns(Exchange& ex);            // run_routes.cc
  void GetRun(Exchange& ex);              // run_routes.cc
  void GetSeries(Exchange& ex);           // run_routes.cc
  void CancelRun(Exchange& ex);           // run_routes.cc
  void DeleteRun(Exchange& ex);           // run_routes.cc
  void GetJob(Exchange& ex);              // job_routes.cc
  void Compare(Exchange& ex);             // compare_routes.cc
  void CreateStudy(Exchange& ex);         // study_routes.cc
  void ListStudies(Exchange& ex);         // study_routes.cc
  void GetStudy(Exchange& ex);            // study_routes.cc
  void CompareStudies(Exchange& ex);      // study_routes.cc
  void DeleteStudy(Exchange& ex);         // study_routes.cc
  void GetStudySamples(Exchange& ex);     // study_routes.cc
  void GetStudyScatter(Exchange& ex);     // study_routes.cc
  void RerunStudySample(Exchange& ex);    // study_routes.cc
  void CancelStudy(Exchange& ex);         // study_routes.cc
  void ResumeStudy(Exchange& ex);         // study_routes.cc
  void ListStudyPresets(Exchange& ex);    // study_routes.cc
  void GetStudyPreset(Exchange& ex);      // study_routes.cc
  void GetScenarioFields(Exchange& ex);   // study_routes.cc
  void PostScenarioFields(Exchange& ex);  // study_routes.cc
  void ListPlants(Exchange& ex);          // plant_routes.cc
  void GetPlant(Exchange& ex);            // plant_routes.cc
  void CheckPlant(Exchange& ex);          // plant_routes.cc
  void OpenApi(Exchange& ex);             // openapi_routes.cc
};

}  // namespace nonholo

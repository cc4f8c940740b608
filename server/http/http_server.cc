#include "server/http/http_server.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>
#include <stdexcept>

#include "server/http/etag.h"
#include "server/http/route_context.h"
#include "server/json/run_json.h"

namespace nonholo {
namespace {

using nlohmann::json;

thread_local std::optional<std::chrono::steady_clock::time_point> request_start;

}  // namespace

std::string Dump(const json& value) {
  return value.dump(-1, ' ', false, json::error_handler_t::replace);
}

const std::vector<HttpServer::Impl::Route>& HttpServer::Impl::Table() {
  static const std::vector<Route> table = {
      {"GET", "/api/health", nullptr, &Impl::Health, false},
      {"GET", "/api/presets", nullptr, &Impl::ListPresets, false},
      {"GET", "/api/presets/{name}", nullptr, &Impl::GetPreset, false},
      {"POST", "/api/runs", "the scenario", &Impl::CreateRuns, false},
      {"GET", "/api/runs", nullptr, &Impl::ListRuns, false},
      {"GET", "/api/jobs/{id}", nullptr, &Impl::GetJob, false},
      {"GET", "/api/runs/{id}", nullptr, &Impl::GetRun, false},
      {"DELETE", "/api/runs/{id}", nullptr, &Impl::DeleteRun, false},
      {"GET", "/api/runs/{id}/series", nullptr, &Impl::GetSeries, false},
      {"POST", "/api/runs/{id}/cancel", nullptr, &Impl::CancelRun, false},
      {"GET", "/api/compare", nullptr, &Impl::Compare, false},
      {"POST", "/api/studies", "the study document", &Impl::CreateStudy, false},
      {"GET", "/api/studies", nullptr, &Impl::ListStudies, false},
      {"GET", "/api/studies/compare", nullptr, &Impl::CompareStudies, false},
      {"GET", "/api/studies/{id}", nullptr, &Impl::GetStudy, false},
      {"DELETE", "/api/studies/{id}", nullptr, &Impl::DeleteStudy, false},
      {"GET", "/api/studies/{id}/samples", nullptr, &Impl::GetStudySamples, false},
      {"GET", "/api/studies/{id}/scatter", nullptr, &Impl::GetStudyScatter, false},
      {"POST", "/api/studies/{id}/samples/{k}/runs", nullptr, &Impl::RerunStudySample, false},
      {"POST", "/api/studies/{id}/cancel", nullptr, &Impl::CancelStudy, false},
      {"POST", "/api/studies/{id}/resume", nullptr, &Impl::ResumeStudy, false},
      {"GET", "/api/study-presets", nullptr, &Impl::ListStudyPresets, false},
      {"GET", "/api/study-presets/{name}", nullptr, &Impl::GetStudyPreset, false},
      {"GET", "/api/plants", nullptr, &Impl::ListPlants, false},
      {"GET", "/api/plants/{name}", nullptr, &Impl::GetPlant, false},
      {"POST", "/api/plants/check", "the plant description", &Impl::CheckPlant, true},
      {"GET", "/api/scenario-fields", nullptr, &Impl::GetScenarioFields, false},
      {"POST", "/api/scenario-fields", "the scenario", &Impl::PostScenarioFields, true},
      {"GET", "/api/openapi.json", nullptr, &Impl::OpenApi, false},
  };
  return table;
}

void HttpServer::Impl::Configure() {
  const int threads = std::max(4, options.threads);
  server.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  server.set_tcp_nodelay(true);
  server.set_keep_alive_timeout(2);
  server.set_keep_alive_max_count(10000);
  server.set_read_timeout(5);
  server.set_write_timeout(5);
  server.set_payload_max_length(options.max_body);

  server.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    request_start = std::chrono::steady_clock::now();
    return PreRoute(req, res);
  });
  server.set_expect_100_continue_handler(
      [this](const httplib::Request& req, httplib::Response& res) {
        return ExpectContinue(req, res);
      });
  for (const Route& route : Table()) {
    if (route.body == nullptr) continue;
    const Handler handler = route.handler;
    server.Post(route.path, [this, handler](const httplib::Request& req, httplib::Response& res) {
      Exchange ex{req, res, {}};
      Dispatch(handler, ex);
    });
  }
  // Statuses the library sets itself (malformed request line, body too large, ...) get a
  // problem body; bodies a handler wrote are kept.
  server.set_error_handler(
      httplib::Server::HandlerWithResponse([](const httplib::Request&, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        const ProblemKind kind = KindForStatus(res.status);
        WriteProblem(res, Problem(kind, std::string(Describe(kind).title) + " (HTTP " +
                                            std::to_string(res.status) + ")"));
        return httplib::Server::HandlerResponse::Handled;
      }));
  server.set_exception_handler(
      [](const httplib::Request& req, httplib::Response& res, std::exception_ptr) {
        std::fprintf(stderr, "nonholo: unhandled exception in %s %s\n", req.method.c_str(),
                     req.path.c_str());
        WriteProblem(res, Problem(ProblemKind::kInternal, "the request could not be completed"));
      });
  if (options.log_requests) {
    server.set_logger(
        [this](const httplib::Request& req, const httplib::Response& res) { Log(req, res); });
  }
}

void HttpServer::Impl::Log(const httplib::Request& req, const httplib::Response& res) const {
  json line = {{"ts", FormatTimestamp(NowMs())},
               {"method", req.method},
               {"path", req.path},
               {"status", res.status}};
  if (request_start) {
    line["ms"] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - *request_start)
            .count();
  }
  request_start.reset();
  const std::string text = Dump(line) + "\n";
  std::fwrite(text.data(), 1, text.size(), stderr);
}

void HttpServer::Impl::Dispatch(Handler handler, Exchange& ex) {
  try {
    (this->*handler)(ex);
  } catch (const Problem& p) {
    WriteProblem(ex.res, p);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nonholo: %s %s failed: %s\n", ex.req.method.c_str(), ex.req.path.c_str(),
                 e.what());
    WriteProblem(ex.res, Problem(ProblemKind::kInternal, "the request could not be completed"));
  }
}

void HttpServer::Impl::WriteProblem(httplib::Response& res, const Problem& p) {
  res.status = p.status();
  for (const auto& [name, value] : p.headers()) res.set_header(name, value);
  res.set_content(Dump(p.ToJson()), kProblemJson);
}

void HttpServer::Impl::WriteJson(Exchange& ex, int status, const json& body) {
  ex.res.status = status;
  ex.res.set_header("Cache-Control", "no-store");
  ex.res.set_content(Dump(body), kJson);
}

bool HttpServer::Impl::NotModified(Exchange& ex, const std::string& etag) {
  ex.res.set_header("ETag", etag);
  ex.res.set_header("Cache-Control", "no-cache");
  if (!ex.req.has_header("If-None-Match") ||
      !NoneMatch(ex.req.get_header_value("If-None-Match"), etag)) {
    return false;
  }
  ex.res.status = 304;
  return true;
}

void HttpServer::Impl::WriteValidated(Exchange& ex, std::string body,
                                      const std::string& content_type) {
  if (NotModified(ex, EntityTag(body))) return;
  ex.res.status = 200;
  ex.res.set_content(std::move(body), content_type);
}

// ---------------------------------------------------------------------------------------------

HttpServer::HttpServer(RunService& service, StudyService& studies, Store& store,
                       HttpOptions options)
    : impl_(std::make_unique<Impl>(service, studies, store, std::move(options))) {
  impl_->loopback = IsLoopbackHost(impl_->options.host);
  impl_->Configure();
}

HttpServer::~HttpServer() { Stop(); }

int HttpServer::Bind() {
  const HttpOptions& o = impl_->options;
  if (!impl_->loopback && o.token.empty()) {
    throw std::runtime_error("binding " + o.host +
                             " (not loopback) needs a token: --token or NONHOLO_TOKEN");
  }
  if (o.port == 0) {
    const int port = impl_->server.bind_to_any_port(o.host);
    if (port <= 0) throw std::runtime_error("cannot bind " + o.host + " on any port");
    return port;
  }
  if (!impl_->server.bind_to_port(o.host, o.port)) {
    throw std::runtime_error("cannot bind " + o.host + ":" + std::to_string(o.port));
  }
  return o.port;
}

bool HttpServer::Listen() { return impl_->server.listen_after_bind(); }

void HttpServer::Stop() {
  if (impl_->server.is_running()) impl_->server.stop();
}

bool HttpServer::IsRunning() const { return impl_->server.is_running(); }

std::vector<RouteInfo> HttpServer::Routes() {
  std::vector<RouteInfo> routes;
  for (const Impl::Route& r : Impl::Table()) routes.push_back({r.method, r.path});
  return routes;
}

}  // namespace nonholo

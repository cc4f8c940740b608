#pragma once
/// @file http_server.h
/// The HTTP API and the dashboard's static files: the only code that knows HTTP (cpp-httplib,
/// status codes, headers). Every error is an RFC 9457 application/problem+json document.

#include <chrono>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace nonholo {

class RunService;
class Store;
class StudyService;

/// Configuration of the HTTP side.
struct HttpOptions {
  std::string host = "127.0.0.1";                  ///< address to bind
  int port = 8080;                                 ///< port; 0 picks a free one
  std::string web_dir = "web";                     ///< dashboard files (index.html, js/, css/)
  std::string presets_dir = "data/presets";        ///< scenario presets served by /api/presets
  std::string study_presets_dir = "data/studies";  ///< study presets (/api/study-presets)
  std::string plants_dir = "data/plants";          ///< plant descriptions (/api/plants, plant.model)
  std::string token;               ///< bearer token for mutating requests; empty: none
  std::size_t max_body = 1 << 20;  ///< largest request body (bytes)
  int threads = 32;                ///< HTTP worker threads (one per open connection)
  bool log_requests = true;        ///< one JSON line per request on stderr
  std::chrono::milliseconds wait_timeout{std::chrono::minutes(5)};  ///< longest ?wait=true
  std::chrono::milliseconds cancel_wait{std::chrono::seconds(2)};   ///< cancel waits this long
};

/// One route of the API: method and path template, e.g. {"GET", "/api/runs/{id}"}.
struct RouteInfo {
  std::string method;
  std::string path;
};

/// The HTTP server. Bind(), then Listen() on some thread; Stop() from any thread.
class HttpServer {
 public:
  /// A server over `service`, `studies` and `store` (all must outlive it).
  HttpServer(RunService& service, StudyService& studies, Store& store, HttpOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds the listening socket. Returns the port. Throws std::runtime_error if it cannot bind,
  /// or if the host is not loopback and there is no token.
  int Bind();
  /// Serves until Stop(). Returns false if it failed to serve.
  bool Listen();
  /// Stops listening and closes the connections; Listen() returns.
  void Stop();
  /// Whether Listen() is serving.
  bool IsRunning() const;

  /// Every API route (static files excluded), in registration order.
  static std::vector<RouteInfo> Routes();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Whether `host` names the loopback interface ("localhost", 127.0.0.0/8, "::1").
bool IsLoopbackHost(const std::string& host);

/// The OpenAPI 3.1 document describing every route of Routes(), its `servers` entry naming
/// `server_url` (e.g. "http://127.0.0.1:8080", the address a request came in on): openapi.json
/// with the scenario schemas' field facts written from the engine's field table
/// (WriteFieldFacts, server/json/field_schema_json.h).
std::string OpenApiDocument(const std::string& server_url);

}  // namespace nonholo

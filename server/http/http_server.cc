#include "server/http/http_server.h"

// clang-format off
// Eigen (through the engine's headers) must come before httplib.h: httplib.h pulls in
// <resolv.h>, whose _res macro breaks Eigen's headers.
#include "engine/registry.h"
#include <httplib.h>
// clang-format on
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "server/http/problem.h"
#include "server/jobs/run_service.h"
#include "server/json/run_json.h"
#include "server/json/scenario_json.h"
#include "server/store/series_codec.h"
#include "server/store/store.h"

namespace nonholo {
namespace {

using nlohmann::json;

constexpr std::size_t kDefaultListLimit = 50;
constexpr std::size_t kMaxListLimit = 200;
constexpr std::size_t kDefaultMaxPoints = 2000;
constexpr std::size_t kMaxPoints = 200000;
constexpr std::size_t kMaxCompare = 20;
constexpr std::size_t kMaxIdempotencyKey = 200;
constexpr std::size_t kMaxNameFilter = 200;
constexpr const char* kJson = "application/json";
constexpr const char* kProblemJson = "application/problem+json";

/// The uPlot files the dashboard loads, served from web/node_modules/uplot/dist/.
constexpr std::array<const char*, 2> kVendorFiles = {"uPlot.iife.min.js", "uPlot.min.css"};

thread_local std::optional<std::chrono::steady_clock::time_point> request_start;

/// Declared body length: the Content-Length value, 0 when absent, empty when malformed.
std::optional<std::uint64_t> ContentLength(const httplib::Request& req) {
  if (!req.has_header("Content-Length")) return 0;
  const std::string v = req.get_header_value("Content-Length");
  std::uint64_t n = 0;
  const auto r = std::from_chars(v.data(), v.data() + v.size(), n);
  if (r.ec != std::errc() || r.ptr != v.data() + v.size()) return std::nullopt;
  return n;
}

bool IsMutating(const std::string& method) {
  return method == "POST" || method == "PUT" || method == "PATCH" || method == "DELETE";
}

std::string Lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> Split(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = s.find(sep, start);
    parts.push_back(s.substr(start, end == std::string_view::npos ? end : end - start));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return parts;
}

/// Removes the "br" coding from Accept-Encoding. Debian's cpp-httplib compresses with brotli at
/// quality 11 whenever a client offers it (every browser does), which costs tens of milliseconds
/// per series response; without "br" the library falls back to gzip.
void DropBrotli(httplib::Request& req) {
  const auto it = req.headers.find("Accept-Encoding");
  if (it == req.headers.end()) return;
  std::string kept;
  for (std::string_view coding : Split(it->second, ',')) {
    coding = Trim(coding);
    if (Lower(Trim(coding.substr(0, coding.find(';')))) == "br") continue;
    kept += (kept.empty() ? "" : ", ") + std::string(coding);
  }
  it->second = kept;
}

/// JSON text of `value`; invalid UTF-8 that a client sent (and a problem echoes) is replaced by
/// U+FFFD instead of throwing.
std::string Dump(const json& value) {
  return value.dump(-1, ' ', false, json::error_handler_t::replace);
}

/// Strong entity tag of a body: FNV-1a 64 in hex, quoted.
std::string EntityTag(std::string_view body) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : body) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buffer[24];
  std::snprintf(buffer, sizeof buffer, "\"%016llx\"", static_cast<unsigned long long>(h));
  return buffer;
}

/// Whether an If-None-Match header value matches `etag` (weak comparison, RFC 9110 13.1.2).
bool NoneMatch(const std::string& header, const std::string& etag) {
  for (std::string_view tag : Split(header, ',')) {
    tag = Trim(tag);
    if (tag == "*") return true;
    if (tag.starts_with("W/")) tag.remove_prefix(2);
    if (tag == etag) return true;
  }
  return false;
}

bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  }
  return diff == 0;
}

/// The host part of a Host header ("[::1]:8080" -> "::1", "localhost:80" -> "localhost").
std::string HostPart(const std::string& header) {
  if (header.starts_with("[")) {
    const std::size_t close = header.find(']');
    return close == std::string::npos ? header : header.substr(1, close - 1);
  }
  return header.substr(0, header.find(':'));
}

std::string MimeType(const std::string& path) {
  const std::string ext = Lower(std::filesystem::path(path).extension().string());
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".ico") return "image/x-icon";
  if (ext == ".txt") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

/// Regular file at `root`/`rel`, with no symlink anywhere below root; empty if not.
std::optional<std::string> SafeFile(const std::string& root, const std::vector<std::string>& rel) {
  std::string path = root;
  struct stat st {};
  for (const std::string& segment : rel) {
    path += "/" + segment;
    if (lstat(path.c_str(), &st) != 0 || S_ISLNK(st.st_mode)) return std::nullopt;
  }
  if (!S_ISREG(st.st_mode)) return std::nullopt;
  return path;
}

std::optional<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

Problem BadParameter(const std::string& name, const std::string& message) {
  return Problem(ProblemKind::kInvalidParameter, "query parameter '" + name + "': " + message,
                 {FieldError{"", name, message}});
}

std::optional<std::int64_t> ParseInteger(std::string_view s) {
  std::int64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

std::optional<double> ParseFinite(std::string_view s) {
  double v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return v;
}

std::string EncodeCursor(std::int64_t id) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
  const std::string raw = "v1:" + std::to_string(id);
  std::string out;
  std::uint32_t buffer = 0;
  int bits = 0;
  for (unsigned char c : raw) {
    buffer = (buffer << 8) | c;
    bits += 8;
    while (bits >= 6) {
      bits -= 6;
      out += kAlphabet[(buffer >> bits) & 63];
    }
  }
  if (bits > 0) out += kAlphabet[(buffer << (6 - bits)) & 63];
  return out;
}

std::optional<std::int64_t> DecodeCursor(std::string_view cursor) {
  std::string raw;
  std::uint32_t buffer = 0;
  int bits = 0;
  for (char c : cursor) {
    int v = -1;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    if (c >= '0' && c <= '9') v = c - '0' + 52;
    if (c == '-') v = 62;
    if (c == '_') v = 63;
    if (v < 0) return std::nullopt;
    buffer = (buffer << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      raw += static_cast<char>((buffer >> bits) & 0xff);
    }
  }
  if (!raw.starts_with("v1:")) return std::nullopt;
  const std::optional<std::int64_t> id = ParseInteger(std::string_view(raw).substr(3));
  if (!id || *id < 1) return std::nullopt;
  return id;
}

/// Matches a path against a template whose segments may be "{id}" (decimal, up to 18 digits)
/// or "{name}" (letters, digits, '-', '_'). Fills the captures.
bool MatchTemplate(std::string_view pattern, std::string_view path,
                   std::vector<std::string>& captures) {
  const std::vector<std::string_view> want = Split(pattern, '/');
  const std::vector<std::string_view> have = Split(path, '/');
  if (want.size() != have.size()) return false;
  captures.clear();
  for (std::size_t i = 0; i < want.size(); ++i) {
    const std::string_view w = want[i], h = have[i];
    if (w == "{id}") {
      if (h.empty() || h.size() > 18 ||
          !std::all_of(h.begin(), h.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        return false;
      }
      captures.emplace_back(h);
    } else if (w == "{name}") {
      if (h.empty() || !std::all_of(h.begin(), h.end(), [](char c) {
            return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
          })) {
        return false;
      }
      captures.emplace_back(h);
    } else if (w != h) {
      return false;
    }
  }
  return true;
}

}  // namespace

bool IsLoopbackHost(const std::string& host) {
  const std::string h = Lower(host);
  if (h == "localhost" || h == "::1" || h == "0:0:0:0:0:0:0:1") return true;
  const std::vector<std::string_view> parts = Split(h, '.');
  if (parts.size() != 4) return false;
  for (std::string_view p : parts) {
    const std::optional<std::int64_t> v = ParseInteger(p);
    if (!v || *v < 0 || *v > 255 || p.size() > 3) return false;
  }
  return parts[0] == "127";
}

// ---------------------------------------------------------------------------------------------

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
  Store& store;
  HttpOptions options;
  httplib::Server server;
  bool loopback = true;
  std::atomic<int> waiters{0};  ///< POST ?wait=true requests now holding an HTTP thread

  using Handler = void (Impl::*)(Exchange&);
  struct Route {
    const char* method;
    const char* path;
    bool takes_body;
    Handler handler;
  };
  static const std::vector<Route>& Table();

  Impl(RunService& s, Store& st, HttpOptions o) : service(s), store(st), options(std::move(o)) {}

  // --- plumbing ------------------------------------------------------------------------------

  void Configure();
  httplib::Server::HandlerResponse PreRoute(const httplib::Request& req, httplib::Response& res);
  void Dispatch(Handler handler, Exchange& ex);
  void Log(const httplib::Request& req, const httplib::Response& res) const;

  static void WriteProblem(httplib::Response& res, const Problem& p) {
    res.status = p.status();
    for (const auto& [name, value] : p.headers()) res.set_header(name, value);
    res.set_content(Dump(p.ToJson()), kProblemJson);
  }
  static void WriteJson(Exchange& ex, int status, const json& body) {
    ex.res.status = status;
    ex.res.set_header("Cache-Control", "no-store");
    ex.res.set_content(Dump(body), kJson);
  }
  /// Writes a body with a strong ETag that clients revalidate on every use (no-cache); 304 when
  /// the client has it. For finished runs (which never change) and static files.
  static void WriteValidated(Exchange& ex, std::string body, const std::string& content_type) {
    const std::string etag = EntityTag(body);
    ex.res.set_header("ETag", etag);
    ex.res.set_header("Cache-Control", "no-cache");
    if (ex.req.has_header("If-None-Match") &&
        NoneMatch(ex.req.get_header_value("If-None-Match"), etag)) {
      ex.res.status = 304;
      return;
    }
    ex.res.status = 200;
    ex.res.set_content(std::move(body), content_type);
  }

  RunRecord RequireRun(std::int64_t id) {
    std::optional<RunRecord> run = store.GetRun(id);
    if (!run)
      throw Problem(ProblemKind::kNotFound, "run " + std::to_string(id) + " does not exist");
    return *std::move(run);
  }
  json Summary(const RunRecord& run) { return EncodeRun(run, service.Progress(run.id), nullptr); }
  json JobJson(const JobRecord& job) {
    std::vector<RunRecord> runs;
    std::vector<json> summaries;
    for (std::int64_t id : job.run_ids) {
      if (std::optional<RunRecord> run = store.GetRun(id)) {
        summaries.push_back(Summary(*run));
        runs.push_back(*std::move(run));
      }
    }
    return EncodeJob(job, runs, summaries);
  }

  // --- static files --------------------------------------------------------------------------

  void ServeStatic(Exchange& ex);
  void SendFile(Exchange& ex, const std::string& path);

  // --- handlers ------------------------------------------------------------------------------

  void Health(Exchange& ex);
  void ListPresets(Exchange& ex);
  void GetPreset(Exchange& ex);
  void CreateRuns(Exchange& ex);
  void GetJob(Exchange& ex);
  void ListRuns(Exchange& ex);
  void GetRun(Exchange& ex);
  void GetSeries(Exchange& ex);
  void CancelRun(Exchange& ex);
  void DeleteRun(Exchange& ex);
  void Compare(Exchange& ex);
  void OpenApi(Exchange& ex);
};

const std::vector<HttpServer::Impl::Route>& HttpServer::Impl::Table() {
  static const std::vector<Route> table = {
      {"GET", "/api/health", false, &Impl::Health},
      {"GET", "/api/presets", false, &Impl::ListPresets},
      {"GET", "/api/presets/{name}", false, &Impl::GetPreset},
      {"POST", "/api/runs", true, &Impl::CreateRuns},
      {"GET", "/api/runs", false, &Impl::ListRuns},
      {"GET", "/api/jobs/{id}", false, &Impl::GetJob},
      {"GET", "/api/runs/{id}", false, &Impl::GetRun},
      {"DELETE", "/api/runs/{id}", false, &Impl::DeleteRun},
      {"GET", "/api/runs/{id}/series", false, &Impl::GetSeries},
      {"POST", "/api/runs/{id}/cancel", false, &Impl::CancelRun},
      {"GET", "/api/compare", false, &Impl::Compare},
      {"GET", "/api/openapi.json", false, &Impl::OpenApi},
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

  server.set_pre_routing_handler(
      [this](const httplib::Request& req, httplib::Response& res) { return PreRoute(req, res); });
  server.set_expect_100_continue_handler([this](const httplib::Request& req,
                                                httplib::Response& res) {
    if (req.has_header("Transfer-Encoding") || ContentLength(req).value_or(0) > options.max_body) {
      WriteProblem(res,
                   Problem(ProblemKind::kPayloadTooLarge, "request bodies are limited to " +
                                                              std::to_string(options.max_body) +
                                                              " bytes with a Content-Length"));
      return 413;
    }
    return 100;
  });
  for (const Route& route : Table()) {
    if (!route.takes_body) continue;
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

httplib::Server::HandlerResponse HttpServer::Impl::PreRoute(const httplib::Request& req,
                                                            httplib::Response& res) {
  using R = httplib::Server::HandlerResponse;
  request_start = std::chrono::steady_clock::now();
  // The library hands the pre-routing handler a const view of a request it owns as a mutable
  // object, so changing a header here is well defined.
  DropBrotli(const_cast<httplib::Request&>(req));
  Exchange ex{req, res, {}};
  try {
    if (loopback) {
      if (!req.has_header("Host") || !IsLoopbackHost(HostPart(req.get_header_value("Host")))) {
        throw Problem(ProblemKind::kForbiddenHost,
                      "this server answers only requests addressed to a loopback host name");
      }
    }
    if (!options.token.empty() && IsMutating(req.method)) {
      const std::string auth = req.get_header_value("Authorization");
      if (!auth.starts_with("Bearer ") ||
          !ConstantTimeEquals(std::string_view(auth).substr(7), options.token)) {
        throw Problem(ProblemKind::kUnauthorized, "send Authorization: Bearer <token>")
            .WithHeader("WWW-Authenticate", "Bearer realm=\"nonholo\"");
      }
    }
    const std::optional<std::uint64_t> length = ContentLength(req);
    if (!length) throw Problem(ProblemKind::kBadRequest, "malformed Content-Length");
    const bool has_body = req.has_header("Transfer-Encoding") || *length > 0;
    if (req.has_header("Transfer-Encoding")) {
      throw Problem(ProblemKind::kPayloadTooLarge,
                    "chunked request bodies are not accepted; send a Content-Length of at most " +
                        std::to_string(options.max_body) + " bytes");
    }
    if (*length > options.max_body) {
      throw Problem(ProblemKind::kPayloadTooLarge,
                    "request bodies are limited to " + std::to_string(options.max_body) + " bytes");
    }

    const std::string method = req.method == "HEAD" ? "GET" : req.method;
    std::string allow;
    for (const Route& route : Table()) {
      std::vector<std::string> captures;
      if (!MatchTemplate(route.path, req.path, captures)) continue;
      if (route.method != method) {
        allow += std::string(allow.empty() ? "" : ", ") + route.method;
        if (std::string_view(route.method) == "GET") allow += ", HEAD";
        continue;
      }
      if (route.takes_body) {
        const std::string type = Lower(Trim(Split(req.get_header_value("Content-Type"), ';')[0]));
        if (type != kJson) {
          throw Problem(ProblemKind::kUnsupportedMediaType,
                        "send the scenario as Content-Type: application/json");
        }
        const std::string coding = Lower(Trim(req.get_header_value("Content-Encoding")));
        if (!coding.empty() && coding != "identity") {
          throw Problem(ProblemKind::kUnsupportedMediaType,
                        "content codings are not accepted; send the body uncompressed");
        }
        if (!req.has_header("Content-Length")) {
          throw Problem(ProblemKind::kLengthRequired, "send the body with a Content-Length");
        }
        return R::Unhandled;  // the library reads the body and calls the registered handler
      }
      if (has_body) {
        throw Problem(ProblemKind::kBadRequest, "this route takes no request body");
      }
      ex.captures = std::move(captures);
      Dispatch(route.handler, ex);
      return R::Handled;
    }
    if (!allow.empty()) {
      throw Problem(ProblemKind::kMethodNotAllowed, req.method + " is not allowed on " + req.path)
          .WithHeader("Allow", allow);
    }
    if (req.path.starts_with("/api/") || req.path == "/api") {
      throw Problem(ProblemKind::kNotFound, "no API route " + req.path);
    }
    if (method != "GET") {
      throw Problem(ProblemKind::kMethodNotAllowed, "the dashboard's files are read-only")
          .WithHeader("Allow", "GET, HEAD");
    }
    if (has_body) throw Problem(ProblemKind::kBadRequest, "GET takes no request body");
    Dispatch(&Impl::ServeStatic, ex);
  } catch (const Problem& p) {
    WriteProblem(res, p);
  }
  // A body this handler did not read must not be parsed as the next request.
  if (req.has_header("Transfer-Encoding") || ContentLength(req).value_or(1) > 0) {
    res.set_header("Connection", "close");
  }
  return R::Handled;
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

// --- static files ----------------------------------------------------------------------------

void HttpServer::Impl::SendFile(Exchange& ex, const std::string& path) {
  std::optional<std::string> body = ReadFile(path);
  if (!body) throw Problem(ProblemKind::kNotFound, "no such file");
  ex.res.set_header("X-Content-Type-Options", "nosniff");
  WriteValidated(ex, *std::move(body), MimeType(path));
}

void HttpServer::Impl::ServeStatic(Exchange& ex) {
  std::vector<std::string> segments;
  for (std::string_view s : Split(ex.req.path, '/')) {
    if (s.empty()) continue;
    if (s == "." || s == ".." || s.starts_with(".") || s == "node_modules" ||
        s.find('\\') != std::string_view::npos || s.find('\0') != std::string_view::npos) {
      throw Problem(ProblemKind::kNotFound, "no such file");
    }
    segments.emplace_back(s);
  }
  if (segments.size() == 3 && segments[0] == "vendor" && segments[1] == "uplot") {
    for (const char* name : kVendorFiles) {
      if (segments[2] != name) continue;
      if (std::optional<std::string> file =
              SafeFile(options.web_dir, {"node_modules", "uplot", "dist", segments[2]})) {
        return SendFile(ex, *file);
      }
    }
    throw Problem(ProblemKind::kNotFound, "no such file");
  }
  if (segments.empty()) segments.push_back("index.html");
  if (std::optional<std::string> file = SafeFile(options.web_dir, segments)) {
    return SendFile(ex, *file);
  }
  // Dashboard routes (/runs/7, /compare, /new) are the single page's; files have extensions.
  if (segments.back().find('.') == std::string::npos) {
    if (std::optional<std::string> index = SafeFile(options.web_dir, {"index.html"})) {
      return SendFile(ex, *index);
    }
  }
  throw Problem(ProblemKind::kNotFound, "no such file");
}

// --- handlers --------------------------------------------------------------------------------

void HttpServer::Impl::Health(Exchange& ex) {
  const StateCounts counts = store.CountStates();
  WriteJson(ex, 200,
            {{"status", "ok"},
             {"version", NONHOLO_VERSION},
             {"database", store.path()},
             {"workers", service.workers()},
             {"runs",
              {{"queued", counts.queued}, {"running", counts.running}, {"total", counts.total}}}});
}

void HttpServer::Impl::ListPresets(Exchange& ex) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(options.presets_dir, ec)) {
    const std::filesystem::path& p = entry.path();
    if (entry.is_regular_file() && !entry.is_symlink() && p.extension() == ".json") {
      names.push_back(p.stem().string());
    }
  }
  // The paper's presets first, then the others by name.
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    const bool pa = a.starts_with("paper"), pb = b.starts_with("paper");
    return pa != pb ? pa : a < b;
  });
  json list = json::array();
  for (const std::string& name : names) {
    const std::optional<std::string> text = ReadFile(options.presets_dir + "/" + name + ".json");
    if (!text) continue;
    const ParseResult doc = ParseJsonLimited(*text);
    if (!doc.value || !doc.value->is_object()) continue;
    list.push_back({{"name", name},
                    {"title", doc.value->value("name", name)},
                    {"description", doc.value->value("description", "")}});
  }
  WriteJson(ex, 200, {{"presets", std::move(list)}});
}

void HttpServer::Impl::GetPreset(Exchange& ex) {
  const std::string& name = ex.captures.at(0);
  const std::optional<std::string> path = SafeFile(options.presets_dir, {name + ".json"});
  const std::optional<std::string> text = path ? ReadFile(*path) : std::nullopt;
  const ParseResult doc = text ? ParseJsonLimited(*text) : ParseResult{};
  if (!doc.value) throw Problem(ProblemKind::kNotFound, "no preset named '" + name + "'");
  WriteJson(ex, 200, *doc.value);
}

void HttpServer::Impl::CreateRuns(Exchange& ex) {
  bool wait = false;
  if (const std::optional<std::string> w = ex.Param("wait")) {
    if (*w == "true" || *w == "1") {
      wait = true;
    } else if (*w != "false" && *w != "0") {
      throw BadParameter("wait", "must be true or false");
    }
  }
  const std::string key = ex.req.get_header_value("Idempotency-Key");
  if (key.size() > kMaxIdempotencyKey ||
      !std::all_of(key.begin(), key.end(), [](char c) { return c > ' ' && c < 127; })) {
    throw Problem(ProblemKind::kBadRequest, "Idempotency-Key must be 1 to " +
                                                std::to_string(kMaxIdempotencyKey) +
                                                " visible ASCII characters");
  }

  const ParseResult parsed = ParseJsonLimited(ex.req.body, 32);
  if (!parsed.value) {
    std::vector<FieldError> errors;
    if (!parsed.pointer.empty()) errors.push_back({parsed.pointer, "", parsed.error});
    throw Problem(ProblemKind::kMalformedJson, parsed.error, std::move(errors));
  }
  const DecodeResult decoded = DecodeScenario(*parsed.value);
  const auto as_errors = [](const std::vector<ScenarioIssue>& issues) {
    std::vector<FieldError> errors;
    for (const ScenarioIssue& i : issues) errors.push_back({i.pointer, "", i.message});
    return errors;
  };
  if (!decoded.issues.empty()) {
    throw Problem(ProblemKind::kInvalidScenario,
                  std::to_string(decoded.issues.size()) + " field(s) of the scenario are invalid",
                  as_errors(decoded.issues));
  }

  const SubmitOutcome out = service.Submit(decoded.scenario, key);
  switch (out.kind) {
    case SubmitOutcome::Kind::kOverLimit:
      throw Problem(ProblemKind::kLimitExceeded, out.issues.front().message, as_errors(out.issues));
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
      ex.res.set_header("Idempotent-Replayed", "true");
      break;
    case SubmitOutcome::Kind::kAccepted:
      break;
  }
  // Each waiting request holds an HTTP thread: at most a quarter of them wait, so that the API
  // and the dashboard keep answering; past that the answer is the 202 without waiting.
  bool finished = false;
  if (wait && waiters.fetch_add(1) < std::max(1, options.threads / 4)) {
    finished = service.WaitForRuns(out.run_ids, options.wait_timeout);
  }
  if (wait) waiters.fetch_sub(1);
  const std::optional<JobRecord> job = store.GetJob(out.job_id);
  if (!job) throw Problem(ProblemKind::kNotFound, "the job was deleted meanwhile");
  ex.res.set_header("Location", "/api/jobs/" + std::to_string(out.job_id));
  WriteJson(ex, finished ? 200 : 202, JobJson(*job));
}

void HttpServer::Impl::GetJob(Exchange& ex) {
  const std::optional<JobRecord> job = store.GetJob(ex.Id());
  if (!job) throw Problem(ProblemKind::kNotFound, "job " + ex.captures[0] + " does not exist");
  WriteJson(ex, 200, JobJson(*job));
}

void HttpServer::Impl::ListRuns(Exchange& ex) {
  RunQuery query;
  query.limit = kDefaultListLimit;
  if (const std::optional<std::string> v = ex.Param("limit")) {
    const std::optional<std::int64_t> n = ParseInteger(*v);
    if (!n || *n < 1 || *n > static_cast<std::int64_t>(kMaxListLimit)) {
      throw BadParameter("limit", "must be an integer from 1 to " + std::to_string(kMaxListLimit));
    }
    query.limit = static_cast<std::size_t>(*n);
  }
  if (const std::optional<std::string> v = ex.Param("cursor"); v && !v->empty()) {
    query.before_id = DecodeCursor(*v);
    if (!query.before_id) throw BadParameter("cursor", "is not a cursor this server issued");
  }
  if (const std::optional<std::string> v = ex.Param("status"); v && !v->empty()) {
    for (std::string_view s : Split(*v, ',')) {
      const std::optional<RunState> state = ParseRunState(std::string(Trim(s)));
      if (!state) {
        throw BadParameter("status", "unknown status '" + std::string(s) +
                                         "'; use queued, running, succeeded, failed, "
                                         "cancelled or interrupted");
      }
      // Once each: every distinct list would otherwise be its own cached SQL statement.
      if (std::find(query.states.begin(), query.states.end(), *state) == query.states.end()) {
        query.states.push_back(*state);
      }
    }
  }
  if (const std::optional<std::string> v = ex.Param("controller"); v && !v->empty()) {
    const std::vector<std::string> types = ControllerTypes();
    if (std::find(types.begin(), types.end(), *v) == types.end()) {
      std::string known;
      for (const std::string& t : types) known += (known.empty() ? "" : ", ") + t;
      throw BadParameter("controller", "unknown controller '" + *v + "'; use " + known);
    }
    query.controller = *v;
  }
  if (const std::optional<std::string> v = ex.Param("q")) {
    if (v->size() > kMaxNameFilter) {
      throw BadParameter("q", "is longer than " + std::to_string(kMaxNameFilter) + " characters");
    }
    query.name_contains = *v;
  }
  const std::size_t limit = query.limit;
  query.limit = limit + 1;
  std::vector<RunRecord> runs = store.ListRuns(query);
  json next = nullptr;
  if (runs.size() > limit) {
    runs.resize(limit);
    next = EncodeCursor(runs.back().id);
  }
  json list = json::array();
  for (const RunRecord& run : runs) list.push_back(Summary(run));
  WriteJson(ex, 200, {{"runs", std::move(list)}, {"next_cursor", std::move(next)}});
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
  const auto time_param = [&](const char* name, double fallback) {
    const std::optional<std::string> v = ex.Param(name);
    if (!v) return fallback;
    const std::optional<double> t = ParseFinite(*v);
    if (!t) throw BadParameter(name, "must be a finite number of seconds");
    return *t;
  };
  const double t0 = time_param("t0", 0.0);
  const double t1 = time_param("t1", std::numeric_limits<double>::max());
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

  // Window [begin, end) of rows: t_k = k / rate.
  const double rate = run.series_rate;
  const auto rows = static_cast<std::size_t>(run.series_rows);
  std::size_t begin = 0, end = 0;
  if (rows > 0 && rate > 0) {
    const double first = std::ceil(t0 * rate - 1e-9);
    const double last = std::floor(std::min(t1 * rate, 1e18) + 1e-9);
    if (last >= 0 && first <= static_cast<double>(rows - 1) && first <= last) {
      begin = static_cast<std::size_t>(std::max(0.0, first));
      end = static_cast<std::size_t>(std::min(last, static_cast<double>(rows - 1))) + 1;
    }
  }
  const std::vector<Store::Column> data = store.ReadColumns(run.id, rows, columns);
  // Every column bounds the rows served: a short (damaged) column is never read past its end.
  if (data.empty()) end = 0;
  for (const Store::Column& column : data) end = std::min(end, column->size());
  begin = std::min(begin, end);
  const std::size_t got = end - begin;

  std::string body;
  if (csv) {
    body.reserve(got * columns.size() * 12 + 256);
    for (std::size_t i = 0; i < columns.size(); ++i) {
      body += (i ? "," : "") + run.series_names[columns[i]];
    }
    body += '\n';
    for (std::size_t r = begin; r < end; ++r) {
      for (std::size_t i = 0; i < data.size(); ++i) {
        if (i) body += ',';
        const double v = (*data[i])[r];
        if (std::isfinite(v)) {
          AppendJsonNumber(body, v);
        } else {
          body += std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf";
        }
      }
      body += '\n';
    }
    ex.res.set_header("Content-Disposition",
                      "attachment; filename=\"run-" + std::to_string(run.id) + ".csv\"");
    return WriteValidated(ex, std::move(body), "text/csv; charset=utf-8");
  }

  std::vector<const std::vector<double>*> channel_data;
  for (std::size_t i = 1; i < data.size(); ++i) channel_data.push_back(data[i].get());
  const std::vector<std::size_t> keep = DecimateMinMax(channel_data, begin, end, max_points);
  const std::vector<double>& t = *data[0];
  body.reserve(keep.size() * columns.size() * 22 + 512);
  body += "{\"run\":" + std::to_string(run.id) + ",\"rate\":";
  AppendJsonNumber(body, rate);
  body += ",\"t0\":";
  AppendJsonNumber(body, got ? t[begin] : 0.0);
  body += ",\"t1\":";
  AppendJsonNumber(body, got ? t[end - 1] : 0.0);
  body += ",\"window_rows\":" + std::to_string(got) + ",\"rows\":" + std::to_string(keep.size());
  body += std::string(",\"decimated\":") + (keep.size() < got ? "true" : "false");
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
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (i) body += ',';
    body += '[';
    for (std::size_t k = 0; k < keep.size(); ++k) {
      if (k) body += ',';
      AppendJsonNumber(body, (*data[i])[keep[k]]);
    }
    body += ']';
  }
  body += "]}";
  WriteValidated(ex, std::move(body), kJson);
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

void HttpServer::Impl::Compare(Exchange& ex) {
  const std::optional<std::string> ids_param = ex.Param("runs");
  if (!ids_param || ids_param->empty()) {
    throw BadParameter("runs", "list the run ids to compare, e.g. runs=1,2");
  }
  std::vector<std::int64_t> ids;
  for (std::string_view s : Split(*ids_param, ',')) {
    const std::optional<std::int64_t> id = ParseInteger(Trim(s));
    if (!id || *id < 1) throw BadParameter("runs", "'" + std::string(s) + "' is not a run id");
    ids.push_back(*id);
  }
  if (ids.size() > kMaxCompare) {
    throw BadParameter("runs", "compare at most " + std::to_string(kMaxCompare) + " runs");
  }
  bool all = false;
  if (const std::optional<std::string> a = ex.Param("all")) {
    if (*a == "true" || *a == "1") {
      all = true;
    } else if (*a != "false" && *a != "0") {
      throw BadParameter("all", "must be true or false");
    }
  }
  json summaries = json::array();
  std::vector<std::vector<std::pair<std::string, json>>> parameters;
  std::vector<std::string> missing;
  for (std::int64_t id : ids) {
    const std::optional<RunRecord> run = store.GetRun(id);
    const std::optional<JobRecord> job = run ? store.GetJob(run->job_id) : std::nullopt;
    if (!job) {
      missing.push_back(std::to_string(id));
      continue;
    }
    summaries.push_back(Summary(*run));
    parameters.push_back(RunParameters(json::parse(job->scenario_json), run->controller_index));
  }
  if (!missing.empty()) {
    std::string list;
    for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
    throw Problem(ProblemKind::kNotFound, "no run(s) " + list);
  }
  WriteJson(ex, 200,
            {{"runs", std::move(summaries)}, {"parameters", CompareParameters(parameters, all)}});
}

void HttpServer::Impl::OpenApi(Exchange& ex) {
  ex.res.status = 200;
  ex.res.set_header("Cache-Control", "no-cache");
  ex.res.set_content(OpenApiDocument(), kJson);
}

// ---------------------------------------------------------------------------------------------

HttpServer::HttpServer(RunService& service, Store& store, HttpOptions options)
    : impl_(std::make_unique<Impl>(service, store, std::move(options))) {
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

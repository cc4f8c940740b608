// Before any handler: the Host check (DNS rebinding), the bearer token, the body limits, the
// route match (404, 405 with Allow) and the content type of bodies; Range headers are ignored.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/http/query.h"
#include "server/http/route_context.h"
#include "server/http/text.h"

namespace nonholo {
namespace {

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

/// Forgets a Range header. The API serves whole documents only, and Debian's cpp-httplib (0.11)
/// would answer a range with status 200 and a cut JSON body, or 416 with an empty one.
void DropRange(httplib::Request& req) {
  req.headers.erase("Range");
  req.ranges.clear();
}

bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  }
  return diff == 0;
}

/// The credentials of an Authorization header of the Bearer scheme, whose name is
/// case-insensitive (RFC 9110 11.1); empty for another scheme.
std::string_view BearerToken(std::string_view header) {
  header = Trim(header);
  const std::size_t space = header.find(' ');
  if (space == std::string_view::npos || Lower(header.substr(0, space)) != "bearer") return {};
  return Trim(header.substr(space + 1));
}

/// The host part of a Host header ("[::1]:8080" -> "::1", "localhost:80" -> "localhost").
std::string HostPart(const std::string& header) {
  if (header.starts_with("[")) {
    const std::size_t close = header.find(']');
    return close == std::string::npos ? header : header.substr(1, close - 1);
  }
  return header.substr(0, header.find(':'));
}

/// Matches a path against a template whose segments may be "{name}" (letters, digits, '-',
/// '_') or any other "{...}" ("{id}", "{k}": decimal, up to 18 digits). Fills the captures.
bool MatchTemplate(std::string_view pattern, std::string_view path,
                   std::vector<std::string>& captures) {
  const std::vector<std::string_view> want = Split(pattern, '/');
  const std::vector<std::string_view> have = Split(path, '/');
  if (want.size() != have.size()) return false;
  captures.clear();
  for (std::size_t i = 0; i < want.size(); ++i) {
    const std::string_view w = want[i], h = have[i];
    if (w.starts_with('{') && w.ends_with('}') && w != "{name}") {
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

int HttpServer::Impl::ExpectContinue(const httplib::Request& req, httplib::Response& res) const {
  if (req.has_header("Transfer-Encoding") || ContentLength(req).value_or(0) > options.max_body) {
    WriteProblem(res, Problem(ProblemKind::kPayloadTooLarge, "request bodies are limited to " +
                                                                 std::to_string(options.max_body) +
                                                                 " bytes with a Content-Length"));
    return 413;
  }
  return 100;
}

/// Whether `req` is one of the API's questions asked with a body (a route marked `query`).
bool HttpServer::Impl::IsQuery(const httplib::Request& req) {
  std::vector<std::string> captures;
  for (const Route& route : Table()) {
    if (route.query && route.method == req.method &&
        MatchTemplate(route.path, req.path, captures)) {
      return true;
    }
  }
  return false;
}

httplib::Server::HandlerResponse HttpServer::Impl::PreRoute(const httplib::Request& req,
                                                            httplib::Response& res) {
  using R = httplib::Server::HandlerResponse;
  // The library hands the pre-routing handler a const view of a request it owns as a mutable
  // object, so changing a header here is well defined.
  DropBrotli(const_cast<httplib::Request&>(req));
  DropRange(const_cast<httplib::Request&>(req));
  Exchange ex{req, res, {}};
  try {
    if (loopback) {
      if (!req.has_header("Host") || !IsLoopbackHost(HostPart(req.get_header_value("Host")))) {
        throw Problem(ProblemKind::kForbiddenHost,
                      "this server answers only requests addressed to a loopback host name");
      }
    }
    if (!options.token.empty() && IsMutating(req.method) && !IsQuery(req)) {
      const std::string auth = req.get_header_value("Authorization");
      if (!ConstantTimeEquals(BearerToken(auth), options.token)) {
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
      if (route.body != nullptr) {
        const std::string type = Lower(Trim(Split(req.get_header_value("Content-Type"), ';')[0]));
        if (type != kJson) {
          throw Problem(ProblemKind::kUnsupportedMediaType,
                        std::string("send ") + route.body + " as Content-Type: application/json");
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

}  // namespace nonholo

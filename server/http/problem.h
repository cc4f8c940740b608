#pragma once
/// @file problem.h
/// RFC 9457 problem details: the one shape of every error the API answers with. Each kind of
/// problem has a stable `type` URI (urn:nonholo:problem:<slug>), an HTTP status and a title.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace nonholo {

/// The kinds of problem the API reports. Each has one status, slug and title (see Describe).
enum class ProblemKind {
  kBadRequest,            ///< 400 the HTTP request itself is malformed
  kMalformedJson,         ///< 400 the body is not JSON, or is nested too deeply
  kInvalidParameter,      ///< 400 a query parameter is missing, malformed or out of range
  kUnauthorized,          ///< 401 a mutating request without the right bearer token
  kForbiddenHost,         ///< 403 the Host header is not a loopback name (DNS rebinding)
  kNotFound,              ///< 404 unknown route or resource
  kMethodNotAllowed,      ///< 405 the route exists, the method does not
  kConflict,              ///< 409 the run has already finished
  kStudyFinished,         ///< 409 the study has already ended
  kStudyNotResumable,     ///< 409 the study is queued, running or succeeded: nothing to resume
  kStudyUnreadable,       ///< 409 the stored study's document cannot be read
  kNotFinished,           ///< 409 the run has not ended yet (its series is not stored)
  kLengthRequired,        ///< 411 a body without Content-Length
  kPayloadTooLarge,       ///< 413 body over the limit, or a chunked body
  kUriTooLong,            ///< 414 request target over the limit
  kUnsupportedMediaType,  ///< 415 not application/json, or a content coding
  kInvalidScenario,       ///< 422 the scenario does not validate
  kInvalidStudy,          ///< 422 the study document does not validate
  kInvalidPlant,          ///< 422 the plant description does not read, parse or compile
  kLimitExceeded,         ///< 422 the scenario asks for more work than the configured limits
  kIdempotencyConflict,   ///< 422 an Idempotency-Key reused with another body
  kQueueFull,             ///< 429 too many queued runs
  kInternal,              ///< 500 a handler failed; nothing about it is disclosed
  kUnavailable,           ///< 503 the service is shutting down
};

/// The fixed parts of a problem kind.
struct ProblemInfo {
  int status;
  const char* slug;   ///< the last part of the type URI, e.g. "invalid-scenario"
  const char* title;  ///< short, human-readable, the same for every occurrence
};

/// Status, slug and title of a kind.
const ProblemInfo& Describe(ProblemKind kind);

/// The stable type URI of a kind: "urn:nonholo:problem:<slug>".
std::string ProblemType(ProblemKind kind);

/// Every kind, for the API description and for tests.
std::vector<ProblemKind> AllProblemKinds();

/// One offending field: a JSON pointer into the body, or a query parameter name.
struct FieldError {
  std::string pointer;    ///< e.g. "/plant/m"; empty for a query parameter
  std::string parameter;  ///< e.g. "t0"; empty for a body field
  std::string message;
  /// A study: the expanded sample that is invalid, and the field of its scenario at fault.
  std::optional<std::uint64_t> sample = std::nullopt;
  std::string field = {};
  /// An expression that does not parse: the 1-based column of the offending character.
  std::optional<int> column = std::nullopt;
};

/// A problem to answer with; thrown by handlers and turned into a response by the router.
class Problem : public std::runtime_error {
 public:
  /// A problem of `kind` with a `detail` that explains this occurrence.
  Problem(ProblemKind kind, std::string detail, std::vector<FieldError> errors = {});

  ProblemKind kind() const { return kind_; }
  int status() const { return Describe(kind_).status; }
  const std::string& detail() const { return detail_; }
  const std::vector<FieldError>& errors() const { return errors_; }
  /// Extra response headers (Allow, Retry-After, WWW-Authenticate).
  const std::vector<std::pair<std::string, std::string>>& headers() const { return headers_; }
  /// Adds a response header; returns *this for chaining.
  Problem& WithHeader(std::string name, std::string value);

  /// The application/problem+json body: type, title, status, detail and, when there are field
  /// errors, "errors": [{"pointer" | "parameter", "message"}], with "sample" and "field" when
  /// an error is about one sample of a study, "column" when it is at a column of an expression.
  nlohmann::json ToJson() const;

 private:
  ProblemKind kind_;
  std::string detail_;
  std::vector<FieldError> errors_;
  std::vector<std::pair<std::string, std::string>> headers_;
};

/// A problem for an HTTP status that the HTTP library produced itself (400, 404, 413, 414, ...).
ProblemKind KindForStatus(int status);

}  // namespace nonholo

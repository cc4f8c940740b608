#include "server/http/problem.h"

#include <array>

namespace nonholo {
namespace {

struct Entry {
  ProblemKind kind;
  ProblemInfo info;
};

constexpr std::array<Entry, 24> kProblems = {{
    {ProblemKind::kBadRequest, {400, "bad-request", "Bad request"}},
    {ProblemKind::kMalformedJson, {400, "malformed-json", "Malformed JSON body"}},
    {ProblemKind::kInvalidParameter, {400, "invalid-parameter", "Invalid query parameter"}},
    {ProblemKind::kUnauthorized, {401, "unauthorized", "Missing or wrong bearer token"}},
    {ProblemKind::kForbiddenHost, {403, "forbidden-host", "Host not allowed"}},
    {ProblemKind::kNotFound, {404, "not-found", "Not found"}},
    {ProblemKind::kMethodNotAllowed, {405, "method-not-allowed", "Method not allowed"}},
    {ProblemKind::kConflict, {409, "run-finished", "Run already finished"}},
    {ProblemKind::kStudyFinished, {409, "study-finished", "Study already ended"}},
    {ProblemKind::kStudyNotResumable, {409, "study-not-resumable", "Study has nothing to resume"}},
    {ProblemKind::kStudyUnreadable, {409, "study-unreadable", "Stored study cannot be read"}},
    {ProblemKind::kNotFinished, {409, "run-not-finished", "Run has not ended"}},
    {ProblemKind::kLengthRequired, {411, "length-required", "Content-Length required"}},
    {ProblemKind::kPayloadTooLarge, {413, "payload-too-large", "Request body too large"}},
    {ProblemKind::kUriTooLong, {414, "uri-too-long", "Request target too long"}},
    {ProblemKind::kUnsupportedMediaType, {415, "unsupported-media-type", "Unsupported media type"}},
    {ProblemKind::kInvalidScenario, {422, "invalid-scenario", "Invalid scenario"}},
    {ProblemKind::kInvalidStudy, {422, "invalid-study", "Invalid study"}},
    {ProblemKind::kInvalidPlant, {422, "invalid-plant", "Invalid plant description"}},
    {ProblemKind::kLimitExceeded, {422, "limit-exceeded", "Scenario exceeds a service limit"}},
    {ProblemKind::kIdempotencyConflict,
     {422, "idempotency-key-reused", "Idempotency-Key reused with a different body"}},
    {ProblemKind::kQueueFull, {429, "queue-full", "Too many queued runs"}},
    {ProblemKind::kInternal, {500, "internal-error", "Internal server error"}},
    {ProblemKind::kUnavailable, {503, "unavailable", "Service unavailable"}},
}};

}  // namespace

const ProblemInfo& Describe(ProblemKind kind) {
  for (const Entry& e : kProblems) {
    if (e.kind == kind) return e.info;
  }
  return Describe(ProblemKind::kInternal);
}

std::string ProblemType(ProblemKind kind) {
  return std::string("urn:nonholo:problem:") + Describe(kind).slug;
}

std::vector<ProblemKind> AllProblemKinds() {
  std::vector<ProblemKind> kinds;
  for (const Entry& e : kProblems) kinds.push_back(e.kind);
  return kinds;
}

Problem::Problem(ProblemKind kind, std::string detail, std::vector<FieldError> errors)
    : std::runtime_error(detail),
      kind_(kind),
      detail_(std::move(detail)),
      errors_(std::move(errors)) {}

Problem& Problem::WithHeader(std::string name, std::string value) {
  headers_.emplace_back(std::move(name), std::move(value));
  return *this;
}

nlohmann::json Problem::ToJson() const {
  const ProblemInfo& info = Describe(kind_);
  nlohmann::json body = {{"type", ProblemType(kind_)},
                         {"title", info.title},
                         {"status", info.status},
                         {"detail", detail_}};
  if (!errors_.empty()) {
    nlohmann::json list = nlohmann::json::array();
    for (const FieldError& e : errors_) {
      nlohmann::json item;
      if (e.parameter.empty()) {
        item["pointer"] = e.pointer;
      } else {
        item["parameter"] = e.parameter;
      }
      item["message"] = e.message;
      if (e.sample) item["sample"] = *e.sample;
      if (!e.field.empty()) item["field"] = e.field;
      if (e.column) item["column"] = *e.column;
      list.push_back(std::move(item));
    }
    body["errors"] = std::move(list);
  }
  return body;
}

ProblemKind KindForStatus(int status) {
  for (const Entry& e : kProblems) {
    if (e.info.status == status) return e.kind;  // the generic kind comes first per status
  }
  return status >= 500 ? ProblemKind::kInternal : ProblemKind::kBadRequest;
}

}  // namespace nonholo

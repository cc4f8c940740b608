// Query parameter values as the handlers read them: comma-separated lists (Split, Trim),
// integers (limit, max_points, run ids), finite numbers (t0, t1), flags (wait, all), and the
// invalid-parameter problem that echoes what the client sent. Properties: Split keeps every
// byte; Trim leaves no outer blank; parsed integers and numbers print back to themselves (and
// numbers are finite); a flag is true or 1, false or 0, or an invalid-parameter problem; the
// problem echoing the value serializes.
#include <charconv>
#include <cmath>
#include <optional>
#include <string>

#include "server/http/query.h"
#include "server/http/text.h"
#include "tests/fuzz/fuzz_check.h"

namespace nonholo::fuzz {
namespace {

/// The problem body as the server writes it (invalid UTF-8 replaced, never thrown).
void Serialize(const Problem& p) {
  const std::string text =
      p.ToJson().dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  Require(!text.empty(), "a problem serializes");
}

void CheckValue(std::string_view value) {
  const std::string_view trimmed = Trim(value);
  Require(trimmed.empty() || (trimmed.front() != ' ' && trimmed.front() != '\t' &&
                              trimmed.back() != ' ' && trimmed.back() != '\t'),
          "Trim leaves no outer blank");
  if (const std::optional<std::int64_t> n = ParseInteger(trimmed)) {
    Require(ParseInteger(std::to_string(*n)) == n, "an integer prints back to itself");
  }
  if (const std::optional<double> x = ParseFinite(trimmed)) {
    Require(std::isfinite(*x), "a parsed number is finite");
    char buffer[32];
    const auto r = std::to_chars(buffer, buffer + sizeof buffer, *x);
    Require(ParseFinite(std::string_view(buffer, r.ptr)) == x, "a number prints back to itself");
  }
  try {
    const bool flag = ParseFlag("wait", std::string(value));
    Require(flag == (value == "true" || value == "1"), "true and 1 are the true flags");
  } catch (const Problem& p) {
    Require(p.kind() == ProblemKind::kInvalidParameter, "a bad flag is an invalid parameter");
  }
}

}  // namespace
}  // namespace nonholo::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace nonholo;
  using fuzz::Require;
  const std::string_view text = fuzz::Text(data, size);
  const std::vector<std::string_view> parts = Split(text, ',');
  std::string joined;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    joined += (i ? "," : "") + std::string(parts[i]);
    fuzz::CheckValue(parts[i]);
  }
  Require(joined == text, "the parts of Split joined by the separator give the text back");
  fuzz::Serialize(BadParameter(std::string(text), "unknown value '" + std::string(text) + "'"));
  Require(Lower(text).size() == text.size(), "Lower keeps the length");
  return 0;
}

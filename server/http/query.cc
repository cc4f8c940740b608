#include "server/http/query.h"

#include <charconv>
#include <cmath>
#include <vector>

namespace nonholo {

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

bool ParseFlag(const std::string& name, const std::optional<std::string>& value) {
  if (!value) return false;
  if (*value == "true" || *value == "1") return true;
  if (*value != "false" && *value != "0") throw BadParameter(name, "must be true or false");
  return false;
}

}  // namespace nonholo

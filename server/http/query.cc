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

std::size_t ParseLimit(const std::string& name, const std::optional<std::string>& value,
                       std::size_t fallback, std::size_t max) {
  if (!value) return fallback;
  const std::optional<std::int64_t> n = ParseInteger(*value);
  if (!n || *n < 1 || *n > static_cast<std::int64_t>(max)) {
    throw BadParameter(name, "must be an integer from 1 to " + std::to_string(max));
  }
  return static_cast<std::size_t>(*n);
}

bool ParseFlag(const std::string& name, const std::optional<std::string>& value) {
  if (!value) return false;
  if (*value == "true" || *value == "1") return true;
  if (*value != "false" && *value != "0") throw BadParameter(name, "must be true or false");
  return false;
}

}  // namespace nonholo

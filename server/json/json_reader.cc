#include "server/json/json_reader.h"

#include <algorithm>
#include <cmath>

namespace nonholo {

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

bool ValueReader::ReadText(const nlohmann::json& v, const std::string& pointer, std::string* out,
                           std::size_t max_chars) const {
  if (!Read(v, pointer, out)) return false;
  // The parser accepts only valid UTF-8: every byte but a continuation byte starts a character.
  const auto chars = static_cast<std::size_t>(std::count_if(out->begin(), out->end(), [](char c) {
    return (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  }));
  if (chars <= max_chars) return true;
  Fail(pointer, "must be at most " + std::to_string(max_chars) + " characters (got " +
                    std::to_string(chars) + ")");
  return false;
}

bool ValueReader::ReadInteger(const nlohmann::json& v, const std::string& pointer, std::int64_t min,
                              std::int64_t max, std::int64_t* out) const {
  const std::string range =
      "a whole number from " + std::to_string(min) + " to " + std::to_string(max);
  if (!v.is_number()) return WrongType(v, pointer, range);
  const double x = v.get<double>();
  bool ok = false;
  std::int64_t n = 0;
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    ok = u <= static_cast<std::uint64_t>(max);
    n = static_cast<std::int64_t>(u);
  } else if (v.is_number_integer()) {
    n = v.get<std::int64_t>();
    ok = true;
  } else if (std::isfinite(x) && x == std::floor(x) && std::abs(x) < 9.2e18) {
    n = static_cast<std::int64_t>(x);
    ok = true;
  }
  if (!ok || n < min || n > max) {
    Fail(pointer, "must be " + range + " (got " + v.dump() + ")");
    return false;
  }
  *out = n;
  return true;
}

}  // namespace nonholo

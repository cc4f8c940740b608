#include "engine/format.h"

#include <charconv>
#include <cmath>

namespace nonholo {

std::string FormatNumber(double v) {
  char buf[32];
  constexpr double kExactIntegers = 9007199254740992.0;  // 2^53
  const bool integer = std::abs(v) < kExactIntegers && v == std::trunc(v);
  const auto res = std::to_chars(buf, buf + sizeof buf, v,
                                 integer ? std::chars_format::fixed : std::chars_format::general);
  return std::string(buf, res.ptr);
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string EscapeToken(std::string_view key) {
  std::string out;
  for (char ch : key) {
    if (ch == '~') {
      out += "~0";
    } else if (ch == '/') {
      out += "~1";
    } else {
      out += ch;
    }
  }
  return out;
}

}  // namespace nonholo

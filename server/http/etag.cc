#include "server/http/etag.h"

#include <cstdint>
#include <cstdio>

#include "server/http/text.h"

namespace nonholo {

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

bool NoneMatch(const std::string& header, const std::string& etag) {
  for (std::string_view tag : Split(header, ',')) {
    tag = Trim(tag);
    if (tag == "*") return true;
    if (tag.starts_with("W/")) tag.remove_prefix(2);
    if (tag == etag) return true;
  }
  return false;
}

}  // namespace nonholo

#include "server/http/list_query.h"

#include "server/http/cursor.h"

namespace nonholo {

std::size_t ParseListLimit(const std::optional<std::string>& value) {
  return ParseLimit("limit", value, kDefaultListLimit, kMaxListLimit);
}

std::optional<std::int64_t> ParseListCursor(const std::optional<std::string>& value) {
  if (!value || value->empty()) return std::nullopt;
  const std::optional<std::int64_t> id = DecodeCursor(*value);
  if (!id) throw BadParameter("cursor", "is not a cursor this server issued");
  return id;
}

std::string ParseNameFilter(const std::optional<std::string>& value) {
  if (!value) return {};
  if (value->size() > kMaxNameFilter) {
    throw BadParameter("q", "is longer than " + std::to_string(kMaxNameFilter) + " characters");
  }
  return *value;
}

}  // namespace nonholo

#pragma once
/// @file list_query.h
/// The query parameters shared by the listings (GET /api/runs, GET /api/studies): limit, cursor,
/// status and q, each checked with the same messages.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/http/query.h"
#include "server/http/text.h"

namespace nonholo {

inline constexpr std::size_t kDefaultListLimit = 50;  ///< rows of a page without `limit`
inline constexpr std::size_t kMaxListLimit = 200;     ///< largest `limit`
inline constexpr std::size_t kMaxNameFilter = 200;    ///< longest `q`

/// `limit`: kDefaultListLimit when absent, else 1 to kMaxListLimit.
std::size_t ParseListLimit(const std::optional<std::string>& value);

/// `cursor`: the row id it names (rows before it come next), or none when absent or empty;
/// BadParameter for a cursor this server did not issue.
std::optional<std::int64_t> ParseListCursor(const std::optional<std::string>& value);

/// `q`: part of a name (empty: every name); BadParameter when longer than kMaxNameFilter.
std::string ParseNameFilter(const std::optional<std::string>& value);

/// `status`: a comma-separated list of states read by `parse` (each once, in the order given);
/// BadParameter naming `allowed` (e.g. "queued, running or failed") for an unknown one.
template <class State, class Parse>
std::vector<State> ParseStates(const std::optional<std::string>& value, Parse parse,
                               std::string_view allowed) {
  std::vector<State> states;
  if (!value || value->empty()) return states;
  for (std::string_view s : Split(*value, ',')) {
    const std::optional<State> state = parse(std::string(Trim(s)));
    if (!state) {
      throw BadParameter("status",
                         "unknown status '" + std::string(s) + "'; use " + std::string(allowed));
    }
    // Once each: every distinct list would otherwise be its own cached SQL statement.
    if (std::find(states.begin(), states.end(), *state) == states.end()) states.push_back(*state);
  }
  return states;
}

}  // namespace nonholo

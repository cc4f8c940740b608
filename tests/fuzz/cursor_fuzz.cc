// Pagination cursors as GET /api/runs?cursor= reads them: DecodeCursor takes any text and
// returns an id only for what EncodeCursor could have issued. Properties: a decoded id is >= 1
// and its own cursor decodes to it; the id read from the input's first 8 bytes, when >= 1,
// survives EncodeCursor then DecodeCursor.
#include <algorithm>
#include <cstring>
#include <optional>

#include "server/http/cursor.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace nonholo;
  using fuzz::Require;
  if (const std::optional<std::int64_t> id = DecodeCursor(fuzz::Text(data, size))) {
    Require(*id >= 1, "a cursor names an id >= 1");
    Require(DecodeCursor(EncodeCursor(*id)) == id, "the cursor of a decoded id decodes to it");
  }
  std::int64_t id = 0;
  std::memcpy(&id, data, std::min(size, sizeof id));
  if (id >= 1) Require(DecodeCursor(EncodeCursor(id)) == id, "decode(encode(id)) == id");
  return 0;
}

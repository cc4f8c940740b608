// Stored series chunks (format 1) as the store reads them back from SQLite: DecodeChunk must
// refuse corrupt data with std::runtime_error and nothing else. Properties: a chunk that
// decodes re-encodes (with the best predictor order) to a chunk that decodes to the same bit
// patterns, NaN payloads included.
#include <bit>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "server/store/series_codec.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace nonholo;
  using fuzz::Require;
  std::vector<double> values;
  try {
    DecodeChunk(kChunkFormat, fuzz::Text(data, size), values);
  } catch (const std::runtime_error&) {
    return 0;
  }
  Require(values.size() < size, "every value takes at least one byte after the header");
  const std::string encoded = EncodeChunk(values);
  std::vector<double> again;
  DecodeChunk(kChunkFormat, encoded, again);
  Require(SameBits(values, again), "decode(encode(values)) == values, bit for bit");
  Require(encoded.size() <= size, "the best predictor order never needs more bytes");
  return 0;
}

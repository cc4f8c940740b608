// Random permutations and scrambled Sobol points for the study designs.
#include "engine/studies/random.h"

#include <algorithm>
#include <bit>
#include <numeric>
#include <stdexcept>
#include <string>

namespace nonholo {

std::vector<std::uint32_t> RandomRanks(std::size_t n, RandomEngine& engine) {
  std::vector<std::uint64_t> keys(n);
  for (auto& key : keys) key = engine();
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return keys[a] != keys[b] ? keys[a] < keys[b] : a < b;
  });
  std::vector<std::uint32_t> ranks(n);
  for (std::size_t r = 0; r < n; ++r) ranks[order[r]] = static_cast<std::uint32_t>(r);
  return ranks;
}

SobolPoints::SobolPoints(std::size_t dimension) : generator_(dimension) {}

SobolPoints::SobolPoints(std::size_t dimension, RandomEngine& engine) : generator_(dimension) {
  rows_.resize(64 * dimension);
  shift_.resize(dimension);
  for (std::size_t d = 0; d < dimension; ++d) {
    // Row i gives output digit i (bit 63 - i): the unit diagonal and random entries for the
    // more significant input digits (bits 63 .. 64 - i).
    for (unsigned i = 0; i < 64; ++i) {
      const std::uint64_t above = i == 0 ? 0 : ~std::uint64_t{0} << (64 - i);
      rows_[64 * d + i] = (engine() & above) | (std::uint64_t{1} << (63 - i));
    }
    shift_[d] = engine();
  }
}

void SobolPoints::Point(std::uint64_t j, std::span<std::uint64_t> out) const {
  if (out.size() != dimension()) {
    throw std::invalid_argument("SobolPoints::Point: " + std::to_string(out.size()) +
                                " coordinates asked of a " + std::to_string(dimension()) +
                                "-dimensional sequence");
  }
  boost::random::sobol generator = generator_;
  generator.seed(j);
  for (std::size_t d = 0; d < out.size(); ++d) {
    const std::uint64_t x = generator();
    if (rows_.empty()) {
      out[d] = x;
      continue;
    }
    std::uint64_t y = 0;
    for (unsigned i = 0; i < 64; ++i) {
      y |= static_cast<std::uint64_t>(std::popcount(rows_[64 * d + i] & x) & 1) << (63 - i);
    }
    out[d] = y ^ shift_[d];
  }
}

}  // namespace nonholo

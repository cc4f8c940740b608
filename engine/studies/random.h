#pragma once
/// @file random.h
/// Reproducible randomness for studies (SPEC section 8, "Reproducibility"): per-sample stream
/// seeds, the fixed-algorithm engine, uniform numbers from its raw output, random permutations
/// and (scrambled) Sobol points. Every algorithm here is fixed in the code or in Boost, never
/// left to the standard library, so the same inputs give the same numbers on every platform.

#include <boost/random/mersenne_twister.hpp>
#include <boost/random/sobol.hpp>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace nonholo {

/// SplitMix64's output function (Steele, Lea, Flood 2014), a bijection of the 64-bit integers:
///   z = x + 0x9E3779B97F4A7C15,  z = (z ^ (z >> 30)) 0xBF58476D1CE4E5B9,
///   z = (z ^ (z >> 27)) 0x94D049BB133111EB,  result z ^ (z >> 31)   (all mod 2^64).
constexpr std::uint64_t SplitMix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Seed of stream `index` of a study seeded with `seed`: SplitMix64(SplitMix64(seed) + index)
/// (mod 2^64). For one seed, distinct indices give distinct seeds (SplitMix64 is a bijection);
/// unlike seed XOR index, (seed, index) and (index, seed) do not collide.
constexpr std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t index) {
  return SplitMix64(SplitMix64(seed) + index);
}

/// Stream index of a design's own randomness (Latin hypercube strata, Sobol scramble): 2^64 - 1,
/// never a sample index, so that stream never equals a sample's stream.
inline constexpr std::uint64_t kDesignStream = ~std::uint64_t{0};

/// The 64-bit engine of every study stream (MT19937-64, specified to the bit).
using RandomEngine = boost::random::mt19937_64;

/// A uniform number in (0, 1) from 64 random bits: u = (floor(x / 2^11) + 1/2) 2^-53, the centre
/// of one of 2^53 equal cells (never 0 or 1, so inverse CDFs stay finite).
constexpr double ToUnitInterval(std::uint64_t x) {
  return (static_cast<double>(x >> 11) + 0.5) * 0x1p-53;
}

/// A uniformly random permutation of 0..n-1 as ranks: n keys are drawn from `engine` (one raw
/// output each, in order) and entry i is the rank of key i (ties, which are all but impossible,
/// ranked by i).
std::vector<std::uint32_t> RandomRanks(std::size_t n, RandomEngine& engine);

/// Points of Boost's Sobol sequence (boost::random::sobol: Joe and Kuo's direction numbers, up to
/// 3667 dimensions; its point j is the (j + 1)-th Sobol point, the origin is skipped), each
/// coordinate a 64-bit binary fraction x / 2^64, optionally scrambled by a random linear matrix
/// scramble with a digital shift (Matousek 1998; SciPy scrambles its Sobol points the same way):
///   y = M x + d  over GF(2),  M lower triangular (digits most significant first) with a unit
/// diagonal and random entries below it, d a random 64-bit shift, one (M, d) per dimension.
/// The scramble keeps the points a (t, m, s)-net and makes each coordinate uniform on [0, 1).
class SobolPoints {
 public:
  /// Unscrambled: Boost's sequence as it is.
  explicit SobolPoints(std::size_t dimension);
  /// Scrambled with (M, d) drawn from `engine`: per dimension 64 raw outputs for the rows of M,
  /// then one for d.
  SobolPoints(std::size_t dimension, RandomEngine& engine);

  std::size_t dimension() const { return generator_.dimension(); }
  /// Writes the coordinates of point j to `out` (of size dimension(); std::invalid_argument
  /// otherwise); any j, in any order.
  void Point(std::uint64_t j, std::span<std::uint64_t> out) const;

 private:
  boost::random::sobol generator_;    ///< copied per point: seeking mutates it
  std::vector<std::uint64_t> rows_;   ///< rows of M, 64 per dimension (empty: unscrambled)
  std::vector<std::uint64_t> shift_;  ///< d per dimension
};

}  // namespace nonholo

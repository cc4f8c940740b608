// Chunk encoding of stored series and min/max decimation.
#include "server/store/series_codec.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <random>

namespace nonholo {
namespace {

std::vector<double> RoundTrip(const std::vector<double>& values) {
  std::vector<double> out;
  DecodeChunk(kChunkFormat, EncodeChunk(values), out);
  return out;
}

void ExpectBitIdentical(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a[i]), std::bit_cast<std::uint64_t>(b[i])) << i;
  }
}

TEST(SeriesCodec, RoundTripsEveryKindOfDouble) {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> special = {0.0,
                                       -0.0,
                                       1.0,
                                       -1.0,
                                       inf,
                                       -inf,
                                       std::numeric_limits<double>::quiet_NaN(),
                                       std::numeric_limits<double>::denorm_min(),
                                       std::numeric_limits<double>::max(),
                                       std::numeric_limits<double>::lowest(),
                                       1e-300,
                                       -3.5};
  ExpectBitIdentical(RoundTrip(special), special);
  std::mt19937_64 rng(7);
  std::vector<double> noise(kChunkRows);
  for (double& v : noise) v = std::bit_cast<double>(rng());
  ExpectBitIdentical(RoundTrip(noise), noise);
  ExpectBitIdentical(RoundTrip({}), {});
}

TEST(SeriesCodec, SmoothSignalsTakeFarFewerBytesThanRawDoubles) {
  std::vector<double> t(kChunkRows), wave(kChunkRows), constant(kChunkRows, 2.0);
  for (std::size_t k = 0; k < kChunkRows; ++k) {
    t[k] = static_cast<double>(k) / 1000.0;
    wave[k] = 2.0 * std::sin(t[k]) + 0.1 * std::exp(-t[k]);
  }
  const std::size_t raw = kChunkRows * sizeof(double);
  EXPECT_LT(EncodeChunk(t).size(), raw / 3);
  EXPECT_LT(EncodeChunk(wave).size(), raw * 3 / 4);
  EXPECT_LT(EncodeChunk(constant).size(), raw / 7);
  ExpectBitIdentical(RoundTrip(wave), wave);
  ExpectBitIdentical(RoundTrip(t), t);
}

TEST(SeriesCodec, RejectsUnknownFormatsAndCorruptData) {
  std::vector<double> out;
  EXPECT_THROW(DecodeChunk(kChunkFormat + 1, EncodeChunk(std::vector<double>{1.0}), out),
               std::runtime_error);
  EXPECT_THROW(DecodeChunk(kChunkFormat, "", out), std::runtime_error);
  EXPECT_THROW(DecodeChunk(kChunkFormat, std::string("\x09\x01", 2), out), std::runtime_error);
  EXPECT_THROW(DecodeChunk(kChunkFormat, std::string("\x01\xff\xff", 3), out), std::runtime_error);
}

std::vector<double> Ramp(std::size_t n) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = std::sin(0.001 * static_cast<double>(i));
  return v;
}

TEST(Decimate, KeepsEverythingThatFits) {
  const std::vector<double> a = Ramp(100);
  const auto rows = DecimateMinMax({&a}, 10, 60, 50);
  ASSERT_EQ(rows.size(), 50u);
  EXPECT_EQ(rows.front(), 10u);
  EXPECT_EQ(rows.back(), 59u);
}

TEST(Decimate, KeepsFirstLastAndEverySpikeWithinMaxPoints) {
  std::vector<double> a = Ramp(20001), b = Ramp(20001);
  a[7777] = 1e6;    // a positive spike in one channel
  b[12345] = -1e6;  // a negative spike in another
  b[20000] = 5.0;
  const std::size_t max_points = 2000;
  const auto rows = DecimateMinMax({&a, &b}, 0, a.size(), max_points);
  EXPECT_LE(rows.size(), max_points);
  EXPECT_GT(rows.size(), max_points / 4);  // identical channels share their extremes
  EXPECT_EQ(rows.front(), 0u);
  EXPECT_EQ(rows.back(), 20000u);
  EXPECT_TRUE(std::is_sorted(rows.begin(), rows.end()));
  EXPECT_EQ(std::adjacent_find(rows.begin(), rows.end()), rows.end());  // unique
  EXPECT_TRUE(std::binary_search(rows.begin(), rows.end(), 7777u));
  EXPECT_TRUE(std::binary_search(rows.begin(), rows.end(), 12345u));
  // Every bucket's extremes survive: the decimated min and max equal the full ones.
  double lo = 1e300, hi = -1e300;
  for (std::size_t r : rows) {
    lo = std::min(lo, a[r]);
    hi = std::max(hi, a[r]);
  }
  EXPECT_EQ(hi, 1e6);
  EXPECT_EQ(lo, *std::min_element(a.begin(), a.end()));
}

TEST(Decimate, WindowBoundsAndTinyBudgets) {
  const std::vector<double> a = Ramp(10000);
  const auto rows = DecimateMinMax({&a}, 1000, 3000, 2);
  ASSERT_GE(rows.size(), 2u);
  EXPECT_LE(rows.size(), 4u);  // one bucket: first, last, argmin, argmax
  EXPECT_EQ(rows.front(), 1000u);
  EXPECT_EQ(rows.back(), 2999u);
  EXPECT_TRUE(DecimateMinMax({&a}, 5, 5, 100).empty());
  const auto only_t = DecimateMinMax({}, 0, 10000, 100);
  EXPECT_LE(only_t.size(), 100u);
  EXPECT_EQ(only_t.back(), 9999u);
}

TEST(Decimate, IgnoresNonFiniteSamplesInTheExtremes) {
  std::vector<double> a = Ramp(1000);
  a[500] = std::numeric_limits<double>::quiet_NaN();
  const auto rows = DecimateMinMax({&a}, 0, a.size(), 10);
  EXPECT_LE(rows.size(), 10u);
  EXPECT_EQ(rows.back(), 999u);
}

}  // namespace
}  // namespace nonholo

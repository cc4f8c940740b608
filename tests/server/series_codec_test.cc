// Chunk encoding of stored series and min/max decimation.
#include "server/store/series_codec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <span>
#include <vector>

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

TEST(ChunkEncoder, EncodesEachFullChunkOnceAsTheColumnsGrow) {
  std::vector<std::vector<double>> columns(2);
  ChunkEncoder encoder;
  for (std::size_t k = 0; k < 2 * kChunkRows + 5; ++k) {
    columns[0].push_back(static_cast<double>(k));
    columns[1].push_back(std::sin(0.001 * static_cast<double>(k)));
    if (k % 1000 == 0) encoder.EncodeFull(columns);
  }
  encoder.EncodeFull(columns);
  ASSERT_EQ(encoder.chunks().size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    ASSERT_EQ(encoder.chunks()[c].size(), 2u);  // the partial third chunk is left
    for (std::size_t j = 0; j < 2; ++j) {
      EXPECT_EQ(encoder.chunks()[c][j], EncodeChunk(std::span<const double>(
                                            columns[c].data() + j * kChunkRows, kChunkRows)));
    }
  }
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

/// What a MinMaxDecimator keeps of rows [begin, end) of t (the row index) and `channels`, fed
/// in blocks of `block` rows; checks that the values kept are those of the rows kept.
std::vector<std::size_t> Decimate(const std::vector<std::vector<double>>& channels,
                                  std::size_t begin, std::size_t end, std::size_t max_points,
                                  std::size_t block = 1000) {
  std::vector<std::vector<double>> columns = {std::vector<double>(end)};
  for (std::size_t r = 0; r < end; ++r) columns[0][r] = static_cast<double>(r);
  columns.insert(columns.end(), channels.begin(), channels.end());
  MinMaxDecimator decimator(columns.size(), begin, end, max_points);
  for (std::size_t row = begin; row < end; row += block) {
    const std::size_t n = std::min(block, end - row);
    std::vector<std::span<const double>> spans;
    for (const std::vector<double>& c : columns) spans.emplace_back(c.data() + row, n);
    decimator.Feed(row, spans);
  }
  const std::vector<std::size_t>& rows = decimator.rows();
  EXPECT_EQ(decimator.values().size(), columns.size());
  for (std::size_t i = 0; i < columns.size(); ++i) {
    EXPECT_EQ(decimator.values()[i].size(), rows.size());
    for (std::size_t k = 0; k < rows.size() && k < decimator.values()[i].size(); ++k) {
      const double want = columns[i][rows[k]], got = decimator.values()[i][k];
      EXPECT_TRUE(got == want || (std::isnan(got) && std::isnan(want))) << i << " " << rows[k];
    }
  }
  EXPECT_TRUE(std::is_sorted(rows.begin(), rows.end()));
  EXPECT_EQ(std::adjacent_find(rows.begin(), rows.end()), rows.end());  // unique
  return rows;
}

TEST(Decimate, KeepsEverythingThatFits) {
  const std::vector<double> a = Ramp(100);
  const auto rows = Decimate({a}, 10, 60, 50, 7);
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
  for (std::size_t block : {1, 7, 1000, 4096, 30000}) {
    const auto rows = Decimate({a, b}, 0, a.size(), max_points, block);
    EXPECT_LE(rows.size(), max_points);
    EXPECT_GT(rows.size(), max_points / 4);  // identical channels share their extremes
    EXPECT_EQ(rows.front(), 0u);
    EXPECT_EQ(rows.back(), 20000u);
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
    // The same rows whatever the blocks.
    EXPECT_EQ(rows, Decimate({a, b}, 0, a.size(), max_points, 1));
  }
}

TEST(Decimate, MaxPointsBoundsTheRowsExactly) {
  // Every channel peaks once per 100 rows at its own phase: 2 B C distinct extremes.
  std::vector<std::vector<double>> channels(24, std::vector<double>(100000));
  for (std::size_t c = 0; c < channels.size(); ++c) {
    for (std::size_t r = 0; r < 100000; ++r) {
      channels[c][r] = std::sin(0.0628 * static_cast<double>(r) + static_cast<double>(c));
    }
  }
  for (std::size_t max_points : {2, 3, 10, 49, 50, 51, 999, 2000}) {
    const auto rows = Decimate(channels, 0, 100000, max_points, 4096);
    EXPECT_LE(rows.size(), max_points) << max_points;
    EXPECT_EQ(rows.front(), 0u);
    EXPECT_EQ(rows.back(), 99999u);
  }
  // Too few points for every channel's extremes: max_points rows spread evenly.
  EXPECT_EQ(Decimate(channels, 0, 100000, 10).size(), 10u);
  EXPECT_EQ(Decimate(channels, 0, 100000, 3), std::vector<std::size_t>({0, 49999, 99999}));
  // One bucket per 2 C + 2 points: 2000 points, 24 channels: 41 buckets, 1970 rows at most.
  EXPECT_GT(Decimate(channels, 0, 100000, 2000).size(), 41u * 24);
}

TEST(Decimate, WindowBoundsAndTinyBudgets) {
  const std::vector<double> a = Ramp(10000);
  EXPECT_EQ(Decimate({a}, 1000, 3000, 2), std::vector<std::size_t>({1000, 2999}));
  const auto one_bucket = Decimate({a}, 1000, 3000, 4);
  EXPECT_LE(one_bucket.size(), 4u);  // first, last, argmin, argmax
  EXPECT_EQ(one_bucket.front(), 1000u);
  EXPECT_EQ(one_bucket.back(), 2999u);
  EXPECT_TRUE(Decimate({a}, 5, 5, 100).empty());
  const auto only_t = Decimate({}, 0, 10000, 100);
  EXPECT_EQ(only_t.size(), 100u);
  EXPECT_EQ(only_t.back(), 9999u);
}

TEST(Decimate, IgnoresNonFiniteSamplesInTheExtremes) {
  std::vector<double> a = Ramp(1000);
  a[600] = std::numeric_limits<double>::quiet_NaN();
  a[601] = std::numeric_limits<double>::infinity();
  std::vector<double> b(1000, std::numeric_limits<double>::quiet_NaN());  // never finite
  // Two buckets, [0, 500) and [500, 1000): b adds each one's first row.
  const auto rows = Decimate({a, b}, 0, a.size(), 10, 3);
  EXPECT_LE(rows.size(), 10u);
  EXPECT_EQ(rows.back(), 999u);
  EXPECT_TRUE(std::binary_search(rows.begin(), rows.end(), 500u));
  EXPECT_FALSE(std::binary_search(rows.begin(), rows.end(), 600u));
  EXPECT_FALSE(std::binary_search(rows.begin(), rows.end(), 601u));
}

}  // namespace
}  // namespace nonholo

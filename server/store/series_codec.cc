#include "server/store/series_codec.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>

namespace nonholo {
namespace {

constexpr int kMaxOrder = 3;

std::uint64_t Bits(double v) { return std::bit_cast<std::uint64_t>(v); }

/// Prediction of value i from the previous `order` bit patterns (wrapping arithmetic).
std::uint64_t Predict(const std::uint64_t* prev, int order) {
  switch (order) {
    case 1:
      return prev[0];
    case 2:
      return 2 * prev[0] - prev[1];
    case 3:
      return 3 * prev[0] - 3 * prev[1] + prev[2];
    default:
      return 0;
  }
}

std::uint64_t ZigZag(std::uint64_t r) {
  return (r << 1) ^ static_cast<std::uint64_t>(static_cast<std::int64_t>(r) >> 63);
}

std::uint64_t UnZigZag(std::uint64_t z) { return (z >> 1) ^ (~(z & 1) + 1); }

std::size_t VarintSize(std::uint64_t v) {
  std::size_t n = 1;
  while (v >= 0x80) {
    v >>= 7;
    ++n;
  }
  return n;
}

/// Calls f(zigzag residual) for every value under predictor `order`.
template <typename F>
void ForEachResidual(std::span<const double> values, int order, F&& f) {
  std::uint64_t prev[kMaxOrder] = {0, 0, 0};
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::uint64_t x = Bits(values[i]);
    const int o = std::min<int>(order, static_cast<int>(i));
    f(ZigZag(x - Predict(prev, o)));
    prev[2] = prev[1];
    prev[1] = prev[0];
    prev[0] = x;
  }
}

}  // namespace

std::string EncodeChunk(std::span<const double> values) {
  int best_order = 0;
  std::size_t best_size = SIZE_MAX;
  for (int order = 0; order <= kMaxOrder; ++order) {
    std::size_t size = 0;
    ForEachResidual(values, order, [&](std::uint64_t z) { size += VarintSize(z); });
    if (size < best_size) {
      best_size = size;
      best_order = order;
    }
  }
  std::string out;
  out.reserve(best_size + 1);
  out.push_back(static_cast<char>(best_order));
  ForEachResidual(values, best_order, [&](std::uint64_t z) {
    while (z >= 0x80) {
      out.push_back(static_cast<char>((z & 0x7f) | 0x80));
      z >>= 7;
    }
    out.push_back(static_cast<char>(z));
  });
  return out;
}

void DecodeChunk(int format, std::string_view blob, std::vector<double>& out) {
  if (format != kChunkFormat) {
    throw std::runtime_error("unknown series chunk format " + std::to_string(format));
  }
  if (blob.empty() || static_cast<unsigned char>(blob[0]) > kMaxOrder) {
    throw std::runtime_error("corrupt series chunk header");
  }
  const int order = blob[0];
  std::uint64_t prev[kMaxOrder] = {0, 0, 0};
  std::size_t pos = 1;
  for (int i = 0; pos < blob.size(); ++i) {
    std::uint64_t z = 0;
    int shift = 0;
    while (true) {
      if (pos >= blob.size() || shift > 63) throw std::runtime_error("corrupt series chunk");
      const auto byte = static_cast<unsigned char>(blob[pos++]);
      z |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
      if ((byte & 0x80) == 0) break;
      shift += 7;
    }
    const std::uint64_t x = UnZigZag(z) + Predict(prev, std::min(order, i));
    out.push_back(std::bit_cast<double>(x));
    prev[2] = prev[1];
    prev[1] = prev[0];
    prev[0] = x;
  }
}

std::vector<std::size_t> DecimateMinMax(const std::vector<const std::vector<double>*>& channels,
                                        std::size_t begin, std::size_t end,
                                        std::size_t max_points) {
  std::vector<std::size_t> rows;
  if (end <= begin) return rows;
  const std::size_t n = end - begin;
  if (n <= max_points) {
    rows.resize(n);
    for (std::size_t i = 0; i < n; ++i) rows[i] = begin + i;
    return rows;
  }
  const std::size_t width = std::max<std::size_t>(1, channels.size());
  const std::size_t buckets = std::max<std::size_t>(1, (max_points - 2) / (2 * width));
  rows.reserve(2 + buckets * 2 * width);
  rows.push_back(begin);
  std::vector<std::size_t> picks;
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t lo = begin + b * n / buckets;
    const std::size_t hi = begin + (b + 1) * n / buckets;
    if (lo >= hi) continue;
    picks.clear();
    if (channels.empty()) picks.push_back(lo);
    for (const std::vector<double>* column : channels) {
      const std::vector<double>& c = *column;
      std::size_t imin = hi, imax = hi;
      for (std::size_t i = lo; i < hi; ++i) {
        if (!std::isfinite(c[i])) continue;
        if (imin == hi || c[i] < c[imin]) imin = i;
        if (imax == hi || c[i] > c[imax]) imax = i;
      }
      if (imin == hi) {
        picks.push_back(lo);
      } else {
        picks.push_back(imin);
        picks.push_back(imax);
      }
    }
    std::sort(picks.begin(), picks.end());
    picks.erase(std::unique(picks.begin(), picks.end()), picks.end());
    rows.insert(rows.end(), picks.begin(), picks.end());
  }
  rows.push_back(end - 1);
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  return rows;
}

}  // namespace nonholo

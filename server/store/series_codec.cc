#include "server/store/series_codec.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <utility>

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

/// Bytes of v as a varint, 7 bits a byte: ceil(bit_width(v) / 7), at least 1.
std::size_t VarintSize(std::uint64_t v) {
  return static_cast<std::size_t>(std::bit_width(v | 1) + 6) / 7;
}

/// Calls f(residual) for every value in turn, where residual(o) is its zigzag residual under
/// predictor order o (a lower order for the first values, which have fewer before them).
template <typename F>
void ForEachValue(std::span<const double> values, F&& f) {
  std::uint64_t prev[kMaxOrder] = {0, 0, 0};
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::uint64_t x = Bits(values[i]);
    const int known = std::min<int>(kMaxOrder, static_cast<int>(i));
    f([&](int order) { return ZigZag(x - Predict(prev, std::min(order, known))); });
    prev[2] = prev[1];
    prev[1] = prev[0];
    prev[0] = x;
  }
}

/// Bytes of the residuals of `values` under each predictor order 0..kMaxOrder, in one pass.
std::array<std::size_t, kMaxOrder + 1> ResidualSizes(std::span<const double> values) {
  std::array<std::size_t, kMaxOrder + 1> size{};
  ForEachValue(values, [&size](const auto& residual) {
    for (int order = 0; order <= kMaxOrder; ++order) size[order] += VarintSize(residual(order));
  });
  return size;
}

}  // namespace

std::string EncodeChunk(std::span<const double> values) {
  const std::array<std::size_t, kMaxOrder + 1> size = ResidualSizes(values);
  const auto best = std::min_element(size.begin(), size.end());  // the lowest order of a tie
  const int best_order = static_cast<int>(best - size.begin());
  const std::size_t best_size = *best;
  std::string out(best_size + 1, '\0');
  char* p = out.data();
  *p++ = static_cast<char>(best_order);
  ForEachValue(values, [&p, best_order](const auto& residual) {
    std::uint64_t z = residual(best_order);
    while (z >= 0x80) {
      *p++ = static_cast<char>((z & 0x7f) | 0x80);
      z >>= 7;
    }
    *p++ = static_cast<char>(z);
  });
  return out;
}

void ChunkEncoder::EncodeFull(const std::vector<std::vector<double>>& columns) {
  chunks_.resize(columns.size());
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const std::vector<double>& data = columns[c];
    for (std::size_t j = chunks_[c].size(); (j + 1) * kChunkRows <= data.size(); ++j) {
      chunks_[c].push_back(
          EncodeChunk(std::span<const double>(data.data() + j * kChunkRows, kChunkRows)));
    }
  }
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

MinMaxDecimator::MinMaxDecimator(std::size_t columns, std::size_t begin, std::size_t end,
                                 std::size_t max_points)
    : columns_(columns),
      begin_(begin),
      end_(std::max(begin, end)),
      max_points_(std::max<std::size_t>(2, max_points)),
      values_(columns) {
  const std::size_t n = end_ - begin_;
  const std::size_t channels = columns_ > 0 ? columns_ - 1 : 0;
  if (n <= max_points_) {
    mode_ = Mode::kAll;
  } else if (channels > 0 && max_points_ >= 2 + 2 * channels) {
    mode_ = Mode::kMinMax;
    buckets_ = (max_points_ - 2) / (2 * channels);
    lowest_.resize(channels);
    highest_.resize(channels);
    OpenBucket();
  } else {
    mode_ = Mode::kEven;
  }
}

void MinMaxDecimator::Keep(std::size_t row, std::span<const std::span<const double>> block,
                           std::size_t block_row, const std::vector<double>* saved) {
  rows_.push_back(row);
  for (std::size_t i = 0; i < columns_; ++i) {
    values_[i].push_back(row >= block_row ? block[i][row - block_row] : (*saved)[i]);
  }
}

void MinMaxDecimator::OpenBucket() {
  const std::size_t n = end_ - begin_;
  const std::size_t first = begin_ + bucket_ * n / buckets_;
  bucket_end_ = begin_ + (bucket_ + 1) * n / buckets_;
  for (std::vector<Candidate>* side : {&lowest_, &highest_}) {
    for (Candidate& c : *side) {
      c.Set(first, 0.0);
      c.finite = false;
    }
  }
}

void MinMaxDecimator::CloseBucket(std::span<const std::span<const double>> block,
                                  std::size_t block_row) {
  std::vector<std::pair<std::size_t, const std::vector<double>*>> picks;
  for (const std::vector<Candidate>* side : {&lowest_, &highest_}) {
    for (const Candidate& c : *side) picks.emplace_back(c.row, &c.saved);
  }
  if (bucket_ + 1 == buckets_) picks.emplace_back(end_ - 1, nullptr);
  std::sort(picks.begin(), picks.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t k = 0; k < picks.size(); ++k) {
    const std::size_t row = picks[k].first;
    if (row == begin_ || (k > 0 && row == picks[k - 1].first)) continue;  // kept already
    Keep(row, block, block_row, picks[k].second);
  }
}

void MinMaxDecimator::Feed(std::size_t row, std::span<const std::span<const double>> block) {
  const std::size_t stop = row + (block.empty() ? 0 : block[0].size());
  switch (mode_) {
    case Mode::kAll:
      for (std::size_t r = row; r < stop; ++r) rows_.push_back(r);
      for (std::size_t i = 0; i < columns_; ++i) {
        values_[i].insert(values_[i].end(), block[i].begin(), block[i].end());
      }
      return;
    case Mode::kEven: {
      const std::size_t n = end_ - begin_;
      for (; next_even_ < max_points_; ++next_even_) {
        const std::size_t target = begin_ + next_even_ * (n - 1) / (max_points_ - 1);
        if (target >= stop) break;
        Keep(target, block, row, nullptr);
      }
      return;
    }
    case Mode::kMinMax:
      break;
  }
  if (row == begin_ && stop > row) Keep(begin_, block, row, nullptr);
  for (std::size_t pos = row; pos < stop;) {
    const std::size_t segment_end = std::min(stop, bucket_end_);
    for (std::size_t c = 0; c < lowest_.size(); ++c) {
      const std::span<const double> channel = block[c + 1];
      Candidate& low = lowest_[c];
      Candidate& high = highest_[c];
      for (std::size_t r = pos; r < segment_end; ++r) {
        const double v = channel[r - row];
        if (!std::isfinite(v)) continue;
        if (!low.finite || v < low.value) low.Set(r, v);
        if (!high.finite || v > high.value) high.Set(r, v);
      }
    }
    pos = segment_end;
    if (pos == bucket_end_) {
      CloseBucket(block, row);
      if (++bucket_ < buckets_) OpenBucket();
    }
  }
  // The open bucket's candidates in this block: keep their rows, the block is about to go.
  if (bucket_ >= buckets_) return;
  for (std::vector<Candidate>* side : {&lowest_, &highest_}) {
    for (Candidate& c : *side) {
      if (c.row < row || c.row >= stop) continue;
      c.saved.resize(columns_);
      for (std::size_t i = 0; i < columns_; ++i) c.saved[i] = block[i][c.row - row];
    }
  }
}

}  // namespace nonholo

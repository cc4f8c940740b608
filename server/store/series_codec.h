#pragma once
/// @file series_codec.h
/// How recorded series are stored and served: lossless chunk encoding of double columns
/// (for the SQLite BLOBs) and min/max decimation of a window of rows (for the charts).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace nonholo {

/// Rows per stored chunk of one column.
inline constexpr std::size_t kChunkRows = 4096;

/// Chunk format 1: one byte with the predictor order p (0..3), then per value the zigzag
/// LEB128 varint of the p-th order difference of the IEEE-754 bit patterns, taken modulo
/// 2^64 (lower orders for the first values). Lossless for every double, NaN payloads included;
/// smooth signals sampled at 1 kHz need about half the bytes of raw doubles.
inline constexpr int kChunkFormat = 1;

/// Encodes a chunk in format kChunkFormat with the predictor order that gives the fewest bytes.
std::string EncodeChunk(std::span<const double> values);

/// The chunks of a set of growing columns (all of one length), encoded as they fill, so that
/// storing a long series at its end only has its last, partial chunks left to encode.
class ChunkEncoder {
 public:
  /// Encodes every chunk of kChunkRows rows of `columns` that is full and not encoded yet.
  void EncodeFull(const std::vector<std::vector<double>>& columns);
  /// chunks()[c][j] = EncodeChunk of rows [j kChunkRows, (j + 1) kChunkRows) of column c.
  const std::vector<std::vector<std::string>>& chunks() const { return chunks_; }

 private:
  std::vector<std::vector<std::string>> chunks_;
};

/// Decodes a chunk of format `format` and appends its values to `out`. Throws
/// std::runtime_error for an unknown format or corrupt data.
void DecodeChunk(int format, std::string_view blob, std::vector<double>& out);

/// Min/max decimation of the rows [begin, end) of a window of columns, fed block by block so
/// that no column needs to be in memory whole. Column 0 is t and takes no part in the choice; the
/// others are the C channels. With n = end - begin rows, the rows kept are, in ascending order:
/// - all n rows when n <= max_points;
/// - else, when max_points >= 2 + 2 C: the first and the last row, and, in each of
///   B = (max_points - 2) / (2 C) equal buckets, the rows where each channel takes its minimum
///   and its maximum (the first such row; non-finite samples take no part; a channel with none
///   in a bucket adds the bucket's first row), so spikes survive: at most 2 + 2 B C rows;
/// - else (too few points for every channel's extremes; also when C = 0): max_points rows spread
///   evenly, row begin + floor(i (n - 1) / (max_points - 1)) for i = 0 .. max_points - 1.
/// So never more than max_points rows. Requires max_points >= 2.
class MinMaxDecimator {
 public:
  MinMaxDecimator(std::size_t columns, std::size_t begin, std::size_t end, std::size_t max_points);

  /// Feeds rows [row, row + n) of every column (block[i][k]: column i at row `row` + k). Blocks
  /// come in ascending order without gaps or overlaps and together cover [begin, end).
  void Feed(std::size_t row, std::span<const std::span<const double>> block);

  /// The kept rows, ascending (complete once every row was fed).
  const std::vector<std::size_t>& rows() const { return rows_; }
  /// The kept rows' values, one vector per column.
  const std::vector<std::vector<double>>& values() const { return values_; }

 private:
  /// The row where a channel is lowest or highest in the open bucket so far.
  struct Candidate {
    std::size_t row = 0;
    double value = 0.0;
    bool finite = false;        ///< whether a finite sample was seen (else row is the first)
    std::vector<double> saved;  ///< every column at `row`, once `row` left the block fed
    void Set(std::size_t r, double v) {
      row = r;
      value = v;
      finite = true;
    }
  };

  void Keep(std::size_t row, std::span<const std::span<const double>> block, std::size_t block_row,
            const std::vector<double>* saved);
  void OpenBucket();
  void CloseBucket(std::span<const std::span<const double>> block, std::size_t block_row);

  enum class Mode { kAll, kMinMax, kEven };
  std::size_t columns_;
  std::size_t begin_;
  std::size_t end_;
  std::size_t max_points_;
  Mode mode_;
  std::size_t buckets_ = 0;
  std::size_t bucket_ = 0;  // the open bucket (kMinMax)
  std::size_t bucket_end_ = 0;
  std::size_t next_even_ = 0;       // index i of the next evenly spread row (kEven)
  std::vector<Candidate> lowest_;   // per channel (kMinMax)
  std::vector<Candidate> highest_;  // per channel (kMinMax)
  std::vector<std::size_t> rows_;
  std::vector<std::vector<double>> values_;
};

}  // namespace nonholo

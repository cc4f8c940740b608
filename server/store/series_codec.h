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

/// Decodes a chunk of format `format` and appends its values to `out`. Throws
/// std::runtime_error for an unknown format or corrupt data.
void DecodeChunk(int format, std::string_view blob, std::vector<double>& out);

/// Min/max decimation of rows [begin, end) of `channels` (each a full column; t excluded) to
/// at most `max_points` rows. Returns the kept row indices, ascending: all rows if they fit;
/// otherwise B = max(1, (max_points - 2) / (2 * channels)) equal buckets, and per bucket the
/// union of each channel's argmin and argmax, plus always the first and last row. Spikes
/// therefore survive. Non-finite samples take no part in the min/max. Requires max_points >= 2.
std::vector<std::size_t> DecimateMinMax(const std::vector<const std::vector<double>*>& channels,
                                        std::size_t begin, std::size_t end, std::size_t max_points);

}  // namespace nonholo

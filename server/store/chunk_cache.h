#pragma once
/// @file chunk_cache.h
/// Decoded series chunks shared between requests: a least-recently-used cache bounded in bytes,
/// one decode per chunk however many requests want it at once, and a cap on the bytes being
/// decoded at any moment. Ended runs never change, so a decoded chunk stays valid until its run
/// is deleted (run ids are never reused).

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <future>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

namespace nonholo {

/// A decoded chunk of one stored column; shared and immutable.
using Chunk = std::shared_ptr<const std::vector<double>>;

/// Which chunk: run id, column index, chunk index.
struct ChunkKey {
  std::int64_t run = 0;
  int column = 0;
  std::int64_t chunk = 0;
  bool operator==(const ChunkKey&) const = default;
};

/// Counters of a ChunkCache, for tests and benchmarks.
struct ChunkCacheStats {
  std::size_t hits = 0;           ///< answered from the cache
  std::size_t shared = 0;         ///< waited for another caller's decode of the same chunk
  std::size_t decodes = 0;        ///< decoded by the caller
  std::size_t bytes = 0;          ///< decoded bytes the cache holds now
  std::size_t peak_decoding = 0;  ///< most bytes being decoded at one time so far
};

/// Thread-safe cache of decoded chunks.
class ChunkCache {
 public:
  /// Decodes the chunk, appending its values to the empty vector given (which has room for a
  /// full chunk). May throw; the error reaches every waiting caller.
  using Loader = std::function<void(std::vector<double>&)>;

  /// A cache holding at most `capacity_bytes` of decoded values (least recently used first out)
  /// that lets at most `max_decoding_bytes` be decoded at once, each decode counting the
  /// `chunk_rows` doubles of a full chunk until it ends.
  ChunkCache(std::size_t capacity_bytes, std::size_t max_decoding_bytes, std::size_t chunk_rows);

  /// The chunk `key`: from the cache; or, when another caller is decoding it, that caller's
  /// result once it is done; or else `load()`'s, run here once the decoding budget allows and
  /// kept in the cache unless `scan` (a read of everything once, such as a CSV download, would
  /// only push out the chunks that are read again).
  Chunk Get(const ChunkKey& key, const Loader& load, bool scan = false);

  /// Forgets every chunk of run `run`.
  void DropRun(std::int64_t run);

  ChunkCacheStats stats() const;

 private:
  struct KeyHash {
    std::size_t operator()(const ChunkKey& k) const {
      return std::hash<std::int64_t>()((k.run * 1024 + k.column) * 1000003 + k.chunk);
    }
  };
  struct Entry {
    Chunk chunk;
    std::list<ChunkKey>::iterator age;
  };
  /// Buffers of decoded chunks, used again and again: chunks come and go all the time, and an
  /// allocation for each would scatter them over the allocator's per-thread arenas, where the
  /// freed ones stay resident (twice the cache's size was measured under load).
  class Buffers {
   public:
    Buffers(std::size_t values, std::size_t max_idle) : values_(values), max_idle_(max_idle) {}
    ~Buffers();
    std::vector<double>* Take();
    void Give(std::vector<double>* buffer);

   private:
    std::size_t values_;
    std::size_t max_idle_;
    std::mutex mutex_;
    std::vector<std::vector<double>*> idle_;
  };

  void Insert(const ChunkKey& key, const Chunk& chunk);  // with the lock held

  const std::size_t capacity_;
  const std::size_t max_decoding_;
  const std::size_t chunk_bytes_;
  std::shared_ptr<Buffers> buffers_;  // shared with the chunks, which may outlive the cache

  mutable std::mutex mutex_;  // guards everything below
  std::condition_variable budget_cv_;
  std::list<ChunkKey> order_;  // most recently used first
  std::unordered_map<ChunkKey, Entry, KeyHash> entries_;
  std::unordered_map<ChunkKey, std::shared_future<Chunk>, KeyHash> loading_;
  std::size_t decoding_ = 0;  // bytes being decoded now
  ChunkCacheStats stats_;
};

}  // namespace nonholo

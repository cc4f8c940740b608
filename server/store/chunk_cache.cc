#include "server/store/chunk_cache.h"

#include <algorithm>
#include <exception>
#include <utility>

namespace nonholo {

ChunkCache::Buffers::~Buffers() {
  for (std::vector<double>* buffer : idle_) delete buffer;
}

std::vector<double>* ChunkCache::Buffers::Take() {
  {
    std::lock_guard lock(mutex_);
    if (!idle_.empty()) {
      std::vector<double>* buffer = idle_.back();
      idle_.pop_back();
      return buffer;
    }
  }
  auto* buffer = new std::vector<double>();
  buffer->reserve(values_);
  return buffer;
}

void ChunkCache::Buffers::Give(std::vector<double>* buffer) {
  buffer->clear();
  {
    std::lock_guard lock(mutex_);
    if (idle_.size() < max_idle_) {
      idle_.push_back(buffer);
      return;
    }
  }
  delete buffer;
}

ChunkCache::ChunkCache(std::size_t capacity_bytes, std::size_t max_decoding_bytes,
                       std::size_t chunk_rows)
    : capacity_(capacity_bytes),
      max_decoding_(max_decoding_bytes),
      chunk_bytes_(chunk_rows * sizeof(double)),
      // As many idle buffers as decodes may run at once (at least 16): enough for the turnover.
      buffers_(std::make_shared<Buffers>(
          chunk_rows, std::max<std::size_t>(16, max_decoding_bytes / chunk_bytes_))) {}

Chunk ChunkCache::Get(const ChunkKey& key, const Loader& load, bool scan) {
  std::promise<Chunk> promise;
  {
    std::unique_lock lock(mutex_);
    if (auto it = entries_.find(key); it != entries_.end()) {
      order_.splice(order_.begin(), order_, it->second.age);
      ++stats_.hits;
      return it->second.chunk;
    }
    if (auto it = loading_.find(key); it != loading_.end()) {
      const std::shared_future<Chunk> other = it->second;
      ++stats_.shared;
      lock.unlock();
      return other.get();
    }
    loading_.emplace(key, promise.get_future().share());
    ++stats_.decodes;
    // One decode may always run, so that a budget below one chunk cannot stop everything.
    budget_cv_.wait(lock,
                    [&] { return decoding_ == 0 || decoding_ + chunk_bytes_ <= max_decoding_; });
    decoding_ += chunk_bytes_;
    stats_.peak_decoding = std::max(stats_.peak_decoding, decoding_);
  }
  Chunk chunk;
  std::exception_ptr error;
  try {
    // The buffer goes back to the pool when the last holder of the chunk lets it go (or at once,
    // should the load fail).
    std::vector<double>* buffer = buffers_->Take();
    Chunk owner(buffer, [buffers = buffers_](std::vector<double>* b) { buffers->Give(b); });
    load(*buffer);
    chunk = std::move(owner);
  } catch (...) {
    error = std::current_exception();
  }
  {
    std::lock_guard lock(mutex_);
    decoding_ -= chunk_bytes_;
    loading_.erase(key);
    if (chunk && !scan) Insert(key, chunk);
  }
  budget_cv_.notify_one();
  if (error) {
    promise.set_exception(error);
    std::rethrow_exception(error);
  }
  promise.set_value(chunk);
  return chunk;
}

void ChunkCache::Insert(const ChunkKey& key, const Chunk& chunk) {
  const std::size_t size = chunk->capacity() * sizeof(double);
  if (size > capacity_) return;
  order_.push_front(key);
  entries_.emplace(key, Entry{chunk, order_.begin()});
  stats_.bytes += size;
  while (stats_.bytes > capacity_) {
    auto it = entries_.find(order_.back());
    stats_.bytes -= it->second.chunk->capacity() * sizeof(double);
    entries_.erase(it);
    order_.pop_back();
  }
}

void ChunkCache::DropRun(std::int64_t run) {
  std::lock_guard lock(mutex_);
  for (auto it = order_.begin(); it != order_.end();) {
    if (it->run != run) {
      ++it;
      continue;
    }
    auto entry = entries_.find(*it);
    stats_.bytes -= entry->second.chunk->capacity() * sizeof(double);
    entries_.erase(entry);
    it = order_.erase(it);
  }
}

ChunkCacheStats ChunkCache::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace nonholo

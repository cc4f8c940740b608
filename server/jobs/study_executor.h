#pragma once
/// @file study_executor.h
/// Where the samples of a study run when not on this server's workers: an executor takes a
/// stored study, runs it elsewhere (a cluster) and brings its rows into the store. The study
/// service runs studies of executor "local" on its own workers and hands every other study to
/// its executor.

#include <cstdint>
#include <string>
#include <vector>

#include "server/jobs/cluster_scripts.h"
#include "server/store/store.h"

namespace nonholo {

/// One shard of a study run elsewhere: where it is and how far.
struct ShardStatus {
  int index = 0;
  ShardState state = ShardState::kPending;
  std::int64_t samples = 0;       ///< samples of the shard
  std::int64_t samples_done = 0;  ///< stored in the shard's own database
  std::string job;                ///< its task, e.g. "1234_3" (empty if never submitted)
};

/// A place to run studies other than the server's workers. Thread-safe.
class StudyExecutor {
 public:
  virtual ~StudyExecutor() = default;
  /// The name stored as the studies' executor ("slurm").
  virtual std::string name() const = 0;
  /// Starts following the studies it was running when the server stopped.
  virtual void Start() = 0;
  /// Stops following; what runs elsewhere goes on and is followed again at the next Start.
  virtual void Shutdown() = 0;
  /// Runs the stored queued study `id` (now running), or marks it failed with the reason.
  virtual void Submit(std::int64_t id) = 0;
  /// Stops a running study (its stored rows stay); false if it is not running.
  virtual bool Cancel(std::int64_t id) = 0;
  /// Runs again only the missing part of an incomplete, failed, cancelled or interrupted study;
  /// false if it is in none of those states.
  virtual bool Resume(std::int64_t id) = 0;
  /// The shards of a study this executor ran.
  virtual std::vector<ShardStatus> Shards(const StudyRecord& study) = 0;
  /// Removes what it keeps elsewhere of study `id`, deleted from the store (stopped first).
  virtual void Forget(std::int64_t id) = 0;
};

}  // namespace nonholo

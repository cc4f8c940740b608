#pragma once
/// @file slurm_executor.h
/// Studies as Slurm job arrays: a study becomes SLURM_DIR/study-ID/ (its document and array
/// script) and an array job whose task K runs `nonholo study --shard K/N` into its own
/// database there; a follower thread polls squeue and the shard databases, imports the rows
/// of each shard into the server's store as the shard stores them (while it runs, whenever it
/// has stored 1 % of its samples more; once it ended, what is left: samples_done and the
/// statistics count them before the shard ends), and ends the study succeeded once every shard
/// completed and is imported, or incomplete naming the shards that failed (their task failed,
/// was cancelled or was lost). Resume resubmits only those.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/jobs/slurm.h"
#include "server/jobs/study_executor.h"

namespace nonholo {

/// Configuration of the Slurm executor (`nonholo serve --executor slurm`).
struct SlurmExecutorOptions {
  std::string dir;                       ///< --slurm-dir: shared by this machine and the nodes
  int shards = 8;                        ///< --slurm-shards: array tasks of one study
  std::vector<std::string> sbatch_args;  ///< --sbatch-arg, repeatable
  std::string binary;  ///< nonholo as the nodes see it (default: the one beside this executable)
  std::chrono::milliseconds poll{1000};  ///< how often squeue and the shards are looked at
};

class SlurmExecutor : public StudyExecutor {
 public:
  SlurmExecutor(Store& store, SlurmExecutorOptions options);
  ~SlurmExecutor() override;
  SlurmExecutor(const SlurmExecutor&) = delete;
  SlurmExecutor& operator=(const SlurmExecutor&) = delete;

  std::string name() const override { return "slurm"; }
  void Start() override;
  void Shutdown() override;
  void Submit(std::int64_t id) override;
  bool Cancel(std::int64_t id) override;
  bool Resume(std::int64_t id) override;
  std::vector<ShardStatus> Shards(const StudyRecord& study) override;
  /// Removes the study's directory under `dir`: its scripts, logs and shard databases.
  void Forget(std::int64_t id) override;

 private:
  /// The directory of study `id`'s scripts, logs and shard databases: DIR/study-ID.
  std::string StudyDir(std::int64_t id) const;
  ShardedStudy Describe(const StudyRecord& study) const;
  /// Submits the array of `shards` of a queued study and starts it; fails it on error.
  void SubmitShards(const StudyRecord& study, const std::vector<int>& shards);
  /// Looks at one running study: imports completed shards, ends it when nothing runs.
  void Follow(const StudyRecord& study);
  void Loop();

  Store& store_;
  SlurmExecutorOptions options_;
  Slurm slurm_;

  std::mutex mutex_;  // guards the members below
  std::condition_variable wake_;
  bool stopping_ = false;
  std::map<std::int64_t, std::vector<ShardStatus>> shards_;  // the last look at each study
  /// Per study and shard, the samples_done of the shard's database at its last import.
  std::map<std::int64_t, std::map<int, std::int64_t>> imported_;
  std::thread follower_;
};

}  // namespace nonholo

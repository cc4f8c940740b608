#pragma once
/// @file cluster_scripts.h
/// The scripts that run one study as N shards on a cluster: a Slurm job array whose task K runs
/// `nonholo study FILE --shard K/N --out DIR/shard-K.db`, a merge job that imports the shard
/// databases once every task has succeeded, and the same as a Kubernetes Indexed Job; and what
/// the shard databases say about the progress. Submitting is the caller's business (slurm.h).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace nonholo {

/// Everything the scripts need to know about one sharded study.
struct ShardedStudy {
  std::string binary;      ///< the nonholo executable as the nodes see it (absolute path)
  std::string dir;         ///< the shared directory: study document, scripts, shard databases
  std::string study_file;  ///< the study document inside `dir` (absolute path)
  std::string name;        ///< a short job name (the study's name)
  int shards = 1;          ///< N >= 1
  int threads = 1;         ///< simulation threads per shard task
  /// N of the study: passed as --max-study-samples when it exceeds the default bound (100000)
  std::int64_t samples = 0;
  std::string import_db;  ///< the database the merge job imports into (absolute path)
  std::vector<std::string> sbatch_args;  ///< extra `#SBATCH` options, e.g. "--partition=long"
};

/// Quotes `word` for a POSIX shell: as it is when it holds only safe characters
/// ([A-Za-z0-9_@%+=:,./-]), else in single quotes with each ' written as '\''.
std::string ShellQuote(std::string_view word);

/// The database of shard k: DIR/shard-K.db.
std::string ShardDatabase(const ShardedStudy& study, int k);

/// The array job script (for `sbatch --array=0-(N-1)` or a subset of indices on resume): task
/// $SLURM_ARRAY_TASK_ID runs its shard into its own SQLite file in `dir`, never one database
/// shared over the network file system.
std::string SlurmArrayScript(const ShardedStudy& study);

/// The merge job script (submitted with `--dependency=afterok:<array job>`): checks that every
/// shard database exists, then runs `nonholo import` of all of them into `import_db`.
std::string SlurmMergeScript(const ShardedStudy& study);

/// A Kubernetes Indexed Job (completionMode: Indexed, completions = parallelism = N,
/// backoffLimitPerIndex) whose pod K runs shard $JOB_COMPLETION_INDEX of N with `dir` mounted from
/// the PersistentVolumeClaim `claim` at the same path, in container image `image`. The merge step
/// is a second Job (after this one completes) running `nonholo import`, printed after a `---`.
std::string KubernetesManifest(const ShardedStudy& study, std::string_view image,
                               std::string_view claim);

/// What the database of one shard holds.
struct ShardProgress {
  int index = 0;
  std::int64_t samples = 0;       ///< samples of the shard: k < N with k mod shards = index
  std::int64_t samples_done = 0;  ///< of those, stored in its database
  std::int64_t study_id = 0;      ///< the shard's study in its database (0: none yet)
  bool complete = false;          ///< all stored, and the shard's run of them succeeded
  std::string problem;            ///< the database holds something else ("" when it does not)
};

/// Reads the database of shard k (none yet: nothing done). `document` is the study's canonical
/// resolved document, as the store keeps it; `study.samples` its N.
ShardProgress ReadShard(const ShardedStudy& study, int k, const std::string& document);

/// Where a shard is: its array task waits or runs, or it ended with every sample stored
/// (completed) or not (failed: the task failed, was cancelled or was lost).
enum class ShardState { kPending, kRunning, kCompleted, kFailed };

/// "pending", "running", "completed", "failed".
std::string ToString(ShardState state);

/// The state of a shard from its task's Slurm state while Slurm lists the task (PENDING,
/// RUNNING, ...; empty once it is no longer listed) and from its database, which alone decides
/// whether an ended shard completed (a lost or half-killed task leaves samples missing).
ShardState StateOfShard(const std::string& task_state, const ShardProgress& progress);

}  // namespace nonholo

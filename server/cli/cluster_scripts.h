#pragma once
/// @file cluster_scripts.h
/// The scripts that run one study as N shards on a cluster: a Slurm job array whose task K runs
/// `nonholo study FILE --shard K/N --out DIR/shard-K.db`, a merge job that imports the shard
/// databases once every task has succeeded, and the same as a Kubernetes Indexed Job. Text only:
/// submitting is the caller's business.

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
  std::string import_db;   ///< the database the merge job imports into (absolute path)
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

}  // namespace nonholo

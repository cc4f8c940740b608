#pragma once
/// @file slurm.h
/// The one place that calls Slurm's commands: sbatch (submit a script), squeue (the jobs still
/// queued or running) and scancel. Each call runs the command without a shell and waits for it.

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace nonholo {

/// A Slurm command that could not be run or failed; what() holds its message.
class SlurmError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a finished command printed and its exit status (-1: it could not be started).
struct CommandOutput {
  int status = -1;
  std::string out;
  std::string err;
};

/// Runs `argv` (argv[0] looked up in PATH, no shell) and waits for it.
CommandOutput RunCommand(const std::vector<std::string>& argv);

/// One job, or one task of an array job, as squeue lists it.
struct SlurmTask {
  std::string job_id;        ///< the job id, for an array task the array's (squeue's %F)
  std::optional<int> index;  ///< the array task index; empty for a job that is not an array
  std::string state;         ///< PENDING, RUNNING, COMPLETING, FAILED, CANCELLED, ...
};

/// Slurm's client commands, as found in PATH (SLURM_CONF in the environment selects the cluster).
class Slurm {
 public:
  /// `sbatch --parsable ARGS... SCRIPT`: returns the job id. Throws SlurmError with sbatch's
  /// message when the job was not submitted.
  std::string Submit(const std::vector<std::string>& args, const std::string& script) const;
  /// The jobs among `job_ids` that squeue still lists, one entry per array task (a pending range
  /// of tasks expanded). A job that ended more than Slurm's MinJobAge ago is not listed. Throws
  /// SlurmError when squeue fails.
  std::vector<SlurmTask> Tasks(const std::vector<std::string>& job_ids) const;
  /// `scancel IDS...` (a job id, or ID_K for one array task). Throws SlurmError when it fails.
  void Cancel(const std::vector<std::string>& ids) const;
};

/// One submission of (some shards of) a sharded study: its array job ran the tasks `shards`;
/// `merge` is the job that imports them afterwards (empty when the server imports them).
struct Submission {
  std::string array;  ///< empty when no shard was submitted
  std::vector<int> shards;
  std::string merge;
};

/// The submissions recorded in DIR/jobs (one line each, "ARRAY|SHARDS|MERGE"), oldest first.
std::vector<Submission> ReadSubmissions(const std::string& dir);
/// Appends `submission` to DIR/jobs.
void RecordSubmission(const std::string& dir, const Submission& submission);
/// The job ids of the submissions (arrays and merges).
std::vector<std::string> JobIds(const std::vector<Submission>& submissions);
/// "0,1,3".
std::string JoinIndices(const std::vector<int>& indices);
/// The Slurm state of array task k of the latest submission that ran shard k, as `tasks` (from
/// Slurm::Tasks) list it; empty when it is not listed (ended, or never submitted).
std::string TaskState(const std::vector<Submission>& submissions,
                      const std::vector<SlurmTask>& tasks, int k);

/// The array task indices of squeue's %K field: "3", "0-3", "[1,3-5%2]"; none for "N/A".
std::vector<int> ParseArrayIndices(const std::string& field);

}  // namespace nonholo

#pragma once
/// @file study_cluster.h
/// `nonholo study FILE --slurm` and `--k8s-manifest`: a study as N shards on a cluster.

#include <string>
#include <vector>

#include "engine/studies/study.h"

namespace nonholo {

/// The options of `nonholo study` that run a study on a cluster instead of here.
struct ClusterOptions {
  enum class Mode { kLocal, kSlurm, kKubernetes };
  Mode mode = Mode::kLocal;
  int shards = 0;                        ///< --shards N (required with a cluster mode)
  std::vector<std::string> sbatch_args;  ///< --sbatch-arg ARG, repeatable
  std::string dir;     ///< --dir: the shared directory (default ./nonholo-<study name>)
  std::string db;      ///< --db: where the merge job imports (default DIR/study.db)
  std::string binary;  ///< --binary: nonholo as the nodes see it (default: this executable)
  std::string image;   ///< --image (Kubernetes)
  std::string claim = "nonholo-studies";  ///< --claim: the PersistentVolumeClaim (Kubernetes)
  bool print = false;                     ///< --print-sbatch: show the scripts, submit nothing
  bool resume = false;  ///< --resume: resubmit only the shards whose samples are missing
  bool wait = false;    ///< --wait: follow the jobs until they end, then report
  bool status = false;  ///< --status: report the shards' state now
};

/// Runs `study` (decoded and valid) as options.mode says, each shard on `threads` threads;
/// returns the exit status (0 done or submitted, 1 failed or incomplete, 2 refused).
int RunClusterStudy(const ClusterOptions& options, const Study& study, int threads);

}  // namespace nonholo

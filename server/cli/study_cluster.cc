// `nonholo study FILE --slurm | --k8s-manifest`: the study as N shards on a cluster. Slurm: the
// resolved document and the scripts go into the shared directory, an array job runs the shards
// (each into its own SQLite file), a merge job imports them once all have succeeded; the shard
// databases, never an exit status alone, say which shards completed.
#include "server/cli/study_cluster.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include "server/jobs/cluster_scripts.h"
#include "server/jobs/executable.h"
#include "server/jobs/slurm.h"
#include "server/jobs/study_service.h"
#include "server/json/study_json.h"
#include "server/store/store.h"

namespace nonholo {
namespace {

namespace fs = std::filesystem;

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

ShardedStudy Describe(const ClusterOptions& o, const Study& study, int threads) {
  ShardedStudy s;
  s.dir = fs::absolute(o.dir.empty() ? "nonholo-" + study.name : o.dir).lexically_normal();
  if (s.dir.size() > 1 && s.dir.back() == '/') s.dir.pop_back();
  s.binary = !o.binary.empty()                        ? o.binary
             : o.mode == ClusterOptions::Mode::kSlurm ? SiblingExecutable("nonholo")
                                                      : "nonholo";
  s.study_file = s.dir + "/study.json";
  s.name = study.name;
  s.shards = o.shards;
  s.threads = threads;
  // Already validated against the command's bound: N itself is all that is wanted here.
  s.samples = static_cast<std::int64_t>(
      StudyExpansion(study, kStoredStudyLimits).size());
  s.import_db = o.db.empty() ? s.dir + "/study.db" : fs::absolute(o.db).string();
  s.sbatch_args = o.sbatch_args;
  return s;
}

bool WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) std::fprintf(stderr, "nonholo study: cannot write %s\n", path.c_str());
  return static_cast<bool>(out);
}

/// Writes the document into the shared directory, refusing one that holds another study.
bool WriteDocument(const ShardedStudy& s, const nlohmann::json& document) {
  std::error_code ec;
  fs::create_directories(s.dir, ec);
  if (std::ifstream in(s.study_file); in) {
    const nlohmann::json there = nlohmann::json::parse(in, nullptr, false);
    if (there != document) {
      std::fprintf(stderr,
                   "nonholo study: %s holds another study; give this one a --dir of its own\n",
                   s.study_file.c_str());
      return false;
    }
    return true;
  }
  return WriteFile(s.study_file, document.dump(2) + "\n");
}

/// The study in the merge job's database: samples stored and whether it is complete.
std::optional<StudyRecord> Imported(const ShardedStudy& s, const std::string& document) {
  std::error_code ec;
  if (!fs::is_regular_file(s.import_db, ec)) return std::nullopt;
  Store store(s.import_db);
  const std::vector<std::int64_t> ids = store.FindStudies(document, 0, 1);
  if (ids.empty()) return std::nullopt;
  return store.GetStudy(ids.front());
}

/// The state of every shard now: the Slurm state of its latest task, and its database.
struct Snapshot {
  std::vector<ShardProgress> progress;
  std::vector<ShardState> states;
  std::vector<SlurmTask> tasks;  ///< our jobs that Slurm still lists
  std::int64_t samples_done = 0;
};

Snapshot Look(const Slurm& slurm, const ShardedStudy& s, const std::string& document,
              const std::vector<Submission>& submissions) {
  Snapshot snap;
  snap.tasks = slurm.Tasks(JobIds(submissions));  // before the databases: see StateOfShard
  for (int k = 0; k < s.shards; ++k) {
    snap.progress.push_back(ReadShard(s, k, document));
    snap.states.push_back(
        StateOfShard(TaskState(submissions, snap.tasks, k), snap.progress.back()));
    snap.samples_done += snap.progress.back().samples_done;
  }
  return snap;
}

/// Prints each shard's state and the merged study's; 0 when the merged study is complete.
int Report(const Snapshot& snap, const ShardedStudy& s, const std::string& document,
           const std::string& resume_command) {
  std::vector<int> failed;
  for (int k = 0; k < s.shards; ++k) {
    const ShardProgress& p = snap.progress[static_cast<std::size_t>(k)];
    std::printf("shard %d/%d: %-9s %lld of %lld samples%s%s\n", k, s.shards,
                ToString(snap.states[static_cast<std::size_t>(k)]).c_str(),
                static_cast<long long>(p.samples_done), static_cast<long long>(p.samples),
                p.problem.empty() ? "" : "; ", p.problem.c_str());
    if (snap.states[static_cast<std::size_t>(k)] == ShardState::kFailed) failed.push_back(k);
  }
  const std::optional<StudyRecord> merged = Imported(s, document);
  if (merged && merged->state == StudyState::kSucceeded) {
    std::printf("study %s: complete, %lld samples in %s\n", s.name.c_str(),
                static_cast<long long>(merged->samples_done), s.import_db.c_str());
    return kExitOk;
  }
  if (!failed.empty()) {
    std::printf(
        "study %s: incomplete, %lld of %lld samples; failed shards: %s (logs: %s/shard-K.log); "
        "`%s` resubmits them\n",
        s.name.c_str(), static_cast<long long>(snap.samples_done),
        static_cast<long long>(s.samples), JoinIndices(failed).c_str(), s.dir.c_str(),
        resume_command.c_str());
  } else if (!snap.tasks.empty()) {
    std::printf("study %s: %lld of %lld samples, still running\n", s.name.c_str(),
                static_cast<long long>(snap.samples_done), static_cast<long long>(s.samples));
  } else {
    std::printf(
        "study %s: every shard completed but the merge did not (see %s/merge.log); `%s` "
        "merges again\n",
        s.name.c_str(), s.dir.c_str(), resume_command.c_str());
  }
  return kExitFailed;
}

/// Polls Slurm until none of our jobs is listed any more (a failed squeue is retried).
Snapshot Follow(const Slurm& slurm, const ShardedStudy& s, const std::string& document,
                const std::vector<Submission>& submissions) {
  std::int64_t last = -1;
  for (;;) {
    try {
      Snapshot snap = Look(slurm, s, document, submissions);
      if (snap.tasks.empty()) return snap;
      if (snap.samples_done != last) {
        std::fprintf(stderr, "%lld of %lld samples stored, %zu tasks queued or running\n",
                     static_cast<long long>(snap.samples_done), static_cast<long long>(s.samples),
                     snap.tasks.size());
        last = snap.samples_done;
      }
    } catch (const SlurmError& e) {
      std::fprintf(stderr, "nonholo study: %s (retrying)\n", e.what());
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
}

std::string ResumeCommand(const ShardedStudy& s) {
  std::string c = "nonholo study " + ShellQuote(s.study_file) + " --slurm --shards " +
                  std::to_string(s.shards) + " --dir " + ShellQuote(s.dir);
  for (const std::string& a : s.sbatch_args) c += " --sbatch-arg " + ShellQuote(a);
  return c + " --resume";
}

int RunSlurm(const ClusterOptions& o, const ShardedStudy& s, const nlohmann::json& doc) {
  const std::string document = doc.dump();
  const std::string array_script = s.dir + "/array.sh";
  const std::string merge_script = s.dir + "/merge.sh";
  const std::string all = "0-" + std::to_string(s.shards - 1);
  if (o.print) {
    std::printf(
        "# %s: sbatch --array=%s %s\n%s\n# %s: sbatch --dependency=afterok:<array job> "
        "--kill-on-invalid-dep=yes %s\n%s",
        array_script.c_str(), all.c_str(), array_script.c_str(), SlurmArrayScript(s).c_str(),
        merge_script.c_str(), merge_script.c_str(), SlurmMergeScript(s).c_str());
    return kExitOk;
  }
  const Slurm slurm;
  std::vector<Submission> submissions = ReadSubmissions(s.dir);
  const std::string resume = ResumeCommand(s);
  try {
    if (o.status) {
      if (submissions.empty()) {
        std::fprintf(stderr, "nonholo study: nothing was submitted from %s\n", s.dir.c_str());
        return kExitFailed;
      }
      return Report(
          o.wait ? Follow(slurm, s, document, submissions) : Look(slurm, s, document, submissions),
          s, document, resume);
    }
    if (!WriteDocument(s, doc)) return kExitUsage;
    if (!slurm.Tasks(JobIds(submissions)).empty()) {
      std::fprintf(stderr,
                   "nonholo study: jobs of this study are still queued or running (see "
                   "`squeue --user=$USER`); wait for them, or scancel them, before %s\n",
                   o.resume ? "resuming" : "submitting again");
      return kExitFailed;
    }
    std::vector<int> shards;
    for (int k = 0; k < s.shards; ++k) {
      const ShardProgress p = ReadShard(s, k, document);
      if (!p.problem.empty()) {
        std::fprintf(stderr, "nonholo study: %s; give this study a --dir of its own\n",
                     p.problem.c_str());
        return kExitUsage;
      }
      if (!o.resume || !p.complete) shards.push_back(k);
    }
    if (!WriteFile(array_script, SlurmArrayScript(s)) ||
        !WriteFile(merge_script, SlurmMergeScript(s))) {
      return kExitFailed;
    }
    Submission sub;
    sub.shards = shards;
    if (!shards.empty()) {
      sub.array = slurm.Submit({"--array=" + JoinIndices(shards)}, array_script);
      sub.merge = slurm.Submit({"--dependency=afterok:" + sub.array, "--kill-on-invalid-dep=yes"},
                               merge_script);
    } else {
      sub.merge = slurm.Submit({}, merge_script);
    }
    RecordSubmission(s.dir, sub);
    submissions.push_back(sub);
    if (shards.empty()) {
      std::printf("every shard is complete; submitted the merge as job %s\n", sub.merge.c_str());
    } else {
      std::printf("submitted shards %s of %d as array job %s, the merge as job %s\n",
                  JoinIndices(shards).c_str(), s.shards, sub.array.c_str(), sub.merge.c_str());
    }
    std::printf(
        "follow:  squeue --jobs=%s%s%s\n"
        "logs:    %s/shard-K.log, %s/merge.log\n"
        "state:   nonholo study %s --slurm --shards %d --dir %s --status\n"
        "result:  %s (the merge job imports every shard into it)\n",
        sub.array.c_str(), sub.array.empty() ? "" : ",", sub.merge.c_str(), s.dir.c_str(),
        s.dir.c_str(), ShellQuote(s.study_file).c_str(), s.shards, ShellQuote(s.dir).c_str(),
        s.import_db.c_str());
    std::fflush(stdout);
    if (!o.wait) return kExitOk;
    return Report(Follow(slurm, s, document, submissions), s, document, resume);
  } catch (const SlurmError& e) {
    std::fprintf(stderr, "nonholo study: %s\n", e.what());
    return kExitFailed;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nonholo study: %s\n", e.what());
    return kExitFailed;
  }
}

}  // namespace

int RunClusterStudy(const ClusterOptions& options, const Study& study, int threads) {
  const ShardedStudy s = Describe(options, study, threads);
  const nlohmann::json doc = EncodeStudy(study);
  if (options.mode == ClusterOptions::Mode::kKubernetes) {
    if (!WriteDocument(s, doc)) return kExitUsage;
    std::fprintf(stderr,
                 "wrote %s: the claim %s must hold it at that path (the pods mount it there)\n",
                 s.study_file.c_str(), options.claim.c_str());
    std::fputs(KubernetesManifest(s, options.image, options.claim).c_str(), stdout);
    return kExitOk;
  }
  return RunSlurm(options, s, doc);
}

}  // namespace nonholo

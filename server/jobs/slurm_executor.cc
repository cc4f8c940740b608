#include "server/jobs/slurm_executor.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "server/jobs/executable.h"
#include "server/jobs/run_service.h"

namespace nonholo {
namespace {

namespace fs = std::filesystem;

bool Resumable(StudyState s) {
  return s == StudyState::kIncomplete || s == StudyState::kFailed || s == StudyState::kCancelled ||
         s == StudyState::kInterrupted;
}

}  // namespace

SlurmExecutor::SlurmExecutor(Store& store, SlurmExecutorOptions options)
    : store_(store), options_(std::move(options)) {
  if (options_.binary.empty()) options_.binary = SiblingExecutable("nonholo");
  options_.dir = fs::absolute(options_.dir).lexically_normal().string();
  if (options_.dir.size() > 1 && options_.dir.back() == '/') options_.dir.pop_back();
}

SlurmExecutor::~SlurmExecutor() { Shutdown(); }

void SlurmExecutor::Start() {
  std::lock_guard lock(mutex_);
  if (follower_.joinable() || stopping_) return;
  follower_ = std::thread([this] { Loop(); });
}

void SlurmExecutor::Shutdown() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (follower_.joinable()) follower_.join();
}

std::string SlurmExecutor::StudyDir(std::int64_t id) const {
  return options_.dir + "/study-" + std::to_string(id);
}

ShardedStudy SlurmExecutor::Describe(const StudyRecord& study) const {
  ShardedStudy s;
  s.binary = options_.binary;
  s.dir = StudyDir(study.id);
  s.study_file = s.dir + "/study.json";
  s.name = study.name;
  s.shards = static_cast<int>(
      std::max<std::int64_t>(1, std::min<std::int64_t>(options_.shards, study.samples)));
  s.threads = 1;
  s.samples = study.samples;
  s.sbatch_args = options_.sbatch_args;
  return s;
}

void SlurmExecutor::SubmitShards(const StudyRecord& study, const std::vector<int>& shards) {
  const ShardedStudy s = Describe(study);
  try {
    if (!shards.empty()) {
      fs::create_directories(s.dir);
      std::ofstream(s.study_file) << study.document << '\n';
      const std::string script = s.dir + "/array.sh";
      std::ofstream(script) << SlurmArrayScript(s);
      Submission sub;
      sub.shards = shards;
      sub.array = slurm_.Submit({"--array=" + JoinIndices(shards)}, script);
      RecordSubmission(s.dir, sub);
    }
    store_.StartStudy(study.id, NowMs());
  } catch (const std::exception& e) {
    store_.FinishStudy(study.id, StudyState::kFailed, "slurm", e.what(), NowMs());
  }
  wake_.notify_all();
}

void SlurmExecutor::Submit(std::int64_t id) {
  const std::optional<StudyRecord> study = store_.GetStudy(id);
  if (!study || study->state != StudyState::kQueued) return;
  std::vector<int> all;
  for (int k = 0; k < Describe(*study).shards; ++k) all.push_back(k);
  std::lock_guard lock(mutex_);
  SubmitShards(*study, all);
}

bool SlurmExecutor::Cancel(std::int64_t id) {
  const std::optional<StudyRecord> study = store_.GetStudy(id);
  if (!study || study->state != StudyState::kRunning) return false;
  std::lock_guard lock(mutex_);
  std::vector<std::string> arrays;
  for (const Submission& sub : ReadSubmissions(Describe(*study).dir)) {
    if (!sub.array.empty()) arrays.push_back(sub.array);
  }
  slurm_.Cancel(arrays);  // throws SlurmError: then the study goes on running
  std::string jobs;
  for (const std::string& a : arrays) jobs += " " + a;
  return store_.FinishStudy(id, StudyState::kCancelled, "cancelled",
                            "cancelled (scancel" + jobs + "); its stored rows stay", NowMs());
}

void SlurmExecutor::Forget(std::int64_t id) {
  std::lock_guard lock(mutex_);  // not while the study is followed
  std::error_code ec;
  const std::string dir = StudyDir(id);
  fs::remove_all(dir, ec);
  if (ec)
    std::fprintf(stderr, "slurm executor: cannot remove %s: %s\n", dir.c_str(),
                 ec.message().c_str());
}

bool SlurmExecutor::Resume(std::int64_t id) {
  const std::optional<StudyRecord> study = store_.GetStudy(id);
  if (!study || !Resumable(study->state)) return false;
  std::lock_guard lock(mutex_);
  const ShardedStudy s = Describe(*study);
  std::vector<int> missing;
  for (int k = 0; k < s.shards; ++k) {
    if (!ReadShard(s, k, study->document).complete) missing.push_back(k);
  }
  if (!store_.ReopenStudy(id)) return false;
  imported_.erase(id);  // imported again (nothing is doubled): the study's rows are checked whole
  SubmitShards(*study, missing);
  return true;
}

std::vector<ShardStatus> SlurmExecutor::Shards(const StudyRecord& study) {
  {
    std::lock_guard lock(mutex_);
    if (study.state == StudyState::kRunning) {
      if (auto it = shards_.find(study.id); it != shards_.end()) return it->second;
    }
  }
  // Not followed (ended, or not looked at yet): the shard databases say what completed.
  const ShardedStudy s = Describe(study);
  const std::vector<Submission> subs = ReadSubmissions(s.dir);
  std::vector<ShardStatus> out;
  for (int k = 0; k < s.shards; ++k) {
    const ShardProgress p = ReadShard(s, k, study.document);
    ShardState state = StateOfShard("", p);
    if (study.state == StudyState::kRunning && !p.complete) state = ShardState::kPending;
    std::string job;
    for (const Submission& sub : subs) {
      if (std::find(sub.shards.begin(), sub.shards.end(), k) != sub.shards.end()) {
        job = sub.array + "_" + std::to_string(k);
      }
    }
    out.push_back({k, state, p.samples, p.samples_done, job});
  }
  return out;
}

void SlurmExecutor::Follow(const StudyRecord& study) {
  const ShardedStudy s = Describe(study);
  const std::vector<Submission> subs = ReadSubmissions(s.dir);
  const std::vector<SlurmTask> tasks = slurm_.Tasks(JobIds(subs));  // before the databases
  std::vector<ShardStatus> statuses;
  std::vector<int> failed;
  bool active = false;
  std::map<int, std::int64_t>& imported = imported_[study.id];
  for (int k = 0; k < s.shards; ++k) {
    const ShardProgress p = ReadShard(s, k, study.document);
    const ShardState state = StateOfShard(TaskState(subs, tasks, k), p);
    // The rows a shard has stored are imported as they come (a shard stores each batch of
    // whole samples in one transaction; a row imported already is left as it is), so that
    // samples_done and the report count them before the shard ends: while it runs, in steps of
    // at least 1 % of its samples (each import reads the shard's rows and recounts the study's,
    // so a shard is imported at most about 100 times), and whatever is left once it ended.
    const std::int64_t step = std::max<std::int64_t>(1, p.samples / 100);
    const bool ended = state == ShardState::kCompleted || state == ShardState::kFailed;
    if (p.study_id != 0 &&
        (p.samples_done >= imported[k] + step || (ended && p.samples_done > imported[k]))) {
      store_.MergeStudy(study.id, ShardDatabase(s, k), p.study_id, NowMs());
      imported[k] = p.samples_done;
    }
    std::string job;
    for (const Submission& sub : subs) {
      if (std::find(sub.shards.begin(), sub.shards.end(), k) != sub.shards.end()) {
        job = sub.array + "_" + std::to_string(k);
      }
    }
    statuses.push_back({k, state, p.samples, p.samples_done, job});
    active = active || state == ShardState::kPending || state == ShardState::kRunning;
    if (state == ShardState::kFailed) failed.push_back(k);
  }
  shards_[study.id] = statuses;
  if (active) return;
  if (failed.empty()) {
    store_.FinishStudy(study.id, StudyState::kSucceeded, "", "", NowMs());
  } else {
    store_.FinishStudy(study.id, StudyState::kIncomplete, "shards_failed",
                       "shard" + std::string(failed.size() > 1 ? "s " : " ") + JoinIndices(failed) +
                           " of " + std::to_string(s.shards) +
                           " failed (their Slurm task failed, was cancelled or was lost; logs in " +
                           s.dir + "/shard-K.log); resume resubmits only the missing shards",
                       NowMs());
  }
  shards_.erase(study.id);
  imported_.erase(study.id);
}

void SlurmExecutor::Loop() {
  std::string last_error;
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    lock.unlock();
    StudyQuery query;
    query.states = {StudyState::kRunning};
    query.limit = 10000;
    std::vector<StudyRecord> running;
    try {
      running = store_.ListStudies(query);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "slurm executor: %s\n", e.what());
    }
    lock.lock();
    for (const StudyRecord& study : running) {
      if (study.executor != name() || stopping_) continue;
      try {
        Follow(study);
        last_error.clear();
      } catch (const std::exception& e) {
        // squeue or a shard database could not be read: looked at again at the next poll.
        if (last_error != e.what()) std::fprintf(stderr, "slurm executor: %s\n", e.what());
        last_error = e.what();
      }
    }
    wake_.wait_for(lock, options_.poll);
  }
}

}  // namespace nonholo

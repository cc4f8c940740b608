// The Slurm executor without a cluster: sbatch, squeue and scancel are stand-in scripts first on
// PATH (sbatch answers job 4242, squeue lists what the test wrote into a file) and the shards'
// databases are written by the test, sample by sample, as `nonholo study --shard` writes them.
// The study's samples_done counts the rows a shard has stored while it still runs, and the
// rows end up in the server's store exactly once.
#include "server/jobs/slurm_executor.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "engine/studies/study_statistics.h"
#include "server/jobs/run_service.h"
#include "server/json/study_json.h"
#include "server/store/store.h"
#include "test_server.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

namespace fs = std::filesystem;

constexpr int kShards = 2;

/// A grid of `n` masses from 8 kg on the paper scenario over 0.05 s: shard k of 2 runs the
/// samples k, k + 2, k + 4, ...
Study MassGrid(std::int64_t n) {
  Study s;
  s.name = "mass grid";
  s.base = PaperScenario();
  s.base.simulation.duration = 0.05;
  s.design.type = "grid";
  Spacing masses;
  masses.first = 8;
  masses.last = 8 + 0.01 * static_cast<double>(n - 1);
  masses.count = n;
  s.parameters = {{"/plant/m", masses, ""}};
  return s;
}

/// Every field of a row, to compare rows read from two stores.
auto Fields(const SampleRow& r) {
  return std::tie(r.sample, r.controller, r.numbers, r.values, r.status, r.reason, r.message,
                  r.t_reached, r.metrics, r.t_norm, r.assumption2, r.rhs_evals, r.wall_time,
                  r.objective);
}

std::vector<SampleRow> Rows(Store& store, std::int64_t id) {
  StudyRowQuery q;
  q.study_id = id;
  return store.ReadStudyRows(q);
}

class SlurmExecutorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path bin = dir_.path() / "bin";
    fs::create_directories(bin);
    Script(bin / "sbatch", "echo 4242\n");
    Script(bin / "squeue", "cat " + (dir_.path() / "squeue.txt").string() + " 2>/dev/null\n");
    Script(bin / "scancel", "exit 0\n");
    path_ = getenv("PATH");
    setenv("PATH", (bin.string() + ":" + path_).c_str(), 1);
    Squeue("4242|0-1|RUNNING\n");
  }
  void TearDown() override { setenv("PATH", path_.c_str(), 1); }

  static void Script(const fs::path& path, const std::string& body) {
    std::ofstream(path) << "#!/bin/sh\n" << body;
    fs::permissions(path, fs::perms::owner_all);
  }
  /// What the stand-in squeue prints ("JOB|TASKS|STATE" lines).
  void Squeue(const std::string& text) { std::ofstream(dir_.path() / "squeue.txt") << text; }

  /// Stores `study` as the server does for the Slurm executor and submits it (array job 4242).
  void Submit(const Study& study) {
    expansion_ = std::make_unique<StudyExpansion>(study);
    NewStudy row = Row();
    row.executor = "slurm";
    id_ = store_.CreateStudy(row, NowMs());
    SlurmExecutorOptions options;
    options.dir = (dir_.path() / "slurm").string();
    options.shards = kShards;
    options.poll = std::chrono::milliseconds(10);
    executor_ = std::make_unique<SlurmExecutor>(store_, options);
    executor_->Submit(id_);
    ASSERT_EQ(store_.GetStudy(id_)->state, StudyState::kRunning)
        << store_.GetStudy(id_)->error_message;
  }

  /// The stored study of the expansion's study (its canonical document, N, controllers).
  NewStudy Row() const {
    const Study& study = expansion_->study();
    NewStudy row;
    row.name = study.name;
    row.document = EncodeStudy(study).dump();
    row.design = study.design.type;
    row.samples = static_cast<std::int64_t>(expansion_->size());
    row.controllers = static_cast<std::int64_t>(study.base.controllers.size());
    return row;
  }

  /// Shard k's database as `nonholo study --shard k/2` leaves it: its study running.
  std::int64_t OpenShard(Store& shard, int k) {
    NewStudy row = Row();
    row.shard_index = k;
    row.shard_count = kShards;
    const std::int64_t id = shard.CreateStudy(row, NowMs());
    shard.StartStudy(id, NowMs());
    return id;
  }
  /// Stores sample k's rows into a shard's study, in one transaction as a shard does.
  void StoreSample(Store& shard, std::int64_t id, std::uint64_t k) {
    shard.AddStudyRows(id, RunSample(*expansion_, k));
  }
  std::string ShardPath(int k) const {
    return (dir_.path() / "slurm" / ("study-" + std::to_string(id_)) /
            ("shard-" + std::to_string(k) + ".db"))
        .string();
  }
  /// Waits until a poll of the executor has found shard k running (from squeue; a study not
  /// looked at yet shows its shards pending) with `samples_done` samples in its database, at
  /// most 60 s: what that poll imports is in the store.
  void WaitForPoll(int k, std::int64_t samples_done) {
    for (int i = 0; i < 6000; ++i) {
      const ShardStatus shard = executor_->Shards(*store_.GetStudy(id_)).at(k);
      if (shard.state == ShardState::kRunning && shard.samples_done == samples_done) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    FAIL() << "no poll found shard " << k << " running with " << samples_done << " samples";
  }

  testing::TempDir dir_;
  std::string path_;
  Store store_{(dir_.path() / "server.db").string()};
  std::unique_ptr<StudyExpansion> expansion_;
  std::int64_t id_ = 0;
  std::unique_ptr<SlurmExecutor> executor_;
};

TEST_F(SlurmExecutorTest, CountsTheRowsOfARunningShardAsItStoresThem) {
  Submit(MassGrid(6));  // shard 0: samples 0, 2, 4; shard 1: 1, 3, 5

  // Both tasks run; shard 0 has stored two of its three samples, shard 1 none.
  Store shard0(ShardPath(0));
  const std::int64_t s0 = OpenShard(shard0, 0);
  StoreSample(shard0, s0, 0);
  StoreSample(shard0, s0, 2);
  executor_->Start();
  WaitForPoll(0, 2);
  const StudyRecord running = *store_.GetStudy(id_);
  EXPECT_EQ(running.state, StudyState::kRunning);
  EXPECT_EQ(running.samples_done, 2) << "the rows a running shard has stored count at once";
  const std::vector<SampleRow> partial = Rows(store_, id_);
  const std::vector<SampleRow> stored0 = Rows(shard0, s0);
  ASSERT_EQ(partial.size(), 4u);
  for (std::size_t i = 0; i < partial.size(); ++i) {
    EXPECT_TRUE(Fields(partial[i]) == Fields(stored0[i])) << "row " << i;
  }

  // Both shards finish and leave squeue: the study succeeds with every row once.
  StoreSample(shard0, s0, 4);
  shard0.FinishStudy(s0, StudyState::kSucceeded, "", "", NowMs());
  Store shard1(ShardPath(1));
  const std::int64_t s1 = OpenShard(shard1, 1);
  for (std::uint64_t k : {1, 3, 5}) StoreSample(shard1, s1, k);
  shard1.FinishStudy(s1, StudyState::kSucceeded, "", "", NowMs());
  Squeue("");
  for (int i = 0; i < 6000 && !IsTerminal(store_.GetStudy(id_)->state); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const StudyRecord done = *store_.GetStudy(id_);
  ASSERT_EQ(done.state, StudyState::kSucceeded) << done.error_message;
  EXPECT_EQ(done.samples_done, 6);
  std::vector<SampleRow> expected = Rows(shard0, s0);
  for (SampleRow& row : Rows(shard1, s1)) expected.push_back(std::move(row));
  std::sort(expected.begin(), expected.end(), [](const SampleRow& a, const SampleRow& b) {
    return std::tie(a.sample, a.controller) < std::tie(b.sample, b.controller);
  });
  const std::vector<SampleRow> all = Rows(store_, id_);
  ASSERT_EQ(all.size(), expected.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_TRUE(Fields(all[i]) == Fields(expected[i])) << "row " << i;
  }
}

TEST_F(SlurmExecutorTest, ImportsARunningShardInStepsOfOnePercentOfItsSamples) {
  Submit(MassGrid(400));  // 200 samples a shard: a step of 2
  Store shard0(ShardPath(0));
  const std::int64_t s0 = OpenShard(shard0, 0);
  StoreSample(shard0, s0, 0);
  executor_->Start();
  WaitForPoll(0, 1);
  EXPECT_EQ(store_.GetStudy(id_)->samples_done, 0) << "one sample is less than 1 % of 200";
  StoreSample(shard0, s0, 2);
  WaitForPoll(0, 2);
  EXPECT_EQ(store_.GetStudy(id_)->samples_done, 2);

  // Ended (its task no longer listed) with 3 of its 200 samples: failed, the third one imported.
  StoreSample(shard0, s0, 4);
  Squeue("");
  for (int i = 0; i < 6000 && !IsTerminal(store_.GetStudy(id_)->state); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const StudyRecord ended = *store_.GetStudy(id_);
  EXPECT_EQ(ended.state, StudyState::kIncomplete);
  EXPECT_EQ(ended.error_reason, "shards_failed");
  EXPECT_EQ(ended.samples_done, 3);
}

}  // namespace
}  // namespace nonholo

// A database written by the previous release (tests/server/data/previous_release.sql, made by
// make_previous_release.sh with that release's nonholo) opened with today's code: its runs, jobs
// and studies still read and show as that release showed them (previous_release_answers.json:
// every member it answered is answered with the same value; new members may be added), and they
// re-run unchanged (a re-run's metrics equal the stored ones, to the bit).

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/store/sqlite.h"
#include "tests/server/test_server.h"

namespace nonholo {
namespace {

using nlohmann::json;
using testing::ReadText;
using testing::TempDir;
using testing::TestServer;

const std::filesystem::path kData = std::filesystem::path(NONHOLO_SOURCE_DIR) / "tests/server/data";

/// Restores the previous release's dump into a new database file at `db`.
void Restore(const std::filesystem::path& db) {
  Connection c(db.string(), Role::kWriter);
  c.Exec(ReadText(kData / "previous_release.sql").c_str());
}

/// Whether `before` -> `now` is the one change of a value this release makes on purpose: a Wilson
/// interval's end that the previous release left a rounding error away from 0 or 1 (8.7e-19,
/// 5.6e-17, 0.9999999999999999) is now exactly 0 at x = 0 and exactly 1 at x = n.
bool IsExactWilsonEnd(const json& before, const json& now, const std::string& where) {
  if (!before.is_number() || !now.is_number()) return false;
  if (!where.ends_with("/lo") && !where.ends_with("/hi")) return false;
  const double b = before.get<double>(), n = now.get<double>();
  return (n == 0.0 || n == 1.0) && b != n && std::abs(b - n) < 1e-15;
}

/// Appends to `out` every place where `now` does not answer what `before` answered: a member
/// missing or different, an array of another length, another value (numbers compared exactly,
/// but for IsExactWilsonEnd).
void Contains(const json& before, const json& now, const std::string& where,
              std::vector<std::string>* out) {
  if (before.is_object()) {
    if (!now.is_object()) {
      out->push_back(where + ": no longer an object");
      return;
    }
    for (const auto& [key, value] : before.items()) {
      if (!now.contains(key)) {
        out->push_back(where + "/" + key + ": missing");
      } else {
        Contains(value, now.at(key), where + "/" + key, out);
      }
    }
  } else if (before.is_array()) {
    if (!now.is_array() || now.size() != before.size()) {
      out->push_back(where + ": was an array of " + std::to_string(before.size()));
      return;
    }
    for (std::size_t i = 0; i < before.size(); ++i) {
      Contains(before[i], now[i], where + "/" + std::to_string(i), out);
    }
  } else if (before != now && !IsExactWilsonEnd(before, now, where)) {
    out->push_back(where + ": was " + before.dump() + ", now " + now.dump());
  }
}

json Get(TestServer& server, const std::string& path) {
  httplib::Client client = server.Client();
  const httplib::Result res = client.Get(path);
  EXPECT_TRUE(res) << path;
  if (!res) return nullptr;
  EXPECT_EQ(res->status, 200) << path << ": " << res->body;
  return json::parse(res->body);
}

/// Waits for job `job_id` to finish and returns it.
json FinishedJob(TestServer& server, std::int64_t job_id) {
  for (int i = 0; i < 6000; ++i) {
    const json job = Get(server, "/api/jobs/" + std::to_string(job_id));
    if (job.is_null() || job.at("status") == "finished") return job;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ADD_FAILURE() << "job " << job_id << " did not finish";
  return nullptr;
}

class PreviousReleaseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    answers_ = json::parse(ReadText(kData / "previous_release_answers.json"));
    Restore(dir_.path() / "previous.db");
    server_ = std::make_unique<TestServer>(dir_.path() / "previous.db");
  }

  TempDir dir_;
  json answers_;
  std::unique_ptr<TestServer> server_;
};

TEST_F(PreviousReleaseTest, EveryAnswerOfThePreviousReleaseIsGivenAgain) {
  ASSERT_GE(answers_.size(), 10u);
  for (const auto& [path, before] : answers_.items()) {
    std::vector<std::string> differences;
    Contains(before, Get(*server_, path), path, &differences);
    EXPECT_TRUE(differences.empty()) << ::testing::PrintToString(differences);
  }
}

TEST_F(PreviousReleaseTest, StoredRunsReRunToTheSameMetrics) {
  int compared = 0;
  int failed = 0;
  for (const auto& [path, before] : answers_.items()) {
    if (!path.starts_with("/api/runs/") || !before.contains("scenario")) continue;
    if (before.at("status") != "succeeded" && before.at("status") != "failed") continue;
    // The stored scenario, submitted again: the run of the same controller ends the same way.
    httplib::Client client = server_->Client();
    const httplib::Result res =
        client.Post("/api/runs", before.at("scenario").dump(), "application/json");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 202) << res->body;
    const json job = FinishedJob(*server_, json::parse(res->body).at("id").get<std::int64_t>());
    ASSERT_FALSE(job.is_null());
    const int index = before.at("controller_index").get<int>();
    const json rerun = Get(*server_, "/api/runs/" + job.at("run_ids").at(index).dump());
    EXPECT_EQ(rerun.at("status"), before.at("status")) << path;
    EXPECT_EQ(rerun.at("metrics"), before.at("metrics")) << path;
    // The report gains members (Mbar's eigenvalue range and condition number); what it had is
    // the same.
    std::vector<std::string> differences;
    Contains(before.at("assumptions"), rerun.at("assumptions"), path + "/assumptions",
             &differences);
    EXPECT_TRUE(differences.empty()) << ::testing::PrintToString(differences);
    EXPECT_EQ(rerun.at("error"), before.at("error")) << path;
    ++compared;
    failed += before.at("status") == "failed";
  }
  // The paper's two, the figure eight's two, the state bound's two (one failed), the long one.
  EXPECT_EQ(compared, 7);
  EXPECT_EQ(failed, 1);
}

TEST_F(PreviousReleaseTest, StoredStudySamplesReRunToTheSameMetrics) {
  int compared = 0;
  for (const auto& [path, before] : answers_.items()) {
    if (!path.starts_with("/api/studies/") || !path.ends_with("/samples?limit=100")) continue;
    const std::string study = path.substr(0, path.find("/samples"));
    for (const json& row : before.at("samples")) {
      if (row.at("controller") != 0) continue;
      const std::string sample = row.at("sample").dump();
      httplib::Client client = server_->Client();
      const httplib::Result res = client.Post(study + "/samples/" + sample + "/runs");
      ASSERT_TRUE(res);
      ASSERT_EQ(res->status, 202) << res->body;
      const json job = FinishedJob(*server_, json::parse(res->body).at("id").get<std::int64_t>());
      ASSERT_FALSE(job.is_null());
      for (const json& other : before.at("samples")) {
        if (other.at("sample") != row.at("sample")) continue;
        const json run =
            Get(*server_,
                "/api/runs/" + job.at("run_ids").at(other.at("controller").get<int>()).dump());
        EXPECT_EQ(run.at("status"), other.at("status")) << study << " sample " << sample;
        for (const auto& [name, value] : other.at("metrics").items()) {
          const std::size_t dot = name.find('.');
          const json& stored =
              dot == std::string::npos
                  ? run.at("metrics").at(name)
                  : run.at("metrics").at(name.substr(0, dot)).at(name.substr(dot + 1));
          EXPECT_EQ(stored, value) << study << " sample " << sample << " " << name;
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 14);  // (4 grid points + 3 plants) x 2 controllers
}

}  // namespace
}  // namespace nonholo

// The cluster scripts of a sharded study: shell quoting, the Slurm array and merge scripts (their
// syntax checked by bash, the merge script run against a stand-in binary) and the Kubernetes
// manifest (parsed as YAML, its shell commands checked by sh).
#include "server/jobs/cluster_scripts.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace nonholo {
namespace {

namespace fs = std::filesystem;

struct Output {
  int status;
  std::string text;
};

/// Runs a shell command and returns its exit status and standard output (stderr joined).
Output Shell(const std::string& command) {
  Output out{-1, ""};
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return out;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    out.text.append(buffer.data(), n);
  const int status = pclose(pipe);
  out.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

fs::path Write(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

class ClusterScriptsTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(testing::TempDir()) / ("cluster scripts " + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    study_.binary = "/opt/nonholo/bin/nonholo";
    study_.dir = dir_.string();
    study_.study_file = (dir_ / "study.json").string();
    study_.name = "Mass & inertia ±30 %";
    study_.shards = 4;
    study_.threads = 2;
    study_.import_db = (dir_ / "study.db").string();
    study_.sbatch_args = {"--partition=short", "--time=00:30:00"};
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Replaces the binary by a script that prints each of its arguments as "[arg]".
  void UseFakeBinary() {
    study_.binary = (dir_ / "fake nonholo").string();
    Write(study_.binary, "#!/bin/sh\nfor a in \"$@\"; do echo \"[$a]\"; done\n");
    fs::permissions(study_.binary, fs::perms::owner_all);
  }

  fs::path dir_;
  ShardedStudy study_;
};

TEST(ShellQuoteTest, LeavesSafeWordsAndQuotesTheRest) {
  EXPECT_EQ(ShellQuote("/usr/bin/nonholo"), "/usr/bin/nonholo");
  EXPECT_EQ(ShellQuote("--partition=short"), "--partition=short");
  EXPECT_EQ(ShellQuote(""), "''");
  EXPECT_EQ(ShellQuote("a b"), "'a b'");
  EXPECT_EQ(ShellQuote("it's $HOME"), "'it'\\''s $HOME'");
  // The shell gives back exactly the word that was quoted.
  const std::string word = "it's a \"dir\" with $x, `y` and \\z";
  EXPECT_EQ(Shell("printf %s " + ShellQuote(word)).text, word);
}

TEST_F(ClusterScriptsTest, ArrayScriptRunsOneShardPerTaskIntoItsOwnDatabase) {
  const std::string script = SlurmArrayScript(study_);
  EXPECT_EQ(script.rfind("#!/bin/bash\n", 0), 0u);
  EXPECT_NE(script.find("#SBATCH --cpus-per-task=2\n"), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --partition=short\n"), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --time=00:30:00\n"), std::string::npos);
  EXPECT_NE(script.find("--shard \"$SLURM_ARRAY_TASK_ID/4\""), std::string::npos);
  EXPECT_NE(script.find("/shard-\"$SLURM_ARRAY_TASK_ID\".db --threads 2"), std::string::npos);
  const fs::path file = Write(dir_ / "array.sh", script);
  const Output check = Shell("bash -n " + ShellQuote(file.string()));
  EXPECT_EQ(check.status, 0) << check.text;
  // Task 3, with a stand-in binary that prints its arguments.
  UseFakeBinary();
  const fs::path task_file = Write(dir_ / "task.sh", SlurmArrayScript(study_));
  const Output task = Shell("SLURM_ARRAY_TASK_ID=3 bash " + ShellQuote(task_file.string()));
  EXPECT_EQ(task.status, 0) << task.text;
  EXPECT_EQ(task.text, "[study]\n[" + study_.study_file + "]\n[--shard]\n[3/4]\n[--out]\n[" +
                           ShardDatabase(study_, 3) + "]\n[--threads]\n[2]\n");
}

TEST_F(ClusterScriptsTest, MergeScriptImportsEveryShardAndRefusesMissingOnes) {
  UseFakeBinary();
  const fs::path file = Write(dir_ / "merge.sh", SlurmMergeScript(study_));
  const Output check = Shell("bash -n " + ShellQuote(file.string()));
  ASSERT_EQ(check.status, 0) << check.text;

  for (int k : {0, 1, 3}) Write(ShardDatabase(study_, k), "x");
  const Output missing = Shell("bash " + ShellQuote(file.string()));
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.text.find("shard 2 of 4: no database"), std::string::npos) << missing.text;

  Write(ShardDatabase(study_, 2), "x");
  const Output merged = Shell("bash " + ShellQuote(file.string()));
  EXPECT_EQ(merged.status, 0) << merged.text;
  std::string expected = "[import]\n";
  for (int k = 0; k < 4; ++k) expected.append("[").append(ShardDatabase(study_, k)).append("]\n");
  expected += "[--db]\n[" + study_.import_db + "]\n";
  EXPECT_EQ(merged.text, expected);
}

TEST_F(ClusterScriptsTest, KubernetesManifestIsAnIndexedJobAndAMergeJob) {
  const fs::path file =
      Write(dir_ / "manifest.yaml", KubernetesManifest(study_, "nonholo:1", "studies"));
  // Parsed by a real YAML parser; the checks print what they find wrong.
  const std::string check = R"(
import subprocess, sys, yaml
docs = list(yaml.safe_load_all(open(sys.argv[1])))
assert len(docs) == 2, len(docs)
shards, merge = docs
for d in docs:
    assert d["apiVersion"] == "batch/v1" and d["kind"] == "Job", d
    name = d["metadata"]["name"]
    assert len(name) <= 63 and name.replace("-", "").isalnum() and name == name.lower(), name
s = shards["spec"]
assert s["completionMode"] == "Indexed", s
assert s["completions"] == 4 and s["parallelism"] == 4, s
assert s["backoffLimitPerIndex"] >= 0, s
for d in docs:
    pod = d["spec"]["template"]["spec"]
    assert pod["restartPolicy"] == "Never", pod
    c = pod["containers"][0]
    assert c["image"] == "nonholo:1", c
    assert c["volumeMounts"][0]["mountPath"] == sys.argv[2], c
    assert pod["volumes"][0]["persistentVolumeClaim"]["claimName"] == "studies", pod
    assert c["command"][:2] == ["/bin/sh", "-c"], c
    subprocess.run(["sh", "-n", "-c", c["command"][2]], check=True)
cmd = shards["spec"]["template"]["spec"]["containers"][0]["command"][2]
assert '--shard "$JOB_COMPLETION_INDEX/4"' in cmd, cmd
merge_cmd = merge["spec"]["template"]["spec"]["containers"][0]["command"][2]
assert " import " in merge_cmd and "--db" in merge_cmd, merge_cmd
print("ok")
)";
  const fs::path py = Write(dir_ / "check.py", check);
  const Output out = Shell("python3 " + ShellQuote(py.string()) + " " + ShellQuote(file.string()) +
                           " " + ShellQuote(study_.dir));
  EXPECT_EQ(out.status, 0) << out.text;
  EXPECT_EQ(out.text, "ok\n");
}

}  // namespace
}  // namespace nonholo

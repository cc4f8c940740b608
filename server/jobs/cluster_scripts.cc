#include "server/jobs/cluster_scripts.h"

#include <cctype>
#include <filesystem>
#include <sstream>

#include "server/store/store.h"

namespace nonholo {
namespace {

bool IsShellSafe(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 ||
         std::string_view("_@%+=:,./-").find(c) != std::string_view::npos;
}

/// A DNS-1123 label from `name` (lower case letters, digits and '-', at most `max` characters,
/// starting and ending with a letter or digit), as Kubernetes requires of object names.
std::string Dns1123(std::string_view name, std::size_t max) {
  std::string out;
  for (char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) != 0) {
      out += static_cast<char>(std::tolower(u));
    } else if (!out.empty() && out.back() != '-') {
      out += '-';
    }
    if (out.size() == max) break;
  }
  while (!out.empty() && out.back() == '-') out.pop_back();
  return out.empty() ? "study" : out;
}

/// A YAML double-quoted scalar (which would fold a raw line break into a space).
std::string YamlQuote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

/// The shard command of task `index` (a shell expression such as "$SLURM_ARRAY_TASK_ID").
std::string ShardCommand(const ShardedStudy& s, const std::string& index) {
  std::ostringstream cmd;
  cmd << ShellQuote(s.binary) << " study " << ShellQuote(s.study_file) << " --shard \"" << index
      << "/" << s.shards << "\" --out " << ShellQuote(s.dir) << "/shard-\"" << index
      << "\".db --threads " << s.threads;
  if (s.samples > 100000) cmd << " --max-study-samples " << s.samples;
  return cmd.str();
}

/// The import of every shard database, after checking that each one exists.
std::string ImportCommands(const ShardedStudy& s) {
  std::ostringstream out;
  out << "missing=0\n"
      << "for k in $(seq 0 " << s.shards - 1 << "); do\n"
      << "  if [ ! -s " << ShellQuote(s.dir) << "/shard-\"$k\".db ]; then\n"
      << "    echo \"shard $k of " << s.shards << ": no database\" >&2\n"
      << "    missing=1\n"
      << "  fi\n"
      << "done\n"
      << "[ \"$missing\" = 0 ] || exit 1\n"
      << "exec " << ShellQuote(s.binary) << " import";
  for (int k = 0; k < s.shards; ++k) out << ' ' << ShellQuote(ShardDatabase(s, k));
  out << " --db " << ShellQuote(s.import_db) << "\n";
  return out.str();
}

}  // namespace

std::string ShellQuote(std::string_view word) {
  if (!word.empty()) {
    bool safe = true;
    for (char c : word) safe = safe && IsShellSafe(c);
    if (safe) return std::string(word);
  }
  std::string out = "'";
  for (char c : word) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string ShardDatabase(const ShardedStudy& study, int k) {
  return study.dir + "/shard-" + std::to_string(k) + ".db";
}

std::string SlurmArrayScript(const ShardedStudy& s) {
  std::ostringstream out;
  out << "#!/bin/bash\n"
      << "#SBATCH --job-name=" << ShellQuote("nonholo-" + s.name) << "\n"
      << "#SBATCH --output=" << ShellQuote(s.dir + "/shard-%a.log") << "\n"
      << "#SBATCH --cpus-per-task=" << s.threads << "\n";
  for (const std::string& arg : s.sbatch_args) out << "#SBATCH " << arg << "\n";
  out << "# Task K of the array runs the samples k with k mod " << s.shards
      << " = K into its own database.\n"
      << "set -euo pipefail\n"
      << "exec " << ShardCommand(s, "$SLURM_ARRAY_TASK_ID") << "\n";
  return out.str();
}

std::string SlurmMergeScript(const ShardedStudy& s) {
  std::ostringstream out;
  out << "#!/bin/bash\n"
      << "#SBATCH --job-name=" << ShellQuote("nonholo-" + s.name + "-merge") << "\n"
      << "#SBATCH --output=" << ShellQuote(s.dir + "/merge.log") << "\n";
  for (const std::string& arg : s.sbatch_args) out << "#SBATCH " << arg << "\n";
  out << "# Runs after every task of the array succeeded: imports the " << s.shards
      << " shard databases.\n"
      << "set -euo pipefail\n"
      << ImportCommands(s);
  return out.str();
}

std::string KubernetesManifest(const ShardedStudy& s, std::string_view image,
                               std::string_view claim) {
  const std::string name = Dns1123("nonholo-" + s.name, 50);
  // One container spec for both Jobs: the image, the shared volume at the same path as on the
  // submitting machine, and a shell command.
  const auto container = [&](const std::string& command) {
    std::ostringstream c;
    c << "      containers:\n"
      << "        - name: nonholo\n"
      << "          image: " << YamlQuote(image) << "\n"
      << "          command: [\"/bin/sh\", \"-c\", " << YamlQuote(command) << "]\n"
      << "          resources:\n"
      << "            requests:\n"
      << "              cpu: \"" << s.threads << "\"\n"
      << "          volumeMounts:\n"
      << "            - name: study\n"
      << "              mountPath: " << YamlQuote(s.dir) << "\n"
      << "      volumes:\n"
      << "        - name: study\n"
      << "          persistentVolumeClaim:\n"
      << "            claimName: " << YamlQuote(claim) << "\n";
    return c.str();
  };
  std::ostringstream out;
  out << "# Shards: pod K runs the samples k with k mod " << s.shards << " = K.\n"
      << "apiVersion: batch/v1\n"
      << "kind: Job\n"
      << "metadata:\n"
      << "  name: " << name << "-shards\n"
      << "spec:\n"
      << "  completionMode: Indexed\n"
      << "  completions: " << s.shards << "\n"
      << "  parallelism: " << s.shards << "\n"
      << "  backoffLimitPerIndex: 1\n"
      << "  template:\n"
      << "    spec:\n"
      << "      restartPolicy: Never\n"
      << container("exec " + ShardCommand(s, "$JOB_COMPLETION_INDEX")) << "---\n"
      << "# Merge: apply once the shards Job has completed; imports every shard database.\n"
      << "apiVersion: batch/v1\n"
      << "kind: Job\n"
      << "metadata:\n"
      << "  name: " << name << "-merge\n"
      << "spec:\n"
      << "  backoffLimit: 0\n"
      << "  template:\n"
      << "    spec:\n"
      << "      restartPolicy: Never\n"
      << container(ImportCommands(s));
  return out.str();
}

ShardProgress ReadShard(const ShardedStudy& study, int k, const std::string& document) {
  ShardProgress p;
  p.index = k;
  p.samples = study.samples > k ? (study.samples - k + study.shards - 1) / study.shards : 0;
  const std::string path = ShardDatabase(study, k);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return p;
  Store store(path);
  StudyQuery query;
  query.limit = 2;
  const std::vector<StudyRecord> found = store.ListStudies(query);
  if (found.empty()) return p;
  const StudyRecord& r = found.front();
  if (found.size() > 1 || r.document != document || r.shard_index != k ||
      r.shard_count != study.shards) {
    p.problem = path + " holds another study or shard";
    return p;
  }
  p.samples_done = r.samples_done;
  p.study_id = r.id;
  p.complete = r.state == StudyState::kSucceeded && r.samples_done == p.samples;
  return p;
}

std::string ToString(ShardState state) {
  switch (state) {
    case ShardState::kPending:
      return "pending";
    case ShardState::kRunning:
      return "running";
    case ShardState::kCompleted:
      return "completed";
    case ShardState::kFailed:
      return "failed";
  }
  return "failed";
}

ShardState StateOfShard(const std::string& task_state, const ShardProgress& progress) {
  if (task_state == "RUNNING" || task_state == "COMPLETING" || task_state == "CONFIGURING" ||
      task_state == "STAGE_OUT") {
    return ShardState::kRunning;
  }
  if (task_state == "PENDING" || task_state == "REQUEUED" || task_state == "REQUEUE_HOLD" ||
      task_state == "REQUEUE_FED" || task_state == "RESIZING" || task_state == "SUSPENDED" ||
      task_state == "STOPPED" || task_state == "SIGNALING" || task_state == "RESV_DEL_HOLD") {
    return ShardState::kPending;
  }
  // Ended (COMPLETED, FAILED, CANCELLED, TIMEOUT, ... or no longer listed): the database decides.
  return progress.complete ? ShardState::kCompleted : ShardState::kFailed;
}

}  // namespace nonholo

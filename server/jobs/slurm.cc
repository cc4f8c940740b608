#include "server/jobs/slurm.h"

#include <fcntl.h>
#include <poll.h>
#include <pwd.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

extern char** environ;

namespace nonholo {
namespace {

/// A pipe whose ends are closed when it goes away.
struct Pipe {
  std::array<int, 2> fd{-1, -1};
  Pipe() {
    if (pipe2(fd.data(), O_CLOEXEC) != 0) throw SlurmError("pipe failed");
  }
  ~Pipe() {
    for (int f : fd)
      if (f >= 0) close(f);
  }
  void CloseWrite() {
    close(fd[1]);
    fd[1] = -1;
  }
  Pipe(const Pipe&) = delete;
  Pipe& operator=(const Pipe&) = delete;
};

std::string Trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

/// The command line for messages: "sbatch --parsable x.sh".
std::string Describe(const std::vector<std::string>& argv) {
  std::string s;
  for (const std::string& a : argv) s += (s.empty() ? "" : " ") + a;
  return s;
}

std::string Failure(const std::vector<std::string>& argv, const CommandOutput& out) {
  if (out.status < 0) return argv[0] + " could not be started (is Slurm's client installed?)";
  return Describe(argv) + " failed (exit status " + std::to_string(out.status) +
         "): " + Trim(out.err.empty() ? out.out : out.err);
}

}  // namespace

CommandOutput RunCommand(const std::vector<std::string>& argv) {
  CommandOutput result;
  Pipe out, err;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out.fd[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err.fd[1], STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  out.CloseWrite();
  err.CloseWrite();
  if (spawned != 0) return result;
  // Both outputs are read as they come, so that neither pipe fills up and blocks the command.
  std::array<pollfd, 2> fds{pollfd{out.fd[0], POLLIN, 0}, pollfd{err.fd[0], POLLIN, 0}};
  std::array<std::string*, 2> texts{&result.out, &result.err};
  int open_fds = 2;
  std::array<char, 4096> buffer{};
  while (open_fds > 0) {
    if (poll(fds.data(), fds.size(), -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (std::size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) continue;
      const ssize_t n = read(fds[i].fd, buffer.data(), buffer.size());
      if (n > 0) {
        texts[i]->append(buffer.data(), static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

std::string Slurm::Submit(const std::vector<std::string>& args, const std::string& script) const {
  std::vector<std::string> argv{"sbatch", "--parsable"};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back(script);
  const CommandOutput out = RunCommand(argv);
  // --parsable prints "ID" or "ID;CLUSTER".
  const std::string line = Trim(out.out.substr(0, out.out.find('\n')));
  const std::string id = line.substr(0, line.find(';'));
  if (out.status != 0 || id.empty() ||
      !std::all_of(id.begin(), id.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    throw SlurmError(Failure(argv, out));
  }
  return id;
}

std::vector<SlurmTask> Slurm::Tasks(const std::vector<std::string>& job_ids) const {
  std::vector<SlurmTask> tasks;
  if (job_ids.empty()) return tasks;
  // Listing the user's jobs (not `-j IDS`, which fails once a job is forgotten) and keeping ours.
  const passwd* user = getpwuid(getuid());
  const std::vector<std::string> argv{"squeue", "--noheader", "--array",
                                      "--user=" + std::string(user ? user->pw_name : ""),
                                      "--format=%F|%K|%T"};
  const CommandOutput out = RunCommand(argv);
  if (out.status != 0) throw SlurmError(Failure(argv, out));
  std::istringstream lines(out.out);
  std::string line;
  while (std::getline(lines, line)) {
    const std::size_t a = line.find('|');
    const std::size_t b = line.find('|', a == std::string::npos ? a : a + 1);
    if (b == std::string::npos) continue;
    SlurmTask task{line.substr(0, a), std::nullopt, Trim(line.substr(b + 1))};
    if (std::find(job_ids.begin(), job_ids.end(), task.job_id) == job_ids.end()) continue;
    const std::vector<int> indices = ParseArrayIndices(line.substr(a + 1, b - a - 1));
    if (indices.empty()) tasks.push_back(task);
    for (int k : indices) {
      task.index = k;
      tasks.push_back(task);
    }
  }
  return tasks;
}

void Slurm::Cancel(const std::vector<std::string>& ids) const {
  if (ids.empty()) return;
  std::vector<std::string> argv{"scancel"};
  argv.insert(argv.end(), ids.begin(), ids.end());
  const CommandOutput out = RunCommand(argv);
  if (out.status != 0) throw SlurmError(Failure(argv, out));
}

std::vector<Submission> ReadSubmissions(const std::string& dir) {
  std::vector<Submission> out;
  std::ifstream in(dir + "/jobs");
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t a = line.find('|');
    const std::size_t b = line.find('|', a == std::string::npos ? a : a + 1);
    if (b == std::string::npos) continue;
    out.push_back(
        {line.substr(0, a), ParseArrayIndices(line.substr(a + 1, b - a - 1)), line.substr(b + 1)});
  }
  return out;
}

void RecordSubmission(const std::string& dir, const Submission& s) {
  std::ofstream out(dir + "/jobs", std::ios::app);
  out << s.array << '|' << JoinIndices(s.shards) << '|' << s.merge << '\n';
  if (!out) throw SlurmError("cannot write " + dir + "/jobs");
}

std::vector<std::string> JobIds(const std::vector<Submission>& submissions) {
  std::vector<std::string> ids;
  for (const Submission& s : submissions) {
    if (!s.array.empty()) ids.push_back(s.array);
    if (!s.merge.empty()) ids.push_back(s.merge);
  }
  return ids;
}

std::string JoinIndices(const std::vector<int>& indices) {
  std::string s;
  for (int k : indices) {
    if (!s.empty()) s += ',';
    s += std::to_string(k);
  }
  return s;
}

std::string TaskState(const std::vector<Submission>& submissions,
                      const std::vector<SlurmTask>& tasks, int k) {
  const Submission* latest = nullptr;
  for (const Submission& sub : submissions) {
    if (std::find(sub.shards.begin(), sub.shards.end(), k) != sub.shards.end()) latest = &sub;
  }
  if (latest == nullptr) return "";
  for (const SlurmTask& t : tasks) {
    if (t.job_id == latest->array && t.index == k) return t.state;
  }
  return "";
}

std::vector<int> ParseArrayIndices(const std::string& field) {
  std::string f = field.substr(0, field.find('%'));  // "%2": the limit of running tasks
  f.erase(std::remove_if(f.begin(), f.end(), [](char c) { return c == '[' || c == ']'; }), f.end());
  std::vector<int> indices;
  std::istringstream parts(f);
  std::string part;
  while (std::getline(parts, part, ',')) {
    char* end = nullptr;
    const long first = std::strtol(part.c_str(), &end, 10);
    if (end == part.c_str()) return {};  // "N/A": not an array task
    long last = first;
    if (*end == '-') last = std::strtol(end + 1, &end, 10);
    for (long k = first; k <= last && k - first < 1000000; ++k)
      indices.push_back(static_cast<int>(k));
  }
  return indices;
}

}  // namespace nonholo

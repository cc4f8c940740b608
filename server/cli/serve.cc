// `nonholo serve`: parses the flags and wires the store, the run service and the HTTP server.
#include <pthread.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "server/cli/commands.h"
#include "server/cli/data_dirs.h"
#include "server/cli/terminal.h"
#include "server/http/http_server.h"
#include "server/http/static_files.h"
#include "server/jobs/run_service.h"
#include "server/jobs/slurm_executor.h"
#include "server/jobs/study_service.h"
#include "server/store/store.h"

namespace nonholo {
namespace {

constexpr const char* kServeUsage =
    "usage: nonholo serve [options]\n"
    "\n"
    "Serves the dashboard and the REST API; runs submitted scenarios and studies as background\n"
    "jobs and stores everything in SQLite. Ctrl-C or SIGTERM stop it: running runs are recorded\n"
    "as interrupted, queued runs and running studies resume on the next start.\n"
    "\n"
    "options:\n"
    "  --host ADDR           address to bind (default 127.0.0.1; any other needs a token)\n"
    "  --port N              port (default 8080; 0 picks a free one)\n"
    "  --db FILE             SQLite database, created on first start (default data/nonholo.db)\n"
    "  --workers N           simulation threads (default: the number of cores)\n"
    "  --web DIR             dashboard files (default web)\n"
    "  --presets DIR         scenario presets (default data/presets)\n"
    "  --study-presets DIR   study presets (default data/studies)\n"
    "  --plants DIR          plant descriptions, NAME.json each, for /api/plants and for a\n"
    "                        scenario's plant.model by name (default data/plants of the\n"
    "                        working directory, else data/plants beside the executable's\n"
    "                        folder)\n"
    "  --token TOKEN         bearer token for POST and DELETE (default $NONHOLO_TOKEN)\n"
    "  --quiet               no request log on stderr\n"
    "  --max-duration S      longest simulated duration accepted (default 600 s)\n"
    "  --max-samples N       most recorded samples per run (default 2000000)\n"
    "  --max-metric-samples N most metric grid points per run (default 20000000)\n"
    "  --max-wall-time S     largest simulation.wall_time_limit accepted (default 600 s)\n"
    "  --max-rhs-evals N     largest simulation.max_rhs_evals accepted (default 5e8)\n"
    "  --max-queue N         most queued runs (default 1000)\n"
    "  --max-study-samples N most samples of one study (default 100000)\n"
    "  --max-body BYTES      largest request body (default 1048576)\n"
    "  --max-attempts N      starts of a run before a restart marks it interrupted (default 2)\n"
    "  --http-threads N      HTTP threads, one per open connection (default 32)\n"
    "  --wait-timeout S      longest POST /api/runs?wait=true (default 300 s)\n"
    "  --executor E          where studies run: local (the workers, default) or slurm (an\n"
    "                        array job per study; runs stay local)\n"
    "  --slurm-dir DIR       with slurm: the directory shared with the nodes (required)\n"
    "  --slurm-shards N      with slurm: array tasks per study (default 8)\n"
    "  --sbatch-arg ARG      with slurm: an sbatch option for the array jobs (repeatable)\n";

struct ServeConfig {
  std::string db = "data/nonholo.db";
  ServiceOptions service;
  StudyServiceOptions studies;
  HttpOptions http;
  std::string executor = "local";
  SlurmExecutorOptions slurm;
};

/// Parses a number flag value; throws std::invalid_argument naming the flag.
double Number(const std::string& flag, const std::string& value, double min, double max) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != value.size() || !(v >= min && v <= max)) {
    throw std::invalid_argument(flag + " needs a number from " + std::to_string(min) + " to " +
                                std::to_string(max) + ", not '" + value + "'");
  }
  return v;
}

int Integer(const std::string& flag, const std::string& value, int min, int max) {
  const double v = Number(flag, value, min, max);
  if (v != static_cast<int>(v)) throw std::invalid_argument(flag + " needs an integer");
  return static_cast<int>(v);
}

/// Fills `config` from the arguments; returns false after printing the usage for --help.
bool ParseFlags(int argc, char** argv, ServeConfig& config) {
  const unsigned cores = std::thread::hardware_concurrency();
  config.service.workers = cores > 0 ? static_cast<int>(cores) : 2;
  if (const char* token = std::getenv("NONHOLO_TOKEN")) config.http.token = token;
  config.http.plants_dir = DefaultDataDir("plants");
  for (int i = 1; i < argc; ++i) {
    std::string flag = argv[i];
    std::optional<std::string> inline_value;
    if (const std::size_t eq = flag.find('='); flag.starts_with("--") && eq != std::string::npos) {
      inline_value = flag.substr(eq + 1);
      flag = flag.substr(0, eq);
    }
    if (flag == "--help" || flag == "-h") {
      std::fputs(kServeUsage, stdout);
      return false;
    }
    if (flag == "--quiet") {
      config.http.log_requests = false;
      continue;
    }
    const auto value = [&]() -> std::string {
      if (inline_value) return *inline_value;
      if (i + 1 >= argc) throw std::invalid_argument(flag + " needs a value");
      return argv[++i];
    };
    if (flag == "--host") {
      config.http.host = value();
    } else if (flag == "--port") {
      config.http.port = Integer(flag, value(), 0, 65535);
    } else if (flag == "--db") {
      config.db = value();
    } else if (flag == "--workers") {
      config.service.workers = Integer(flag, value(), 1, 256);
    } else if (flag == "--web") {
      config.http.web_dir = value();
    } else if (flag == "--presets") {
      config.http.presets_dir = value();
    } else if (flag == "--study-presets") {
      config.http.study_presets_dir = value();
    } else if (flag == "--plants") {
      config.http.plants_dir = value();
    } else if (flag == "--max-study-samples") {
      config.studies.max_samples = static_cast<std::uint64_t>(Integer(flag, value(), 1, 1e9));
    } else if (flag == "--token") {
      config.http.token = value();
    } else if (flag == "--max-duration") {
      config.service.limits.max_duration = Number(flag, value(), 0.001, 1e7);
    } else if (flag == "--max-samples") {
      config.service.limits.max_samples = Number(flag, value(), 2, 1e9);
    } else if (flag == "--max-metric-samples") {
      config.service.limits.max_metric_samples = Number(flag, value(), 2, 1e8);
    } else if (flag == "--max-wall-time") {
      config.service.limits.max_wall_time = Number(flag, value(), 0.001, 1e7);
    } else if (flag == "--max-rhs-evals") {
      config.service.limits.max_rhs_evals = Number(flag, value(), 1, 1e18);
    } else if (flag == "--max-queue") {
      config.service.limits.max_queue = static_cast<std::size_t>(Integer(flag, value(), 1, 1e8));
    } else if (flag == "--max-body") {
      config.http.max_body = static_cast<std::size_t>(Integer(flag, value(), 1024, 1 << 30));
    } else if (flag == "--max-attempts") {
      config.service.limits.max_attempts = Integer(flag, value(), 1, 100);
      config.studies.max_attempts = config.service.limits.max_attempts;
    } else if (flag == "--http-threads") {
      config.http.threads = Integer(flag, value(), 4, 1024);
    } else if (flag == "--wait-timeout") {
      config.http.wait_timeout = std::chrono::milliseconds(
          static_cast<long long>(Number(flag, value(), 0.001, 86400) * 1000));
    } else if (flag == "--executor") {
      config.executor = value();
      if (config.executor != "local" && config.executor != "slurm") {
        throw std::invalid_argument("--executor is local or slurm, not '" + config.executor + "'");
      }
    } else if (flag == "--slurm-dir") {
      config.slurm.dir = value();
    } else if (flag == "--slurm-shards") {
      config.slurm.shards = Integer(flag, value(), 1, 100000);
    } else if (flag == "--sbatch-arg") {
      config.slurm.sbatch_args.push_back(value());
    } else {
      throw std::invalid_argument("unknown option '" + flag + "'");
    }
  }
  if (config.executor == "slurm" && config.slurm.dir.empty()) {
    throw std::invalid_argument("--executor slurm needs --slurm-dir DIR (shared with the nodes)");
  }
  return true;
}

std::string Url(const std::string& host, int port) {
  const std::string h = host.find(':') != std::string::npos ? "[" + host + "]" : host;
  return "http://" + h + ":" + std::to_string(port) + "/";
}

}  // namespace

int RunServeCommand(int argc, char** argv) {
  ServeConfig config;
  try {
    if (!ParseFlags(argc, argv, config)) return 0;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "nonholo serve: %s\n%s", e.what(), SeeHelp("serve").c_str());
    return 2;
  }

  // SIGINT and SIGTERM are taken by one thread (sigwait); every other thread blocks them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  try {
    const std::filesystem::path parent = std::filesystem::path(config.db).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    Store store(config.db);
    RunService service(store, config.service);
    std::optional<SlurmExecutor> slurm;
    if (config.executor == "slurm") {
      slurm.emplace(store, config.slurm);
      config.studies.executor = &*slurm;
    }
    StudyService studies(store, service, config.studies);
    HttpServer http(service, studies, store, config.http);
    const int port = http.Bind();
    const StartReport start = service.Start();
    if (!start.recovery.requeued.empty() || !start.recovery.interrupted.empty()) {
      std::fprintf(stderr,
                   "nonholo: recovered runs left running: %zu re-queued, %zu marked interrupted\n",
                   start.recovery.requeued.size(), start.recovery.interrupted.size());
    }
    const StudyRecoveryReport resumed = studies.Start();
    if (!resumed.requeued.empty() || !resumed.interrupted.empty()) {
      std::fprintf(stderr,
                   "nonholo: recovered studies left running: %zu resumed, %zu marked "
                   "interrupted\n",
                   resumed.requeued.size(), resumed.interrupted.size());
    }
    std::printf("nonholo: serving %s (database %s, %d workers, %zu runs queued%s); Ctrl-C stops\n",
                Url(config.http.host, port).c_str(), config.db.c_str(), service.workers(),
                start.queued, slurm ? (", studies on Slurm in " + config.slurm.dir).c_str() : "");
    std::fflush(stdout);
    if (std::optional<std::string> uplot = MissingUplot(config.http.web_dir)) {
      std::fprintf(stderr, "nonholo serve: warning: %s\n", uplot->c_str());
    }

    std::atomic<bool> listen_returned{false};
    std::thread waiter([&] {
      int sig = 0;
      sigwait(&signals, &sig);
      std::fprintf(stderr, "nonholo: stopping (%s)\n", strsignal(sig));
      service.Shutdown();  // running runs become interrupted, running studies queued again;
                           // ?wait=true requests return
      // A signal taken during start-up comes before Listen() runs, when Stop() does nothing:
      // repeat it until Listen() has returned.
      while (!listen_returned.load()) {
        http.Stop();
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
    const bool served = http.Listen();
    listen_returned = true;
    if (!served) {
      std::fprintf(stderr, "nonholo serve: the server stopped unexpectedly\n");
      pthread_kill(waiter.native_handle(), SIGTERM);
    }
    waiter.join();
    service.Shutdown();
    std::fprintf(stderr, "nonholo: stopped\n");
    return served ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nonholo serve: %s\n", e.what());
    return 1;
  }
}

}  // namespace nonholo

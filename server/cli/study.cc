// `nonholo study`: runs a study file headless into a study database (the server's schema) and
// prints the statistics summary.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>

#include "engine/format.h"
#include "server/cli/commands.h"
#include "server/cli/data_dirs.h"
#include "server/cli/study_cluster.h"
#include "server/cli/terminal.h"
#include "server/jobs/run_service.h"
#include "server/jobs/study_service.h"
#include "server/json/preset_files.h"
#include "server/json/study_json.h"
#include "server/store/store.h"

namespace nonholo {
namespace {

constexpr const char* kUsage =
    "usage: nonholo study FILE [--shard K/N] [--out FILE.db] [--csv FILE] [--threads T]\n"
    "                          [--presets DIR] [--max-study-samples N]\n"
    "       nonholo study FILE --slurm --shards N [--dir DIR] [--sbatch-arg ARG]... [--db DB]\n"
    "                          [--threads T] [--binary PATH] [--print-sbatch] [--resume]\n"
    "                          [--wait] [--status]\n"
    "       nonholo study FILE --k8s-manifest --shards N --image IMAGE [--claim NAME] [--dir DIR]\n"
    "\n"
    "Runs the study document FILE (\"-\" reads standard input): every controller of its base on\n"
    "each of its samples, on T threads, storing one row per sample and controller in a SQLite\n"
    "database with the server's schema. Shows a progress bar on stderr, then prints per\n"
    "controller the failure rate and the median and p95 of each Table I norm, and the paired\n"
    "win rates.\n"
    "\n"
    "options:\n"
    "  --shard K/N            run only the samples k with k mod N = K (0 <= K < N); the N shard\n"
    "                         databases together hold the rows of the whole study\n"
    "  --out FILE.db          the study database (default: a temporary one, removed at exit);\n"
    "                         running the same command again resumes a stopped study, and\n"
    "                         `nonholo import` merges shard databases\n"
    "  --csv FILE             write every row (header, one line per sample and controller)\n"
    "  --threads T            simulation threads (default: the number of cores)\n"
    "  --presets DIR          scenario presets for a base {\"preset\": NAME} (default: the\n"
    "                         first that has it of data/presets, presets beside FILE and\n"
    "                         beside FILE's folder (data/studies/x.json -> data/presets), and\n"
    "                         data/presets beside the executable's folder)\n"
    "  --max-study-samples N  most samples of the study (default 100000)\n"
    "  -h, --help             show this help\n"
    "\n"
    "on a cluster (every shard on T threads, default 1; DIR must be shared by the nodes):\n"
    "  --slurm                submit a Slurm array job of N tasks, task K running\n"
    "                         `nonholo study DIR/study.json --shard K/N --out DIR/shard-K.db`,\n"
    "                         and a merge job (--dependency=afterok) importing the shards into\n"
    "                         DB (default DIR/study.db); prints the job ids\n"
    "  --shards N             the number of shards (array tasks, pods)\n"
    "  --dir DIR              the shared directory (default ./nonholo-NAME)\n"
    "  --sbatch-arg ARG       an sbatch option for both jobs, e.g. --sbatch-arg=--partition=long\n"
    "  --db DB                where the merge job imports the shards (e.g. the server's)\n"
    "  --binary PATH          nonholo as the nodes see it (default: this executable; with\n"
    "                         --k8s-manifest: nonholo in the image's PATH)\n"
    "  --print-sbatch         print the two job scripts and submit nothing\n"
    "  --resume               resubmit only the shards whose samples are missing (after the\n"
    "                         earlier jobs ended), then the merge\n"
    "  --wait                 follow the jobs until they end (those just submitted; with\n"
    "                         --status those submitted before), then report as --status does\n"
    "  --status               each shard's state (pending, running, completed, failed), judged\n"
    "                         by its database; exit status 0 once the merged study is complete\n"
    "  --k8s-manifest         print a Kubernetes Indexed Job (and its merge Job) doing the same\n"
    "                         with DIR on the PersistentVolumeClaim NAME (default\n"
    "                         nonholo-studies) in container image IMAGE\n"
    "\n"
    "A described plant's \"model\": \"NAME\" is NAME.json of the first plants folder that has it,\n"
    "looked for as the presets are (data/plants, plants beside FILE and beside its folder,\n"
    "data/plants beside the executable's folder).\n"
    "\n"
    "Ctrl-C stops after the current samples, which are kept: the same command resumes. Exit\n"
    "status: 0 when the study ran (its runs may have failed: see the failure rates), 1 when it\n"
    "could not run or was stopped, 2 for invalid input or usage.\n";

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

struct Options {
  std::string file;
  StudyShard shard;
  std::optional<std::string> out;
  std::optional<std::string> csv;
  int threads = 0;
  std::optional<std::string> presets;  ///< --presets; empty: PresetDirs' defaults
  std::uint64_t max_samples = 100000;
  bool threads_given = false;
  ClusterOptions cluster;
};

/// Where a base {"preset": NAME} is looked for: --presets alone when given, else DataDirs.
std::vector<std::string> PresetDirs(const Options& o) {
  if (o.presets) return {*o.presets};
  return DataDirs("presets", o.file);
}

/// The whole number `text` in [min, max], or nothing.
std::optional<long long> Whole(const std::string& text, long long min, long long max) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0 || v < min || v > max) return std::nullopt;
  return v;
}

std::optional<Options> ParseArguments(int argc, char** argv, bool* help) {
  Options o;
  const unsigned cores = std::thread::hardware_concurrency();
  o.threads = cores > 0 ? static_cast<int>(cores) : 2;
  bool have_file = false;
  const auto fail = [](const std::string& message) {
    std::fprintf(stderr, "nonholo study: %s\n", message.c_str());
    return std::nullopt;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      *help = true;
      return o;
    }
    const bool takes_value = arg == "--shard" || arg == "--out" || arg == "--csv" ||
                             arg == "--threads" || arg == "--presets" ||
                             arg == "--max-study-samples" || arg == "--shards" ||
                             arg == "--sbatch-arg" || arg == "--dir" || arg == "--db" ||
                             arg == "--binary" || arg == "--image" || arg == "--claim";
    if (takes_value && i + 1 >= argc) return fail(arg + " needs a value");
    ClusterOptions& c = o.cluster;
    if (arg == "--slurm" || arg == "--k8s-manifest") {
      const auto mode =
          arg == "--slurm" ? ClusterOptions::Mode::kSlurm : ClusterOptions::Mode::kKubernetes;
      if (c.mode != ClusterOptions::Mode::kLocal && c.mode != mode) {
        return fail("--slurm and --k8s-manifest exclude each other");
      }
      c.mode = mode;
    } else if (arg == "--shards") {
      const std::optional<long long> n = Whole(argv[++i], 1, 100000);
      if (!n) return fail("--shards needs a whole number from 1 to 100000");
      c.shards = static_cast<int>(*n);
    } else if (arg == "--sbatch-arg") {
      c.sbatch_args.push_back(argv[++i]);
    } else if (arg == "--dir") {
      c.dir = argv[++i];
    } else if (arg == "--db") {
      c.db = argv[++i];
    } else if (arg == "--binary") {
      c.binary = argv[++i];
    } else if (arg == "--image") {
      c.image = argv[++i];
    } else if (arg == "--claim") {
      c.claim = argv[++i];
    } else if (arg == "--print-sbatch") {
      c.print = true;
    } else if (arg == "--resume") {
      c.resume = true;
    } else if (arg == "--wait") {
      c.wait = true;
    } else if (arg == "--status") {
      c.status = true;
    } else if (arg == "--shard") {
      const std::string v = argv[++i];
      const std::size_t slash = v.find('/');
      const std::optional<long long> n =
          slash == std::string::npos ? std::nullopt : Whole(v.substr(slash + 1), 1, 1000000);
      const std::optional<long long> k =
          n ? Whole(v.substr(0, slash), 0, *n - 1) : std::optional<long long>();
      if (!k) return fail("--shard needs K/N with 0 <= K < N, not '" + v + "'");
      o.shard = {*k, *n};
    } else if (arg == "--out") {
      o.out = argv[++i];
    } else if (arg == "--csv") {
      o.csv = argv[++i];
    } else if (arg == "--threads") {
      const std::optional<long long> t = Whole(argv[++i], 1, 256);
      if (!t) return fail("--threads needs a whole number from 1 to 256");
      o.threads = static_cast<int>(*t);
      o.threads_given = true;
    } else if (arg == "--presets") {
      o.presets = std::string(argv[++i]);
    } else if (arg == "--max-study-samples") {
      const std::optional<long long> n = Whole(argv[++i], 1, 1000000000);
      if (!n) return fail("--max-study-samples needs a whole number from 1 to 1000000000");
      o.max_samples = static_cast<std::uint64_t>(*n);
    } else if (arg.size() > 1 && arg[0] == '-') {
      return fail("unknown option '" + arg + "'");
    } else if (have_file) {
      return fail("more than one FILE ('" + arg + "')");
    } else {
      o.file = arg;
      have_file = true;
    }
  }
  if (!have_file) return fail("missing FILE");
  const ClusterOptions& c = o.cluster;
  if (c.mode == ClusterOptions::Mode::kLocal) {
    if (c.shards > 0 || !c.sbatch_args.empty() || !c.dir.empty() || !c.db.empty() ||
        !c.binary.empty() || !c.image.empty() || c.print || c.resume || c.wait || c.status) {
      return fail(
          "--shards, --dir, --db, --sbatch-arg, --binary, --image, --print-sbatch, "
          "--resume, --wait and --status go with --slurm or --k8s-manifest");
    }
    return o;
  }
  if (c.shards == 0) return fail("--slurm and --k8s-manifest need --shards N");
  if (o.shard.count > 1 || o.out || o.csv) {
    return fail("--shard, --out and --csv are for one machine; the cluster shards by --shards");
  }
  if (c.mode == ClusterOptions::Mode::kKubernetes && c.image.empty()) {
    return fail("--k8s-manifest needs --image IMAGE");
  }
  if (c.mode == ClusterOptions::Mode::kKubernetes &&
      (c.print || c.resume || c.wait || c.status || !c.sbatch_args.empty() || !c.db.empty())) {
    return fail(
        "--k8s-manifest prints a manifest; --print-sbatch, --resume, --wait, --status, "
        "--sbatch-arg and --db are Slurm's");
  }
  if (!o.threads_given) o.threads = 1;
  return o;
}

/// A directory removed with everything in it at exit (the default study database's).
class ScratchDir {
 public:
  ScratchDir() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "nonholo-study-XXXXXX").string();
    if (mkdtemp(pattern.data())) path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string Percent(const std::optional<double>& p) {
  if (!p) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f %%", 100.0 * *p);
  return buffer;
}

std::string Interval(const Proportion& p) {
  if (!p.interval) return "";
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, " [%.1f, %.1f]", 100.0 * p.interval->low,
                100.0 * p.interval->high);
  return buffer;
}

std::string Number(const std::optional<double>& v) {
  if (!v) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f", *v);
  return buffer;
}

/// A metric's median / p95 as the summary prints it: a settling time that a run never reached
/// is +infinity, printed as "not settled within T (n of N)" rather than as a number or as none.
std::string MedianAndP95(const MetricSummary& m, double horizon) {
  if (m.n_infinite > 0 && m.p95 && std::isinf(*m.p95)) {
    const std::string when = (m.median && std::isinf(*m.median) ? "" : Number(m.median) + " / ");
    return when + "not settled within " + FormatNumber(horizon) + " s (" +
           std::to_string(m.n_infinite) + " of " + std::to_string(m.n) + ")";
  }
  return Number(m.median) + " / " + Number(m.p95);
}

/// The summary, within 80 columns: per controller the failure rate and median / p95 of the
/// summarised metrics; the paired win rates of each pair on them.
void PrintSummary(const StudyRecord& record, const Study& study, const StudyReport& report) {
  const StudyStatistics& st = report.statistics;
  std::printf("study %s: %lld samples x %zu controllers, design %s%s\n", record.name.c_str(),
              static_cast<long long>(report.samples_done), study.base.controllers.size(),
              record.design.c_str(),
              record.shard_count > 1 ? (" (shard " + std::to_string(record.shard_index) + "/" +
                                        std::to_string(record.shard_count) + ")")
                                           .c_str()
                                     : "");
  for (std::size_t c = 0; c < st.controllers.size(); ++c) {
    const ControllerStatistics& cs = st.controllers[c];
    std::printf("\n%s: failed [95 %% CI] %s of %zu runs\n", study.base.controllers[c].label.c_str(),
                (Percent(cs.failure_rate.rate) + Interval(cs.failure_rate)).c_str(), cs.n);
    for (const auto& [reason, n] : cs.failed_by_reason) {
      std::printf("  %zu failed: %s\n", n, ToString(reason).c_str());
    }
    if (cs.assumption2) {
      std::printf("  Assumption 2 (|T| <= Tbar) held in %s of the runs\n",
                  Percent(cs.assumption2->rate).c_str());
    }
    std::printf("  %-20s median / p95\n", "");
    for (std::size_t i = 0; i < st.metrics.size(); ++i) {
      std::printf("  %-20s %s\n", std::string(SampleMetrics()[st.metrics[i]].name).c_str(),
                  MedianAndP95(cs.metrics[i], study.base.simulation.duration).c_str());
    }
  }
  for (const PairStatistics& pair : st.pairs) {
    std::printf(
        "\n%s beats %s\n(lower value; a failed run loses; equal values, two failed runs "
        "or two runs\nthat never settled are ties) [95 %% CI]:\n",
        study.base.controllers[pair.a].label.c_str(), study.base.controllers[pair.b].label.c_str());
    for (std::size_t i = 0; i < st.metrics.size(); ++i) {
      const PairedMetric& pm = pair.metrics[i];
      std::printf("  %-18s %s%s of %zu (%zu ties), median ratio %s\n",
                  std::string(SampleMetrics()[st.metrics[i]].name).c_str(),
                  Percent(pm.win_rate.rate).c_str(), Interval(pm.win_rate).c_str(), pm.n, pm.ties,
                  Number(pm.median_ratio).c_str());
    }
  }
}

/// A tuning's result: per controller its best gains beside the starting ones and its best J.
void PrintTuning(const Study& study, const StudyReport& report) {
  const Optimization& o = study.design.optimize;
  std::printf("\ntuning: %s, %lld evaluations per controller, seed %llu, J = %s of",
              o.algorithm.c_str(), static_cast<long long>(o.evaluations),
              static_cast<unsigned long long>(study.design.seed), o.aggregate.c_str());
  for (std::size_t t = 0; t < o.objective.size(); ++t) {
    std::printf("%s %s %s", t ? " +" : "", Number(o.objective[t].weight).c_str(),
                o.objective[t].metric.c_str());
  }
  std::printf("\n");
  for (std::size_t c = 0; c < report.tuning.size(); ++c) {
    const TuningSeries& t = report.tuning[c];
    std::printf(
        "%-28s best J %s (evaluation %s)\n", study.base.controllers[c].label.c_str(),
        Number(std::isfinite(t.best_objective) ? std::optional(t.best_objective) : std::nullopt)
            .c_str(),
        t.best_evaluation ? std::to_string(*t.best_evaluation).c_str() : "-");
    for (std::size_t i = 0; i < t.parameters.size() && i < t.best_gains.size(); ++i) {
      std::printf("  %-24s %12s -> %s\n", study.parameters[t.parameters[i]].pointer.c_str(),
                  FormatNumber(t.start_gains[i]).c_str(), FormatNumber(t.best_gains[i]).c_str());
    }
  }
}

bool WriteCsv(Store& store, std::int64_t id, const Study& study, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  out << StudyCsvHeader(study);
  StudyRowQuery query;
  query.study_id = id;
  std::string line;
  store.ForEachStudyRow(query, [&](const SampleRow& row) {
    line.clear();
    AppendStudyCsvRow(line, row, study);
    out << line;
    return static_cast<bool>(out);
  });
  out.close();
  return static_cast<bool>(out);
}

/// The study of `document` and `shard` in the database: resumed, or created. Refuses a database
/// holding runs or another study.
std::optional<std::int64_t> FindOrCreate(Store& store, StudyService& studies, const Study& study,
                                         const StudyShard& shard, const std::string& path) {
  if (store.CountStates().total > 0) {
    std::fprintf(stderr,
                 "nonholo study: %s holds runs; give each study a database of its own "
                 "(`nonholo import` merges it into the server's)\n",
                 path.c_str());
    return std::nullopt;
  }
  const std::string document = EncodeStudy(study).dump();
  for (const StudyRecord& other : store.ListStudies({})) {
    if (other.document == document && other.shard_index == shard.index &&
        other.shard_count == shard.count) {
      return other.id;
    }
    std::fprintf(stderr,
                 "nonholo study: %s holds another study (%lld, '%s'%s); give this one a "
                 "database of its own\n",
                 path.c_str(), static_cast<long long>(other.id), other.name.c_str(),
                 other.document == document ? ", another shard" : "");
    return std::nullopt;
  }
  const StudySubmitOutcome out = studies.Submit(study, shard);
  if (out.kind != StudySubmitOutcome::Kind::kAccepted) {
    for (const StudyIssue& issue : out.issues) {
      std::fprintf(stderr, "%s: %s\n", issue.pointer.c_str(), issue.message.c_str());
    }
    return std::nullopt;
  }
  return out.study_id;
}

}  // namespace

int RunStudyCommand(int argc, char** argv) {
  bool help = false;
  const std::optional<Options> options = ParseArguments(argc, argv, &help);
  if (help) {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  if (!options) {
    std::fputs(SeeHelp("study").c_str(), stderr);
    return kExitUsage;
  }
  const std::optional<nlohmann::json> doc = LoadJsonFile(options->file, "nonholo study");
  if (!doc) return kExitUsage;
  const PresetFiles presets(PresetDirs(*options));
  const StudyDecodeResult decoded = DecodeStudy(
      *doc, [&](const std::string& name) { return presets.Find(name); },
      StudyLimits{options->max_samples}, PresetFiles(DataDirs("plants", options->file)));
  const std::string looked = presets.Where();
  for (const StudyIssue& issue : decoded.issues) {
    std::fprintf(stderr, "nonholo study: %s: %s%s\n",
                 issue.pointer.empty() ? "(document)" : issue.pointer.c_str(),
                 issue.message.c_str(),
                 issue.pointer == "/base/preset" ? ("; looked in " + looked).c_str() : "");
  }
  if (!decoded.issues.empty()) return kExitUsage;
  if (decoded.study.design.type == "optimize" &&
      (options->shard.count > 1 || options->cluster.mode != ClusterOptions::Mode::kLocal)) {
    std::fputs(
        "nonholo study: an 'optimize' study cannot be split into shards (each evaluation of a "
        "tuning depends on the ones before); run it without --shard, --slurm or --k8s-manifest\n",
        stderr);
    return kExitUsage;
  }
  if (options->cluster.mode != ClusterOptions::Mode::kLocal) {
    return RunClusterStudy(options->cluster, decoded.study, options->threads);
  }
  if (options->csv && !std::ofstream(*options->csv)) {
    std::fprintf(stderr, "nonholo study: cannot write '%s'\n", options->csv->c_str());
    return kExitUsage;
  }

  ScratchDir scratch;
  const std::string path = options->out ? *options->out : scratch.path() + "/study.db";
  try {
    Store store(path);
    RunService runs(store, ServiceOptions{options->threads, {}});
    StudyServiceOptions study_options;
    study_options.max_samples = options->max_samples;
    study_options.log = false;  // this command says what it did itself
    StudyService studies(store, runs, study_options);
    const std::optional<std::int64_t> id =
        FindOrCreate(store, studies, decoded.study, options->shard, path);
    if (!id) return kExitUsage;
    const auto start = std::chrono::steady_clock::now();
    const std::int64_t before = store.GetStudy(*id)->samples_done;
    runs.Start();
    studies.Start();  // resumes the study if it was stopped
    StudyRecord record = *store.GetStudy(*id);
    const std::int64_t n =
        (record.samples - record.shard_index + record.shard_count - 1) / record.shard_count;
    {
      InterruptScope interrupt;
      ProgressBar bar(record.name, true);
      while (studies.Wait(*id, std::chrono::milliseconds(100)) == WaitOutcome::kTimedOut &&
             !g_interrupted.load()) {
        record = *store.GetStudy(*id);
        bar.Update(n > 0 ? static_cast<double>(record.samples_done) / static_cast<double>(n) : 1,
                   std::to_string(record.samples_done) + "/" + std::to_string(n) + " samples");
      }
      if (g_interrupted.load()) runs.Shutdown();  // the study is queued again, to resume
    }
    record = *store.GetStudy(*id);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "%lld samples run in %.2f s on %d threads; %lld of %lld stored in %s\n",
                 static_cast<long long>(record.samples_done - before), seconds, options->threads,
                 static_cast<long long>(record.samples_done), static_cast<long long>(n),
                 options->out ? path.c_str() : "a temporary database");
    if (g_interrupted.load() && record.state == StudyState::kQueued) {
      std::fprintf(stderr,
                   "nonholo study: interrupted (Ctrl-C) with %lld of %lld samples stored%s\n",
                   static_cast<long long>(record.samples_done), static_cast<long long>(n),
                   options->out ? "; run the same command again to resume"
                                : " in a temporary database, removed at exit; --out keeps them");
      return kExitFailed;
    }
    if (record.state != StudyState::kSucceeded) {
      std::fprintf(stderr, "nonholo study: the study is %s%s%s%s\n", ToString(record.state).c_str(),
                   record.error_message.empty() ? "" : ": ", record.error_message.c_str(),
                   record.state == StudyState::kQueued && options->out
                       ? "; run the same command again to resume"
                       : "");
      return kExitFailed;
    }
    std::vector<std::size_t> table1;
    for (const char* name :
         {"e_q.table_norm", "e_u.table_norm", "tau.table_norm", "e_q.settling_time"}) {
      table1.push_back(*FindSampleMetric(name));
    }
    const auto report = StudyService::ComputeReport(store, record, table1);
    PrintSummary(record, decoded.study, *report);
    if (!report->tuning.empty()) {
      PrintTuning(decoded.study, *report);
      if (record.validation_study_id) {
        const std::int64_t v = *record.validation_study_id;
        std::fprintf(stderr, "validation study %lld of the tuned controllers...\n",
                     static_cast<long long>(v));
        while (studies.Wait(v, std::chrono::milliseconds(200)) == WaitOutcome::kTimedOut) {
        }
        const StudyRecord held_out = *store.GetStudy(v);
        std::printf("\nvalidation on fresh plants (seed %llu):\n",
                    static_cast<unsigned long long>(decoded.study.design.optimize.validation_seed));
        PrintSummary(held_out, StudyService::StoredStudy(held_out),
                     *StudyService::ComputeReport(store, held_out, table1));
      }
    }
    if (options->csv) {
      if (!WriteCsv(store, *id, decoded.study, *options->csv)) {
        std::fprintf(stderr, "nonholo study: cannot write '%s'\n", options->csv->c_str());
        return kExitFailed;
      }
      std::fprintf(stderr, "wrote %s\n", options->csv->c_str());
    }
    return kExitOk;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nonholo study: %s\n", e.what());
    return kExitFailed;
  }
}

}  // namespace nonholo

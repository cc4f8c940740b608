// `nonholo simulate`: runs a scenario file headless and prints the Table I comparison.
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "engine/simulation/simulation.h"
#include "server/cli/commands.h"
#include "server/cli/data_dirs.h"
#include "server/cli/terminal.h"
#include "server/json/scenario_json.h"

namespace nonholo {

namespace {

constexpr const char* kUsage =
    "usage: nonholo simulate FILE [--controller NAME] [--csv OUT] [--json] [--print-scenario]\n"
    "\n"
    "Runs every controller of the scenario document FILE (\"-\" reads standard input) and prints\n"
    "a Table I style comparison (norms of the position error, velocity error and input), the\n"
    "assumption report and run statistics. For the scenario named \"paper-cdc2022\" the paper's\n"
    "Table I values are shown beside the computed ones.\n"
    "\n"
    "A described plant's \"model\": \"NAME\" is NAME.json of the first plants folder that has it:\n"
    "data/plants of the working directory, plants beside FILE and beside FILE's folder\n"
    "(data/presets/x.json -> data/plants), data/plants beside the executable's folder.\n"
    "\n"
    "options:\n"
    "  --controller NAME  run only the controllers whose type or label is NAME\n"
    "  --csv OUT          write each run's recorded series (full resolution, header row) to OUT;\n"
    "                     when several controllers run, the controller's index in the scenario\n"
    "                     is inserted before the extension: out.csv -> out.0.csv, out.1.csv\n"
    "  --json             print one JSON document instead of the tables:\n"
    "                     {\"scenario\": resolved scenario, \"runs\": [{\"controller\", "
    "\"label\",\n"
    "                     \"status\", \"reason\", \"message\", \"t_reached\", \"metrics\",\n"
    "                     \"assumptions\", \"stats\"}]}\n"
    "  --print-scenario   print the resolved scenario (every default applied) and exit\n"
    "  -h, --help         show this help\n"
    "\n"
    "Ctrl-C cancels the running simulation. Exit status: 0 when every run succeeded, 1 when a\n"
    "run failed or was cancelled, 2 for invalid input or usage.\n";

constexpr int kExitOk = 0;
constexpr int kExitRunFailed = 1;
constexpr int kExitUsage = 2;

struct Options {
  std::string file;
  std::optional<std::string> controller;
  std::optional<std::string> csv;
  bool json = false;
  bool print_scenario = false;
};

/// Parses the arguments after "simulate"; prints the problem and returns nothing on error.
std::optional<Options> ParseArguments(int argc, char** argv, bool* help) {
  Options o;
  bool have_file = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](std::optional<std::string>* out) {
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      return true;
    };
    if (arg == "-h" || arg == "--help") {
      *help = true;
      return o;
    } else if (arg == "--json") {
      o.json = true;
    } else if (arg == "--print-scenario") {
      o.print_scenario = true;
    } else if (arg == "--controller" || arg == "--csv") {
      if (!value(arg == "--csv" ? &o.csv : &o.controller)) {
        std::fprintf(stderr, "nonholo simulate: %s needs a value\n", arg.c_str());
        return std::nullopt;
      }
    } else if (arg.size() > 1 && arg[0] == '-') {
      std::fprintf(stderr, "nonholo simulate: unknown option '%s'\n", arg.c_str());
      return std::nullopt;
    } else if (have_file) {
      std::fprintf(stderr, "nonholo simulate: more than one FILE ('%s')\n", arg.c_str());
      return std::nullopt;
    } else {
      o.file = arg;
      have_file = true;
    }
  }
  if (!have_file) {
    std::fprintf(stderr, "nonholo simulate: missing FILE\n");
    return std::nullopt;
  }
  return o;
}

/// Reads, parses and decodes the scenario; prints every problem to stderr.
std::optional<Scenario> LoadScenario(const std::string& file) {
  const std::optional<nlohmann::json> doc = LoadJsonFile(file, "nonholo simulate");
  if (!doc) return std::nullopt;
  DecodeResult decoded = DecodeScenario(*doc, PresetFiles(DataDirs("plants", file)));
  for (const ScenarioIssue& issue : decoded.issues) {
    std::fprintf(stderr, "%s: %s\n", issue.pointer.empty() ? "(document)" : issue.pointer.c_str(),
                 issue.message.c_str());
  }
  if (!decoded.issues.empty()) return std::nullopt;
  return std::move(decoded.scenario);
}

/// Indices of the controllers to run: all, or those whose type or label is `name`.
std::optional<std::vector<std::size_t>> SelectControllers(const Scenario& s,
                                                          const std::optional<std::string>& name) {
  std::vector<std::size_t> picked;
  std::string available;
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    const std::string type = ControllerType(s.controllers[i]);
    if (!name || *name == type || *name == s.controllers[i].label) picked.push_back(i);
    available += "\n  " + type + " (label '" + s.controllers[i].label + "')";
  }
  if (picked.empty()) {
    std::fprintf(stderr, "nonholo simulate: no controller '%s'; available:%s\n", name->c_str(),
                 available.c_str());
    return std::nullopt;
  }
  return picked;
}

// --- output ---------------------------------------------------------------------------------

struct Run {
  std::size_t index;  ///< controller index in the scenario
  RunResult result;
};

/// Shortest decimal text that reads back as `v`.
std::string Num(double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

/// OUT for a single run; OUT with ".<index>" before the extension when there are several.
std::string CsvPath(const std::string& out, std::size_t index, bool several) {
  if (!several) return out;
  const std::size_t slash = out.find_last_of('/');
  const std::size_t dot = out.find_last_of('.');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash + 1);
  const std::string tag = "." + std::to_string(index);
  return has_ext ? out.substr(0, dot) + tag + out.substr(dot) : out + tag;
}

bool WriteCsv(const std::string& path, const Series& series) {
  std::ofstream out(path);
  for (std::size_t c = 0; c < series.names.size(); ++c) out << (c ? "," : "") << series.names[c];
  out << '\n';
  for (std::size_t k = 0; k < series.rows(); ++k) {
    for (std::size_t c = 0; c < series.columns.size(); ++c) {
      out << (c ? "," : "") << Num(series.columns[c][k]);
    }
    out << '\n';
  }
  out.close();
  return static_cast<bool>(out);
}

/// Table I of the paper, for the paper scenario: |e_q|, |e_u|, |tau| per controller type.
struct PaperRow {
  const char* type;
  double e_q, e_u, tau;
};
constexpr PaperRow kPaperTable[] = {{"single_stage", 209.17, 172.52, 63.50},
                                    {"double_stage", 298.06, 116.18, 294.17}};
constexpr const char* kPaperScenario = "paper-cdc2022";

const PaperRow* PaperRowFor(const Scenario& s, const std::string& type) {
  if (s.name != kPaperScenario) return nullptr;
  for (const PaperRow& row : kPaperTable) {
    if (type == row.type) return &row;
  }
  return nullptr;
}

void PrintTable(const Scenario& s, const std::vector<Run>& runs) {
  std::printf("scenario %s: %s\n\n", s.name.c_str(), s.description.c_str());
  std::printf("Table I norms, sqrt(sum_k |e(t_k)|^2) at %s Hz over %s s\n",
              Num(s.simulation.metrics_rate).c_str(), Num(s.simulation.duration).c_str());
  std::printf("%-30s %10s %10s %10s  %s\n", "controller", "|e_q|", "|e_u|", "|tau|", "status");
  for (const Run& run : runs) {
    const ControllerConfig& c = s.controllers[run.index];
    const Metrics& m = run.result.metrics;
    std::printf("%-30s %10.2f %10.2f %10.2f  %s\n", c.label.c_str(), m.e_q.table_norm,
                m.e_u.table_norm, m.tau.table_norm, ToString(run.result.status).c_str());
    if (const PaperRow* paper = PaperRowFor(s, ControllerType(c))) {
      auto diff = [](double ours, double theirs) { return 100.0 * (ours - theirs) / theirs; };
      std::printf("%-30s %10.2f %10.2f %10.2f\n", "  paper Table I", paper->e_q, paper->e_u,
                  paper->tau);
      std::printf("%-30s %+9.2f%% %+9.2f%% %+9.2f%%\n", "  difference",
                  diff(m.e_q.table_norm, paper->e_q), diff(m.e_u.table_norm, paper->e_u),
                  diff(m.tau.table_norm, paper->tau));
    }
  }
}

void PrintDetails(const Scenario& s, const Run& run) {
  const RunResult& r = run.result;
  const AssumptionReport& a = r.assumptions;
  std::printf("\n%s (%s): %s", s.controllers[run.index].label.c_str(),
              ControllerType(s.controllers[run.index]).c_str(), ToString(r.status).c_str());
  if (r.reason != FailureReason::kNone) std::printf(" [%s]", ToString(r.reason).c_str());
  if (!r.message.empty()) {
    std::printf("\n  %s", r.message.c_str());
  } else if (r.status != RunStatus::kSucceeded) {
    std::printf("\n  stopped at t = %.6g s", r.t_reached);
  }
  std::printf("\n  |T| = |Bbar Bhat^-1 - I| = %.4g", a.t_norm);
  if (a.tbar && a.assumption2_holds) {
    std::printf(" vs Tbar = %.4g: Assumption 2 %s", *a.tbar,
                *a.assumption2_holds ? "holds" : "DOES NOT HOLD");
  } else {
    std::printf(": Assumption 2 not applicable (no Tbar)");
  }
  std::printf("\n  rank(Bbar) = %d (r = %d)\n", a.bbar_rank, a.r);
  std::printf("  Property 3' residual max |x^T (Mbar' - 2 Cbar) x| / |x|^2 = %.3g\n",
              a.property3_residual);
  std::printf("  Mbar eigenvalues in [%.4g, %.4g], condition number at most %.4g\n",
              a.mbar_min_eigenvalue, a.mbar_max_eigenvalue, a.mbar_condition);
  std::printf("  constraint residual max |A(q) q'| = %.3g m/s\n", a.constraint_residual);
  for (const std::string& w : a.warnings) std::printf("  warning: %s\n", w.c_str());
  std::printf("  %ld rhs evaluations, %ld steps (%ld rejected), %.3f s wall time\n",
              r.stats.rhs_evals, r.stats.steps, r.stats.rejected_steps, r.stats.wall_time);
}

void PrintJson(const Scenario& s, const std::vector<Run>& runs) {
  nlohmann::json doc = {{"scenario", EncodeScenario(s)}, {"runs", nlohmann::json::array()}};
  for (const Run& run : runs) doc["runs"].push_back(EncodeRunSummary(s, run.index, run.result));
  std::printf("%s\n", doc.dump(2).c_str());
}

}  // namespace

int RunSimulateCommand(int argc, char** argv) {
  bool help = false;
  const std::optional<Options> options = ParseArguments(argc, argv, &help);
  if (help) {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  if (!options) {
    std::fputs(SeeHelp("simulate").c_str(), stderr);
    return kExitUsage;
  }
  const std::optional<Scenario> scenario = LoadScenario(options->file);
  if (!scenario) return kExitUsage;
  if (options->print_scenario) {
    std::printf("%s\n", EncodeScenario(*scenario).dump(2).c_str());
    return kExitOk;
  }
  const auto selected = SelectControllers(*scenario, options->controller);
  if (!selected) return kExitUsage;

  // Fail before a long run, not after it, when an output file cannot be written.
  const auto csv_path = [&](std::size_t index) {
    return CsvPath(*options->csv, index, selected->size() > 1);
  };
  for (std::size_t index : *selected) {
    if (options->csv && !std::ofstream(csv_path(index))) {
      std::fprintf(stderr, "nonholo simulate: cannot write '%s': %s\n", csv_path(index).c_str(),
                   std::strerror(errno));
      return kExitUsage;
    }
  }

  std::vector<Run> runs;
  int status = kExitOk;
  {
    InterruptScope interrupt;
    for (std::size_t index : *selected) {
      // Drawn at once for a long horizon, else only once the run has taken 0.5 s.
      ProgressBar bar(scenario->controllers[index].label, scenario->simulation.duration >= 10.0);
      RunOptions run_options;
      run_options.cancel = &g_interrupted;
      run_options.progress = [&bar](double fraction) { bar.Update(fraction); };
      run_options.record_series = options->csv.has_value();  // only --csv prints the series
      try {
        runs.push_back({index, Simulate(*scenario, index, run_options)});
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "nonholo simulate: %s\n", e.what());
        return kExitUsage;
      }
      if (runs.back().result.status != RunStatus::kSucceeded) status = kExitRunFailed;
      if (runs.back().result.status == RunStatus::kCancelled) break;
    }
  }

  if (options->csv) {
    for (const Run& run : runs) {
      const std::string path = csv_path(run.index);
      if (!WriteCsv(path, run.result.series)) {
        std::fprintf(stderr, "nonholo simulate: cannot write '%s'\n", path.c_str());
        status = kExitRunFailed;
      } else {
        std::fprintf(stderr, "wrote %s (%zu rows)\n", path.c_str(), run.result.series.rows());
      }
    }
  }
  if (options->json) {
    PrintJson(*scenario, runs);
  } else {
    PrintTable(*scenario, runs);
    for (const Run& run : runs) PrintDetails(*scenario, run);
  }
  return status;
}

}  // namespace nonholo

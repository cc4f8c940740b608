// `nonholo plant list` and `nonholo plant check FILE`: the plant descriptions of data/plants
// (SPEC 9.1) and the load-time report of one description, as GET /api/plants and
// POST /api/plants/check give them.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "server/cli/commands.h"
#include "server/cli/terminal.h"
#include "server/json/plant_json.h"
#include "server/json/plant_report_json.h"
#include "server/json/preset_files.h"

namespace nonholo {
namespace {

constexpr const char* kPlantUsage =
    "usage: nonholo plant list [--plants DIR]\n"
    "       nonholo plant check FILE|NAME [--plants DIR] [--json]\n"
    "\n"
    "A plant is described as data: one JSON document with its coordinates, velocities, inputs,\n"
    "parameters and the expressions of T (or M), V, F, B, A and S (README \"Your own plant\").\n"
    "The built-ins are data/plants/wmr.json, data/plants/tractor-trailer.json and\n"
    "data/plants/mobile-manipulator.json; a scenario names one with\n"
    "\"plant\": {\"type\": \"described\", \"model\": NAME}.\n"
    "\n"
    "  list                  the descriptions of DIR: name, sizes, coordinates with units\n"
    "  check FILE|NAME       reads a description (a file, \"-\" for standard input, or the NAME\n"
    "                        of one in DIR), compiles it and runs the checks of SPEC 9.3 at\n"
    "                        q(0) = 0 and 64 points around it; prints each check's worst value\n"
    "                        and where, Mbar's eigenvalue range and condition number and the\n"
    "                        tape's cost; exit 1 with every error, each at its JSON pointer (an\n"
    "                        expression that does not parse with its column, a failed check\n"
    "                        with its point)\n"
    "\n"
    "options:\n"
    "  --plants DIR          plant descriptions, NAME.json each (default data/plants)\n"
    "  --json                the report as JSON (as POST /api/plants/check answers it)\n";

int UsageError(const std::string& message) {
  std::fprintf(stderr, "nonholo plant: %s\nsee 'nonholo plant --help'\n", message.c_str());
  return 2;
}

std::string Names(const std::vector<DescribedVariable>& vars) {
  std::string out;
  for (const DescribedVariable& v : vars) {
    out += (out.empty() ? "" : ", ") + v.name + " [" + v.unit + "]";
  }
  return out;
}

/// `v` with 3 significant digits, for the report's table.
std::string Brief(const Vec& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%s%.3g", i ? ", " : "", v(i));
    out += buf;
  }
  return out + "]";
}

int List(const std::string& dir) {
  const PresetFiles files(dir);
  const auto all = files.All();
  if (all.empty()) {
    std::fprintf(stderr, "nonholo plant list: no descriptions in '%s'\n", dir.c_str());
    return 1;
  }
  int status = 0;
  for (const auto& [name, doc] : all) {
    const PlantDecodeResult decoded = DecodePlantDescription(doc, "");
    if (!decoded.issues.empty()) {
      std::fprintf(stderr, "%s/%s.json%s: %s\n", dir.c_str(), name.c_str(),
                   decoded.issues[0].pointer.c_str(), decoded.issues[0].message.c_str());
      status = 1;
      continue;
    }
    const PlantDescription& d = decoded.description;
    std::printf("%s  (n = %d, m = %d, r = %d)\n  %s\n  q = %s\n  u = %s\n  tau = %s\n",
                name.c_str(), d.n(), d.m(), d.r(), d.description.c_str(),
                Names(d.coordinates).c_str(), Names(d.velocities).c_str(), Names(d.inputs).c_str());
  }
  return status;
}

int Check(const std::string& what, const std::string& dir, bool as_json) {
  // A NAME of DIR unless it is a file (or "-").
  std::string file = what;
  if (what != "-" && !std::filesystem::exists(what) && IsPresetName(what)) {
    file = (std::filesystem::path(dir) / (what + ".json")).string();
  }
  const std::optional<nlohmann::json> doc = LoadJsonFile(file, "nonholo plant check");
  if (!doc) return 1;
  const PlantCheckResult checked = CheckPlantDocument(*doc);
  for (const PlantIssue& i : checked.issues) {
    std::fprintf(stderr, "%s: %s: %s\n", file.c_str(), i.pointer.empty() ? "/" : i.pointer.c_str(),
                 i.message.c_str());
  }
  if (!checked.report) return 1;
  const PlantDescription& d = checked.description;
  const PlantCheckReport& report = *checked.report;
  if (as_json) {
    std::printf("%s\n", EncodePlantCheck(d, report).dump(2).c_str());
    return 0;
  }
  std::printf(
      "%s: n = %d coordinates, r = %d velocities and inputs, m = %d constraints\n"
      "  q = %s\n  u = %s\n  tau = %s\n"
      "  checks at point 0 = q(0) and %zu points within +-1 of it (worst value, where):\n",
      d.name.c_str(), d.n(), d.r(), d.m(), Names(d.coordinates).c_str(),
      Names(d.velocities).c_str(), Names(d.inputs).c_str(), report.q.size() - 1);
  for (const PlantCheck& c : report.checks) {
    const std::string where =
        c.worst_point == 0 ? " = q(0)"
                           : ", q = " + Brief(report.q[static_cast<std::size_t>(c.worst_point)]);
    std::printf("    %-30s %9.3g at point %d%s\n      (%s)\n", c.name.c_str(), c.worst,
                c.worst_point, where.c_str(), c.condition.c_str());
  }
  std::printf(
      "  Mbar: eigenvalues in [%.4g, %.4g], condition number at most %.4g\n"
      "  tape: %d instructions; one right-hand side evaluates %d on AutoDiff and %d on doubles "
      "(%.3g us measured)\n",
      report.mbar_eigenvalue_min, report.mbar_eigenvalue_max, report.mbar_condition,
      report.tape_instructions, report.rhs_ad_instructions, report.rhs_double_instructions,
      report.rhs_seconds * 1e6);
  return 0;
}

}  // namespace

int RunPlantCommand(int argc, char** argv) {
  std::string dir = "data/plants";
  std::string sub;
  std::string what;
  bool as_json = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(kPlantUsage, stdout);
      return 0;
    }
    if (arg == "--plants") {
      if (i + 1 >= argc) return UsageError("--plants needs a directory");
      dir = argv[++i];
    } else if (arg == "--json") {
      as_json = true;
    } else if (arg.starts_with("--")) {
      return UsageError("unknown option '" + arg + "'");
    } else if (sub.empty()) {
      sub = arg;
    } else if (what.empty()) {
      what = arg;
    } else {
      return UsageError("unexpected argument '" + arg + "'");
    }
  }
  if (sub == "list") {
    if (!what.empty()) return UsageError("list takes no argument (got '" + what + "')");
    if (as_json) return UsageError("--json goes with check");
    return List(dir);
  }
  if (sub == "check") {
    if (what.empty()) return UsageError("check needs a FILE or a NAME");
    return Check(what, dir, as_json);
  }
  return UsageError(sub.empty() ? "a command is needed: list or check"
                                : "unknown command '" + sub + "' (list or check)");
}

}  // namespace nonholo

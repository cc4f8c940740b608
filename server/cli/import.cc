// `nonholo import`: merges the rows of study databases (shards of one study, from
// `nonholo study --shard K/N --out FILE.db`) into a database (the server's by default).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "server/cli/commands.h"
#include "server/cli/terminal.h"
#include "server/jobs/run_service.h"
#include "server/store/store.h"

namespace nonholo {
namespace {

constexpr const char* kUsage =
    "usage: nonholo import FILE.db... [--db DB] [--study ID]\n"
    "\n"
    "Merges the sample rows of study databases written by `nonholo study --out` (typically the\n"
    "shards of one study, `--shard K/N`) into the database DB, where the study appears with its\n"
    "statistics (the server shows it; restart it or not, the rows are there). Every FILE must\n"
    "hold one study, all of the same document. The rows go into study ID, or the study of DB\n"
    "with the same document, or a new one (incomplete until every sample is there). Rows\n"
    "stored already are left as they are: importing again changes nothing.\n"
    "\n"
    "options:\n"
    "  --db DB      the database to import into (default data/nonholo.db, `nonholo serve`'s)\n"
    "  --study ID   import into this study (refused if its document differs)\n"
    "  -h, --help   show this help\n"
    "\n"
    "Exit status: 0 when everything was imported, 1 when the databases could not be read or\n"
    "written, 2 for usage or a refused import (nothing is changed then).\n";

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

struct Source {
  std::string path;
  StudyRecord study;
};

int Refuse(const std::string& message) {
  std::fprintf(stderr, "nonholo import: %s\n", message.c_str());
  return kExitUsage;
}

bool SameFile(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::exists(b, ec) && std::filesystem::equivalent(a, b, ec);
}

}  // namespace

int RunImportCommand(int argc, char** argv) {
  std::vector<std::string> files;
  std::string db = "data/nonholo.db";
  std::optional<std::int64_t> target_id;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      std::fputs(kUsage, stdout);
      return kExitOk;
    }
    if ((arg == "--db" || arg == "--study") && i + 1 >= argc) {
      std::fprintf(stderr, "nonholo import: %s needs a value\n%s", arg.c_str(),
                   SeeHelp("import").c_str());
      return kExitUsage;
    }
    if (arg == "--db") {
      db = argv[++i];
    } else if (arg == "--study") {
      char* end = nullptr;
      const long long id = std::strtoll(argv[++i], &end, 10);
      if (*end != '\0' || id < 1) return Refuse("--study needs a study id");
      target_id = id;
    } else if (arg.size() > 1 && arg[0] == '-') {
      std::fprintf(stderr, "nonholo import: unknown option '%s'\n%s", arg.c_str(),
                   SeeHelp("import").c_str());
      return kExitUsage;
    } else {
      files.push_back(arg);
    }
  }
  if (files.empty()) {
    std::fprintf(stderr, "nonholo import: no FILE.db to import\n%s", SeeHelp("import").c_str());
    return kExitUsage;
  }

  try {
    // Every source is read and checked before anything is written.
    std::vector<Source> sources;
    for (const std::string& file : files) {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(file, ec)) return Refuse("no database " + file);
      if (SameFile(file, db)) return Refuse(file + " is the database to import into");
      Store store(file);
      StudyQuery query;
      query.limit = 2;
      const std::vector<StudyRecord> studies = store.ListStudies(query);
      if (studies.size() != 1) {
        return Refuse(file + " holds " + (studies.empty() ? "no study" : "more than one study") +
                      "; import the databases of `nonholo study --out`");
      }
      if (!sources.empty() && studies[0].document != sources[0].study.document) {
        return Refuse(file + " holds another study than " + sources[0].path + " ('" +
                      studies[0].name + "' and '" + sources[0].study.name +
                      "' differ in their documents)");
      }
      sources.push_back({file, studies[0]});
    }
    const StudyRecord& first = sources[0].study;
    const std::filesystem::path parent = std::filesystem::path(db).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    Store target(db);
    std::int64_t id = 0;
    if (target_id) {
      const std::optional<StudyRecord> study = target.GetStudy(*target_id);
      if (!study) return Refuse("no study " + std::to_string(*target_id) + " in " + db);
      if (study->document != first.document) {
        return Refuse("study " + std::to_string(*target_id) + " of " + db +
                      " has another document than " + sources[0].path);
      }
      id = *target_id;
    } else if (const std::vector<std::int64_t> ids = target.FindStudies(first.document, 0, 1);
               !ids.empty()) {
      id = ids.front();
    } else {
      NewStudy study;
      study.name = first.name;
      study.description = first.description;
      study.document = first.document;
      study.design = first.design;
      study.samples = first.samples;
      study.controllers = first.controllers;
      study.state = StudyState::kIncomplete;
      id = target.CreateStudy(study, NowMs());
      std::printf("created study %lld in %s\n", static_cast<long long>(id), db.c_str());
    }
    StudyMergeOutcome out;
    for (const Source& source : sources) {
      out = target.MergeStudy(id, source.path, source.study.id, NowMs());
      std::printf("%s: %lld new rows\n", source.path.c_str(),
                  static_cast<long long>(out.rows_added));
    }
    std::printf("study %lld (%s): %lld of %lld samples, %s\n", static_cast<long long>(id),
                first.name.c_str(), static_cast<long long>(out.samples_done),
                static_cast<long long>(first.samples), ToString(out.state).c_str());
    return kExitOk;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nonholo import: %s\n", e.what());
    return kExitFailed;
  }
}

}  // namespace nonholo

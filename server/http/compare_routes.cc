// GET /api/compare?runs=ID,ID...[&all=true].
#include "server/http/query.h"
#include "server/http/route_context.h"
#include "server/http/text.h"
#include "server/json/run_json.h"

namespace nonholo {
namespace {

using nlohmann::json;

constexpr std::size_t kMaxCompare = 20;

}  // namespace

void HttpServer::Impl::Compare(Exchange& ex) {
  const std::optional<std::string> ids_param = ex.Param("runs");
  if (!ids_param || ids_param->empty()) {
    throw BadParameter("runs", "list the run ids to compare, e.g. runs=1,2");
  }
  std::vector<std::int64_t> ids;
  for (std::string_view s : Split(*ids_param, ',')) {
    const std::optional<std::int64_t> id = ParseInteger(Trim(s));
    if (!id || *id < 1) throw BadParameter("runs", "'" + std::string(s) + "' is not a run id");
    ids.push_back(*id);
  }
  if (ids.size() > kMaxCompare) {
    throw BadParameter("runs", "compare at most " + std::to_string(kMaxCompare) + " runs");
  }
  const bool all = ParseFlag("all", ex.Param("all"));
  std::vector<json> summaries;
  std::vector<std::vector<std::pair<std::string, json>>> parameters;
  std::vector<std::string> missing;
  for (std::int64_t id : ids) {
    const std::optional<RunRecord> run = store.GetRun(id);
    const std::optional<JobRecord> job = run ? store.GetJob(run->job_id) : std::nullopt;
    if (!job) {
      missing.push_back(std::to_string(id));
      continue;
    }
    summaries.push_back(Summary(*run));
    parameters.push_back(RunParameters(json::parse(job->scenario_json), run->controller_index));
  }
  if (!missing.empty()) {
    std::string list;
    for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
    throw Problem(ProblemKind::kNotFound, "no run(s) " + list);
  }
  WriteJson(ex, 200, EncodeComparison(summaries, parameters, all));
}

}  // namespace nonholo

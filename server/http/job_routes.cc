// GET /api/jobs/{id}.
#include "server/http/route_context.h"
#include "server/json/run_json.h"

namespace nonholo {

using nlohmann::json;

json HttpServer::Impl::JobJson(const JobRecord& job) {
  std::vector<RunRecord> runs;
  std::vector<json> summaries;
  for (std::int64_t id : job.run_ids) {
    if (std::optional<RunRecord> run = store.GetRun(id)) {
      summaries.push_back(Summary(*run));
      runs.push_back(*std::move(run));
    }
  }
  return EncodeJob(job, runs, summaries, StudyService::SampleOfJob(job));
}

void HttpServer::Impl::GetJob(Exchange& ex) {
  const std::optional<JobRecord> job = store.GetJob(ex.Id());
  if (!job) throw Problem(ProblemKind::kNotFound, "job " + ex.captures[0] + " does not exist");
  WriteJson(ex, 200, JobJson(*job));
}

}  // namespace nonholo

// Studies side by side.
#include "server/jobs/study_comparison.h"

#include "engine/studies/study_comparison.h"

namespace nonholo {

namespace {

/// outcomes[c][k]: controller c's run on sample k of the stored study, on metric `metric`.
std::vector<std::vector<PairedOutcome>> Outcomes(Store& store, const ComparedStudy& s,
                                                 std::uint64_t samples, std::size_t metric) {
  const std::size_t controllers = s.study.base.controllers.size();
  std::vector<std::vector<PairedOutcome>> out(controllers,
                                              std::vector<PairedOutcome>(samples));
  StudyRowQuery query;
  query.study_id = s.record.id;
  store.ForEachStudyRow(query, [&](const SampleRow& row) {
    if (row.sample >= samples || row.controller >= controllers) return true;  // not this study's
    if (row.status == RunStatus::kCancelled) return true;
    out[row.controller][row.sample] = {true, row.status == RunStatus::kSucceeded,
                                       row.metrics[metric]};
    return true;
  });
  return out;
}

}  // namespace

StudyComparison CompareStudies(StudyService& studies, Store& store,
                               const std::vector<StudyRecord>& records, std::size_t metric) {
  StudyComparison out;
  out.metric = metric;
  std::vector<StudyExpansion> expansions;
  for (const StudyRecord& record : records) {
    expansions.push_back(StudyService::Expansion(record));
    out.studies.push_back({record, expansions.back().study(), studies.Report(record)});
  }
  for (std::size_t i = 1; i < expansions.size() && !out.unpaired; ++i) {
    if (const std::optional<std::string> why = SampleMismatch(expansions[0], expansions[i])) {
      out.unpaired = "study " + std::to_string(records[0].id) + " (the first) and study " +
                     std::to_string(records[i].id) + " (the second) do not share their samples: " +
                     *why;
    }
  }
  if (out.unpaired) return out;

  const std::uint64_t samples = expansions[0].size();
  std::vector<std::vector<std::vector<PairedOutcome>>> outcomes;
  for (const ComparedStudy& s : out.studies) outcomes.push_back(Outcomes(store, s, samples, metric));
  for (std::size_t sa = 0; sa < outcomes.size(); ++sa) {
    for (std::size_t ca = 0; ca < outcomes[sa].size(); ++ca) {
      for (std::size_t sb = sa; sb < outcomes.size(); ++sb) {
        for (std::size_t cb = sb == sa ? ca + 1 : 0; cb < outcomes[sb].size(); ++cb) {
          out.pairs.push_back({sa, ca, sb, cb, ComparePaired(outcomes[sa][ca], outcomes[sb][cb])});
        }
      }
    }
  }
  return out;
}

}  // namespace nonholo

/// @file study_service_tuning.cc
/// The study service's tunings (design "optimize"): the batches of evaluations replayed from
/// the stored objectives, the tuned scenario, and the comparisons started when a tuning ends.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <span>
#include <stdexcept>
#include <utility>

#include "engine/scenario/scenario_fields.h"
#include "server/jobs/study_service.h"
#include "server/jobs/study_service_active.h"

namespace nonholo {

void StudyService::RunTuningBatch(const std::shared_ptr<Active>& a) {
  const std::int64_t id = a->id;
  std::uint64_t done = 0;  // the evaluations stored of each controller (whole samples)
  {
    std::unique_lock lock(mutex_);
    if (a->in_flight > 0) return;  // the batch running queues the next one
    const bool stop = stopping_ || a->cancel_requested || !a->error.empty();
    while (done < a->stored.size() && a->stored[done]) ++done;
    if (stop || done == a->stored.size()) {
      lock.unlock();
      Conclude(a);
      return;
    }
    ++a->in_flight;
  }
  const Study& study = a->expansion->study();
  const std::size_t controllers = study.base.controllers.size();
  std::vector<std::vector<double>> known(controllers);
  StudyRowQuery query;
  query.study_id = id;
  store_.ForEachStudyRow(query, [&](const SampleRow& row) {
    if (row.sample < done && row.controller < controllers) {
      known[row.controller].push_back(row.objective.value_or(HUGE_VAL));
    }
    return true;
  });

  RunOptions options;
  options.cancel = &a->cancel;
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::vector<SampleRow>> fresh(controllers);
  std::string failure;
  std::uint64_t count = options_.batch_samples;  // new evaluations of every controller
  try {
    for (std::size_t c = 0; c < controllers; ++c) {
      if (known[c].size() != done) {
        throw std::runtime_error("controller " + std::to_string(c) + " has " +
                                 std::to_string(known[c].size()) + " stored evaluations of " +
                                 std::to_string(done));
      }
      Tune(study, c, known[c], count, [&](std::uint64_t e, std::span<const double> gains) {
        if (c == 0 && !fresh[0].empty() &&
            std::chrono::steady_clock::now() - start >= options_.batch_time) {
          return std::optional<double>();
        }
        SampleRow row = a->tuning->Evaluate(c, e, gains, options);
        if (row.status == RunStatus::kCancelled) return std::optional<double>();
        fresh[c].push_back(std::move(row));
        return fresh[c].back().objective;
      });
      if (c == 0) count = fresh[0].size();
    }
  } catch (const std::exception& e) {
    failure = "the tuning could not run: " + std::string(e.what());
  }
  std::size_t whole = fresh[0].size();
  for (const auto& f : fresh) whole = std::min(whole, f.size());
  std::vector<SampleRow> rows;
  for (std::size_t k = 0; k < whole; ++k) {
    for (std::size_t c = 0; c < controllers; ++c) rows.push_back(std::move(fresh[c][k]));
  }
  const bool found = failure.empty() ? StoreRows(id, rows, &failure) : true;
  bool conclude = false;
  {
    std::lock_guard lock(mutex_);
    a->samples_run += whole;
    if (failure.empty()) {
      for (const SampleRow& row : rows) a->stored[row.sample] = true;
    } else if (a->error.empty()) {
      a->error = failure;
    }
    if (!found) a->deleting = true;
    --a->in_flight;
    conclude = stopping_ || a->cancel_requested || a->deleting || !a->error.empty() ||
               done + whole >= a->stored.size();
  }
  if (conclude) {
    Conclude(a);
  } else {
    Post(id);  // the next batch, behind what was queued meanwhile
  }
}

Scenario StudyService::TunedScenario(const Study& study, const StudyReport& report) {
  Scenario tuned = study.base;
  tuned.name = study.name + " (tuned)";
  for (const TuningSeries& t : report.tuning) {
    for (std::size_t i = 0; i < t.best_gains.size(); ++i) {
      SetNumericField(tuned, study.parameters[t.parameters[i]].pointer, t.best_gains[i]);
    }
  }
  return tuned;
}

void StudyService::StartComparisons(std::int64_t id) {
  const std::optional<StudyRecord> record = store_.GetStudy(id);
  if (!record) return;
  try {
    const Study study = StoredStudy(*record);
    const Scenario tuned = TunedScenario(study, *ComputeReport(store_, *record));
    std::optional<std::int64_t> job;
    const SubmitOutcome submitted = runs_.Submit(tuned, "tuning-" + std::to_string(id));
    if (submitted.kind == SubmitOutcome::Kind::kAccepted ||
        submitted.kind == SubmitOutcome::Kind::kReplayed) {
      job = submitted.job_id;
    }
    std::optional<std::int64_t> validation;
    Study held_out = InnerStudy(study, true);
    if (!held_out.parameters.empty()) {
      held_out.base = tuned;
      held_out.description = "The tuned controllers of study " + std::to_string(id) +
                             " on plants the tuning never saw.";
      if (ValidateStudy(held_out, limits()).empty()) {
        const StudySubmitOutcome out = Submit(held_out);
        if (out.kind == StudySubmitOutcome::Kind::kAccepted) validation = out.study_id;
      }
    }
    store_.LinkStudyComparisons(id, job, validation);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nonholo: the comparisons of study %lld could not start: %s\n",
                 static_cast<long long>(id), e.what());
  }
}

}  // namespace nonholo

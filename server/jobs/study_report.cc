/// @file study_report.cc
/// The study page's report of a study's stored rows (StudyReport): the statistics, the thinned
/// ECDFs, the |T| = Tbar boundary, the tuning series and the Sobol indices, and their cache.
#include "server/jobs/study_report.h"

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <utility>

#include "engine/scenario/scenario_fields.h"
#include "server/jobs/study_service.h"

namespace nonholo {

namespace {

/// The ECDF of `sorted` finite values out of `n` runs, thinned to at most kEcdfPoints points at
/// evenly spaced ranks (the first and the last value always among them).
Ecdf ThinEcdf(const std::vector<double>& sorted, std::size_t n) {
  Ecdf out;
  const std::size_t count = sorted.size();
  if (count == 0 || n == 0) return out;
  const std::size_t points = std::min(count, kEcdfPoints);
  for (std::size_t j = 0; j < points; ++j) {
    std::size_t i = points == 1 ? count - 1 : (j * (count - 1) + (points - 1) / 2) / (points - 1);
    // Of equal values, the last: the ECDF's value at x counts every run with that value.
    while (i + 1 < count && sorted[i + 1] == sorted[i]) ++i;
    if (!out.x.empty() && out.x.back() == sorted[i]) continue;
    out.x.push_back(sorted[i]);
    out.p.push_back(static_cast<double>(i + 1) / static_cast<double>(n));
  }
  return out;
}

/// Where |T| - Tbar changes sign between neighbouring grid points, interpolated linearly.
std::vector<std::array<double, 2>> TbarBoundary(const GridTable& grid,
                                                const std::vector<double>& t_norm, double tbar) {
  std::vector<std::array<double, 2>> points;
  const std::vector<double>& xs = grid.axes[0];
  const std::vector<double>& ys = grid.axes[1];
  const auto at = [&](std::size_t i, std::size_t j) { return t_norm[i * ys.size() + j] - tbar; };
  const auto cross = [&](double a, double b, double fa, double fb) {
    return a + (b - a) * fa / (fa - fb);
  };
  for (std::size_t i = 0; i < xs.size(); ++i) {
    for (std::size_t j = 0; j < ys.size(); ++j) {
      const double f = at(i, j);
      if (std::isnan(f)) continue;
      if (j + 1 < ys.size() && !std::isnan(at(i, j + 1)) && (f < 0) != (at(i, j + 1) < 0)) {
        points.push_back({xs[i], cross(ys[j], ys[j + 1], f, at(i, j + 1))});
      }
      if (i + 1 < xs.size() && !std::isnan(at(i + 1, j)) && (f < 0) != (at(i + 1, j) < 0)) {
        points.push_back({cross(xs[i], xs[i + 1], f, at(i + 1, j)), ys[j]});
      }
    }
  }
  std::sort(points.begin(), points.end());
  return points;
}

/// The controller whose |T| is compared with its Tbar: the first single-stage controller whose
/// Tbar the study does not vary.
std::optional<std::size_t> TbarController(const Study& study) {
  for (std::size_t c = 0; c < study.base.controllers.size(); ++c) {
    if (!std::holds_alternative<SingleStageConfig>(study.base.controllers[c].params)) continue;
    const std::string pointer = "/controllers/" + std::to_string(c) + "/Tbar";
    const bool varied = std::any_of(study.parameters.begin(), study.parameters.end(),
                                    [&](const Parameter& p) { return p.pointer == pointer; });
    if (!varied) return c;
  }
  return std::nullopt;
}

constexpr std::size_t kReportCache = 16;

/// Thins the convergence series of `t` to at most kConvergencePoints evaluations: of each run
/// of consecutive evaluations, those of the lowest and of the highest J (each in its order).
void ThinConvergence(TuningSeries& t) {
  const std::size_t n = t.objective.size();
  t.evaluations = n;
  if (n <= kConvergencePoints) return;
  const std::size_t runs = kConvergencePoints / 2;
  const std::size_t run = (n + runs - 1) / runs;
  std::vector<std::size_t> keep;
  for (std::size_t start = 0; start < n; start += run) {
    std::size_t lo = start, hi = start;
    for (std::size_t i = start; i < std::min(n, start + run); ++i) {
      if (t.objective[i] < t.objective[lo]) lo = i;
      if (t.objective[i] > t.objective[hi]) hi = i;
    }
    keep.push_back(std::min(lo, hi));
    if (hi != lo) keep.push_back(std::max(lo, hi));
  }
  const auto select = [&keep](auto& v) {
    std::remove_reference_t<decltype(v)> kept;
    for (std::size_t i : keep) kept.push_back(v[i]);
    v = std::move(kept);
  };
  select(t.evaluation);
  select(t.objective);
  select(t.best_so_far);
}

}  // namespace
std::shared_ptr<const StudyReport> StudyService::ComputeReport(Store& store,
                                                               const StudyRecord& record,
                                                               std::vector<std::size_t> metrics) {
  const StudyExpansion e = Expansion(record);
  if (metrics.empty()) {
    for (std::size_t m = 0; m < kSampleMetricCount; ++m) metrics.push_back(m);
  }
  StudyStatisticsBuilder builder(e, metrics);
  const std::size_t controllers = e.study().base.controllers.size();
  std::vector<std::vector<std::vector<double>>> values(
      controllers, std::vector<std::vector<double>>(metrics.size()));
  std::vector<std::size_t> ran(controllers, 0);
  const bool grid2 = e.grid_parameters().size() == 2;
  const std::optional<std::size_t> tbar_controller =
      grid2 ? TbarController(e.study()) : std::nullopt;
  std::vector<std::vector<double>> t_norms(tbar_controller ? e.grid_points() : 0);

  auto report = std::make_shared<StudyReport>();
  const bool optimize = e.study().design.type == "optimize";
  // Design sobol_indices: [c][m][k] each run's value (NaN: failed or not run), 8 bytes a run.
  const bool indices = e.study().design.type == "sobol_indices";
  std::vector<std::vector<std::vector<double>>> by_sample(
      indices ? controllers : 0,
      std::vector<std::vector<double>>(metrics.size(), std::vector<double>(e.size(), NAN)));
  if (optimize) {
    Scenario probe = e.study().base;
    for (std::size_t c = 0; c < controllers; ++c) {
      TuningSeries& t = report->tuning.emplace_back();
      t.parameters = TunedParameters(e.study(), c);
      for (std::size_t i : t.parameters) {
        t.start_gains.push_back(GetNumericField(probe, e.study().parameters[i].pointer));
      }
    }
  }
  const auto add_evaluation = [&](const SampleRow& row) {
    TuningSeries& t = report->tuning[row.controller];
    const double j = row.objective.value_or(HUGE_VAL);
    t.evaluation.push_back(row.sample);
    t.objective.push_back(j);
    if (j < t.best_objective || t.best_gains.empty()) {
      if (j < t.best_objective) t.best_objective = j;
      t.best_evaluation = row.sample;
      t.best_gains.clear();
      for (std::size_t i : t.parameters) t.best_gains.push_back(row.values.at(i));
    }
    t.best_so_far.push_back(t.best_objective);
  };
  std::vector<SampleRow> group;
  const auto flush = [&] {
    if (group.empty()) return;
    const Sample sample = e.Expand(group.front().sample);
    for (SampleRow& row : group) {
      if (optimize) add_evaluation(row);
      row.numbers = sample.numbers;
      ++ran[row.controller];
      if (row.status == RunStatus::kSucceeded) {
        for (std::size_t i = 0; i < metrics.size(); ++i) {
          const double v = row.metrics[metrics[i]];
          if (std::isfinite(v)) values[row.controller][i].push_back(v);
          if (indices) by_sample[row.controller][i][row.sample] = v;
        }
      }
      if (tbar_controller && row.controller == *tbar_controller) {
        t_norms[sample.grid_point].push_back(row.t_norm);
      }
    }
    builder.Add(group);
    ++report->samples_done;
    group.clear();
  };
  StudyRowQuery query;
  query.study_id = record.id;
  store.ForEachStudyRow(query, [&](const SampleRow& row) {
    if (row.sample >= e.size() || row.controller >= controllers) return true;  // not this study's
    if (!group.empty() && group.front().sample != row.sample) flush();
    group.push_back(row);
    return true;
  });
  flush();
  for (TuningSeries& t : report->tuning) ThinConvergence(t);
  report->statistics = builder.Finish();
  for (const std::vector<std::vector<double>>& per_metric : by_sample) {
    std::vector<std::optional<SobolIndices>>& out = report->sobol.emplace_back();
    for (const std::vector<double>& v : per_metric) out.push_back(StudySobolIndices(e, v));
  }
  report->ecdf.resize(controllers);
  for (std::size_t c = 0; c < controllers; ++c) {
    for (std::vector<double>& v : values[c]) {
      std::sort(v.begin(), v.end());
      report->ecdf[c].push_back(ThinEcdf(v, ran[c]));
      std::vector<double>().swap(v);
    }
  }
  if (tbar_controller && report->statistics.grid) {
    std::vector<double> medians;
    for (std::vector<double>& t : t_norms) medians.push_back(Median(std::move(t)));
    const double tbar =
        std::get<SingleStageConfig>(e.study().base.controllers[*tbar_controller].params).Tbar;
    report->tbar_boundary = TbarBoundary(*report->statistics.grid, medians, tbar);
  }
  return report;
}

std::shared_ptr<const StudyReport> StudyService::Report(const StudyRecord& study) {
  std::lock_guard lock(report_mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (auto it = cache_.find(study.id); it != cache_.end()) {
    const Cached& c = it->second;
    if (c.report->samples_done == study.samples_done ||
        (!IsTerminal(study.state) && now - c.computed < options_.statistics_refresh)) {
      return c.report;
    }
  }
  std::shared_ptr<const StudyReport> report = ComputeReport(store_, study);
  if (cache_.size() >= kReportCache && !cache_.contains(study.id)) {
    cache_.erase(std::min_element(cache_.begin(), cache_.end(), [](const auto& a, const auto& b) {
      return a.second.computed < b.second.computed;
    }));
  }
  cache_[study.id] = {report, now};
  return report;
}

}  // namespace nonholo

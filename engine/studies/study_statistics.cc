/// @file study_statistics.cc
/// The statistics of a study's sample rows (SPEC section 8.1): per controller, per pair, per
/// grid point.
#include "engine/studies/study_statistics.h"

#include <algorithm>
#include <boost/math/statistics/univariate_statistics.hpp>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace nonholo {

namespace {

/// Summary of one metric's values of succeeded runs (`sorted`: the same ascending), `samples`
/// their sample indices.
MetricSummary Summarize(const std::vector<double>& values, const std::vector<double>& sorted,
                        const std::vector<std::uint64_t>& samples) {
  MetricSummary s;
  s.n = values.size();
  if (s.n == 0) return s;
  s.n_infinite =
      static_cast<std::size_t>(sorted.end() - std::upper_bound(sorted.begin(), sorted.end(),
                                                               std::numeric_limits<double>::max()));
  s.min = sorted.front();
  s.p5 = Quantile(sorted, 0.05);
  s.p25 = Quantile(sorted, 0.25);
  s.median = Quantile(sorted, 0.5);
  s.p75 = Quantile(sorted, 0.75);
  s.p95 = Quantile(sorted, 0.95);
  s.max = sorted.back();
  s.mean = std::isinf(*s.max) ? *s.max : boost::math::statistics::mean(values);
  s.mean_interval = MeanInterval(values);
  std::size_t lo = 0;
  std::size_t hi = 0;
  for (std::size_t i = 1; i < s.n; ++i) {
    const auto better = [&](std::size_t best, bool smaller) {
      if (values[i] == values[best]) return samples[i] < samples[best];
      return smaller ? values[i] < values[best] : values[i] > values[best];
    };
    if (better(lo, true)) lo = i;
    if (better(hi, false)) hi = i;
  }
  s.argmin = samples[lo];
  s.argmax = samples[hi];
  return s;
}

}  // namespace

void CountPair(bool a_ok, double ja, bool b_ok, double jb, PairedMetric& pm,
               std::vector<double>& ratios) {
  ++pm.n;
  if (a_ok && b_ok) {
    if (ja < jb) {
      ++pm.wins;
    } else if (jb < ja) {
      ++pm.losses;
    } else {
      ++pm.ties;
    }
    const double ratio = ja / jb;
    if (!std::isnan(ratio)) ratios.push_back(ratio);
  } else if (a_ok) {
    ++pm.wins;
  } else if (b_ok) {
    ++pm.losses;
  } else {
    ++pm.ties;
  }
}

void FinishPair(PairedMetric& pm, std::vector<double>& ratios) {
  pm.win_rate = MakeProportion(pm.wins, pm.wins + pm.losses);
  pm.n_ratio = ratios.size();
  if (ratios.empty()) return;
  std::sort(ratios.begin(), ratios.end());
  pm.median_ratio = Quantile(ratios, 0.5);
}

namespace {

/// Whether a row is of a run that ran (succeeded or failed).
bool Ran(const SampleRow* row) { return row && row->status != RunStatus::kCancelled; }

}  // namespace

StudyStatisticsBuilder::StudyStatisticsBuilder(const StudyExpansion& expansion,
                                               std::vector<std::size_t> metrics)
    : expansion_(expansion), metrics_(std::move(metrics)) {
  if (metrics_.empty()) {
    metrics_.resize(kSampleMetricCount);
    std::iota(metrics_.begin(), metrics_.end(), std::size_t{0});
  }
  for (const std::size_t m : metrics_) {
    if (m >= kSampleMetricCount) {
      throw std::invalid_argument("metric index " + std::to_string(m) + " out of range");
    }
  }
  const std::size_t controllers = expansion.study().base.controllers.size();
  const std::size_t grid_dims = expansion.grid_parameters().size();
  runs_.resize(controllers);
  for (Runs& r : runs_) {
    r.values.resize(metrics_.size());
    r.numbers.resize(expansion.study().parameters.size());
    if (grid_dims == 1 || grid_dims == 2) {
      r.point_ran.resize(expansion.grid_points());
      r.point_failed.resize(expansion.grid_points());
    }
  }
  const std::size_t pairs = controllers * (controllers - 1) / 2;
  paired_.resize(pairs * metrics_.size());
  ratios_.resize(pairs * metrics_.size());
  added_.resize(expansion.size());
}

void StudyStatisticsBuilder::Add(std::span<const SampleRow> rows) {
  if (rows.empty()) throw std::invalid_argument("a sample without rows");
  const std::uint64_t k = rows[0].sample;
  if (k >= expansion_.size()) {
    throw std::invalid_argument("sample " + std::to_string(k) + " of a study of " +
                                std::to_string(expansion_.size()) + " samples");
  }
  if (added_[k]) throw std::invalid_argument("sample " + std::to_string(k) + " added twice");
  std::vector<const SampleRow*> by_controller(runs_.size(), nullptr);
  for (const SampleRow& row : rows) {
    if (row.sample != k) throw std::invalid_argument("rows of different samples");
    if (row.controller >= runs_.size() || by_controller[row.controller]) {
      throw std::invalid_argument("controller " + std::to_string(row.controller) +
                                  " out of range or twice in sample " + std::to_string(k));
    }
    if (row.numbers.size() != expansion_.study().parameters.size()) {
      throw std::invalid_argument("row of sample " + std::to_string(k) + " has " +
                                  std::to_string(row.numbers.size()) + " parameter numbers");
    }
    by_controller[row.controller] = &row;
  }
  added_[k] = true;
  ++samples_;

  const std::uint64_t g = k / expansion_.samples_per_point();
  for (std::size_t c = 0; c < runs_.size(); ++c) {
    const SampleRow* row = by_controller[c];
    if (!row) continue;
    Runs& r = runs_[c];
    if (!Ran(row)) {
      ++r.cancelled;
      continue;
    }
    if (!r.point_ran.empty()) ++r.point_ran[g];
    if (row->assumption2) {
      ++r.with_tbar;
      r.holds += *row->assumption2;
    }
    if (row->status == RunStatus::kFailed) {
      ++r.failed[row->reason];
      if (!r.point_failed.empty()) ++r.point_failed[g];
      continue;
    }
    ++r.succeeded;
    r.samples.push_back(k);
    for (std::size_t m = 0; m < metrics_.size(); ++m)
      r.values[m].push_back(row->metrics[metrics_[m]]);
    for (std::size_t p = 0; p < row->numbers.size(); ++p) r.numbers[p].push_back(row->numbers[p]);
  }

  std::size_t pair = 0;
  for (std::size_t a = 0; a < runs_.size(); ++a) {
    for (std::size_t b = a + 1; b < runs_.size(); ++b, ++pair) {
      const SampleRow* ra = by_controller[a];
      const SampleRow* rb = by_controller[b];
      if (!Ran(ra) || !Ran(rb)) continue;
      const bool a_ok = ra->status == RunStatus::kSucceeded;
      const bool b_ok = rb->status == RunStatus::kSucceeded;
      for (std::size_t m = 0; m < metrics_.size(); ++m) {
        PairedMetric& pm = paired_[pair * metrics_.size() + m];
        CountPair(a_ok, ra->metrics[metrics_[m]], b_ok, rb->metrics[metrics_[m]], pm,
                  ratios_[pair * metrics_.size() + m]);
      }
    }
  }
}

StudyStatistics StudyStatisticsBuilder::Finish() const {
  StudyStatistics out;
  out.metrics = metrics_;
  out.samples = samples_;
  for (const Runs& r : runs_) {
    ControllerStatistics& c = out.controllers.emplace_back();
    c.n_succeeded = r.succeeded;
    c.n_cancelled = r.cancelled;
    for (const auto& [reason, count] : r.failed) {
      c.failed_by_reason.emplace_back(reason, count);
      c.n_failed += count;
    }
    c.n = c.n_succeeded + c.n_failed;
    c.failure_rate = MakeProportion(c.n_failed, c.n);
    std::vector<std::vector<double>> value_ranks;  // each column sorted and ranked once
    for (const std::vector<double>& values : r.values) {
      Ranked ranked = Rank(values);
      c.metrics.push_back(Summarize(values, ranked.sorted, r.samples));
      value_ranks.push_back(std::move(ranked.ranks));
    }
    if (r.with_tbar > 0) c.assumption2 = MakeProportion(r.holds, r.with_tbar);
    for (const std::vector<double>& numbers : r.numbers) {
      const std::vector<double> number_ranks = AverageRanks(numbers);
      std::vector<std::optional<double>>& row = c.spearman.emplace_back();
      for (const std::vector<double>& ranks : value_ranks) {
        row.push_back(RankCorrelation(number_ranks, ranks));
      }
    }
  }

  std::size_t pair = 0;
  for (std::size_t a = 0; a < runs_.size(); ++a) {
    for (std::size_t b = a + 1; b < runs_.size(); ++b, ++pair) {
      PairStatistics& p = out.pairs.emplace_back();
      p.a = a;
      p.b = b;
      for (std::size_t m = 0; m < metrics_.size(); ++m) {
        PairedMetric pm = paired_[pair * metrics_.size() + m];
        std::vector<double> ratios = ratios_[pair * metrics_.size() + m];
        FinishPair(pm, ratios);
        p.metrics.push_back(pm);
      }
    }
  }

  if (runs_.empty() || runs_[0].point_ran.empty()) return out;
  GridTable& grid = out.grid.emplace();
  grid.parameters = expansion_.grid_parameters();
  for (const std::size_t i : grid.parameters) grid.axes.push_back(expansion_.list(i));
  const std::uint64_t per_point = expansion_.samples_per_point();
  for (const Runs& r : runs_) {
    std::vector<GridCell>& cells = grid.cells.emplace_back(r.point_ran.size());
    for (std::size_t g = 0; g < cells.size(); ++g) {
      cells[g].n = r.point_ran[g];
      cells[g].n_failed = r.point_failed[g];
      cells[g].median.resize(metrics_.size());
    }
    // The succeeded runs grouped by grid point.
    std::vector<std::size_t> order(r.samples.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
      return r.samples[x] / per_point < r.samples[y] / per_point;
    });
    for (std::size_t first = 0; first < order.size();) {
      const std::uint64_t g = r.samples[order[first]] / per_point;
      std::size_t last = first;
      while (last < order.size() && r.samples[order[last]] / per_point == g) ++last;
      for (std::size_t m = 0; m < metrics_.size(); ++m) {
        std::vector<double> values;
        for (std::size_t i = first; i < last; ++i) values.push_back(r.values[m][order[i]]);
        cells[g].median[m] = Median(std::move(values));
      }
      first = last;
    }
  }
  return out;
}

StudyStatistics ComputeStatistics(const StudyExpansion& expansion, std::span<const SampleRow> rows,
                                  std::vector<std::size_t> metrics) {
  std::vector<std::size_t> order(rows.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return rows[a].sample < rows[b].sample; });
  StudyStatisticsBuilder builder(expansion, std::move(metrics));
  std::vector<SampleRow> sample;
  for (std::size_t i = 0; i < order.size(); ++i) {
    sample.push_back(rows[order[i]]);
    if (i + 1 == order.size() || rows[order[i + 1]].sample != sample[0].sample) {
      builder.Add(sample);
      sample.clear();
    }
  }
  return builder.Finish();
}

}  // namespace nonholo

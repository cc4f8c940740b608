// Sample rows of a study and their statistics (SPEC section 8.1).
#include "engine/studies/study_statistics.h"

#include <algorithm>
#include <boost/math/distributions/complement.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <boost/math/statistics/bivariate_statistics.hpp>
#include <boost/math/statistics/univariate_statistics.hpp>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace nonholo {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

constexpr SampleMetric kMetrics[kSampleMetricCount] = {{"e_q.table_norm", "m, rad"},
                                                       {"e_q.l2", "m s^1/2, rad s^1/2"},
                                                       {"e_q.rms", "m, rad"},
                                                       {"e_q.max", "m, rad"},
                                                       {"e_q.final", "m, rad"},
                                                       {"e_q.settling_time", "s"},
                                                       {"e_q.ultimate_bound", "m, rad"},
                                                       {"e_u.table_norm", "m/s, rad/s"},
                                                       {"e_u.l2", "m s^-1/2, rad s^-1/2"},
                                                       {"e_u.rms", "m/s, rad/s"},
                                                       {"e_u.max", "m/s, rad/s"},
                                                       {"e_u.final", "m/s, rad/s"},
                                                       {"e_u.settling_time", "s"},
                                                       {"e_u.ultimate_bound", "m/s, rad/s"},
                                                       {"tau.table_norm", "N m"},
                                                       {"tau.l2", "N m s^1/2"},
                                                       {"tau.rms", "N m"},
                                                       {"tau.max", "N m"},
                                                       {"tau.final", "N m"},
                                                       {"tau.settling_time", "s"},
                                                       {"tau.ultimate_bound", "N m"},
                                                       {"effort", "N^2 m^2 s"}};

/// The 7 scalars of one signal, in SampleMetrics() order, at `out`.
void PutSignal(const SignalMetrics& s, double* out) {
  out[0] = s.table_norm;
  out[1] = s.l2;
  out[2] = s.rms;
  out[3] = s.max;
  out[4] = s.final;
  out[5] = s.settling_time.value_or(kInf);
  out[6] = s.ultimate_bound;
}

}  // namespace

std::span<const SampleMetric, kSampleMetricCount> SampleMetrics() { return kMetrics; }

std::optional<std::size_t> FindSampleMetric(std::string_view name) {
  for (std::size_t i = 0; i < kSampleMetricCount; ++i) {
    if (kMetrics[i].name == name) return i;
  }
  return std::nullopt;
}

std::array<double, kSampleMetricCount> ScalarMetrics(const Metrics& m) {
  std::array<double, kSampleMetricCount> out{};
  PutSignal(m.e_q, &out[0]);
  PutSignal(m.e_u, &out[7]);
  PutSignal(m.tau, &out[14]);
  out[21] = m.effort;
  return out;
}

SampleRow MakeSampleRow(const Sample& sample, std::size_t controller, const RunResult& result) {
  SampleRow row;
  row.sample = sample.index;
  row.controller = controller;
  row.numbers = sample.numbers;
  row.values = sample.values;
  row.status = result.status;
  row.reason = result.reason;
  row.message = result.message;
  row.t_reached = result.t_reached;
  row.metrics = ScalarMetrics(result.metrics);
  row.t_norm = result.assumptions.t_norm;
  if (result.assumptions.tbar) row.assumption2 = result.assumptions.assumption2_holds;
  row.rhs_evals = result.stats.rhs_evals;
  row.wall_time = result.stats.wall_time;
  return row;
}

std::vector<SampleRow> RunSample(const StudyExpansion& expansion, std::uint64_t k,
                                 const RunOptions& options) {
  const Sample sample = expansion.Expand(k);
  const Scenario scenario = expansion.Materialize(sample);
  RunOptions metrics_only = options;
  metrics_only.record_series = false;  // a row holds scalars only
  std::vector<SampleRow> rows;
  for (std::size_t c = 0; c < scenario.controllers.size(); ++c) {
    rows.push_back(MakeSampleRow(sample, c, Simulate(scenario, c, metrics_only)));
  }
  return rows;
}

// ---------------------------------------------------------------------------------------------
// Elementary statistics.

std::optional<Interval> WilsonInterval(std::size_t x, std::size_t n, double z) {
  if (n == 0) return std::nullopt;
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(x) / nn;
  const double z2 = z * z;
  const double denominator = 1 + z2 / nn;
  const double centre = (p + z2 / (2 * nn)) / denominator;
  const double half = z / denominator * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn));
  // At x = 0 (x = n) centre and half width are equal in exact arithmetic; their rounded
  // difference is not, so the ends are set exactly.
  return Interval{x == 0 ? 0.0 : std::max(0.0, centre - half),
                  x == n ? 1.0 : std::min(1.0, centre + half)};
}

std::optional<Interval> MeanInterval(std::span<const double> values) {
  const std::size_t n = values.size();
  if (n < 2 ||
      !std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); })) {
    return std::nullopt;
  }
  const auto [mean, variance] =
      boost::math::statistics::mean_and_sample_variance(values.begin(), values.end());
  const boost::math::students_t t(static_cast<double>(n - 1));
  const double half = boost::math::quantile(boost::math::complement(t, 0.025)) *
                      std::sqrt(variance / static_cast<double>(n));
  return Interval{mean - half, mean + half};
}

double Quantile(std::span<const double> sorted, double q) {
  if (sorted.empty()) throw std::invalid_argument("Quantile of no values");
  const std::size_t n = sorted.size();
  const double h = static_cast<double>(n - 1) * q;
  const double below = std::floor(h);
  const std::size_t i = std::min(static_cast<std::size_t>(below), n - 1);
  const double a = sorted[i];
  const double b = sorted[std::min(i + 1, n - 1)];
  const double g = h - below;
  if (a == b || g == 0) return a;
  if (std::isinf(b)) return b;  // the limit of a + g (b - a), for g > 0
  if (std::isinf(a)) return a;
  const double diff = b - a;
  return g >= 0.5 ? b - diff * (1 - g) : a + diff * g;
}

namespace {

/// A column of values sorted: the values ascending, and each value's average rank.
struct Ranked {
  std::vector<double> sorted;
  std::vector<double> ranks;
};

Ranked Rank(std::span<const double> values) {
  const std::size_t n = values.size();
  std::vector<std::pair<double, std::size_t>> order(n);  // (value, index): one contiguous sort
  for (std::size_t i = 0; i < n; ++i) order[i] = {values[i], i};
  std::sort(order.begin(), order.end());
  Ranked out{std::vector<double>(n), std::vector<double>(n)};
  for (std::size_t first = 0; first < n;) {
    std::size_t last = first + 1;  // one past the run of values equal to order[first]'s
    while (last < n && order[last].first == order[first].first) ++last;
    const double rank = (static_cast<double>(first + 1) + static_cast<double>(last)) / 2;
    for (std::size_t i = first; i < last; ++i) {
      out.sorted[i] = order[i].first;
      out.ranks[order[i].second] = rank;
    }
    first = last;
  }
  return out;
}

/// Pearson's correlation of two rank vectors of one size; nullopt for fewer than 2 or a constant
/// one.
std::optional<double> RankCorrelation(const std::vector<double>& rx,
                                      const std::vector<double>& ry) {
  const auto constant = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [&](double e) { return e == v[0]; });
  };
  if (rx.size() < 2 || constant(rx) || constant(ry)) return std::nullopt;
  return boost::math::statistics::correlation_coefficient(rx, ry);
}

}  // namespace

std::vector<double> AverageRanks(std::span<const double> values) { return Rank(values).ranks; }

std::optional<double> SpearmanCorrelation(std::span<const double> x, std::span<const double> y) {
  if (x.size() != y.size()) throw std::invalid_argument("SpearmanCorrelation: sizes differ");
  return RankCorrelation(AverageRanks(x), AverageRanks(y));
}

Proportion MakeProportion(std::size_t x, std::size_t n) {
  Proportion p;
  p.count = x;
  p.n = n;
  if (n > 0) p.rate = static_cast<double>(x) / static_cast<double>(n);
  p.interval = WilsonInterval(x, n);
  return p;
}

// ---------------------------------------------------------------------------------------------
// Study statistics.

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

/// The median of values (not empty), by Quantile.
double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return Quantile(values, 0.5);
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

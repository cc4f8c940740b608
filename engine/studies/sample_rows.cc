/// @file sample_rows.cc
/// Sample rows: the scalar metrics of a run and the rows of one sample's runs.
#include "engine/studies/sample_rows.h"

#include <limits>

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

}  // namespace nonholo

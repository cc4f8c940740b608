// The study document <-> engine structs.
#include "server/json/study_json.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <span>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

#include "server/json/json_reader.h"
#include "server/json/run_json.h"
#include "server/json/scenario_json.h"

namespace nonholo {

using nlohmann::json;

namespace {

// ---------------------------------------------------------------------------------------------
// Designs: one entry per type, with how its fields are read and written.

void ReadGridDesign(ObjectReader&, Design*) {}
void WriteGridDesign(const Design&, json*) {}

void ReadRandomDesign(ObjectReader& r, Design* d) {
  std::int64_t n = 0;
  if (const json* v = r.Get("samples", true, "the number of samples (per grid point), >= 1");
      v && r.values().ReadInteger(*v, r.Pointer("samples"), 0, kMaxStudySeed, &n)) {
    d->samples = n;
  }
  if (const json* v = r.Get("seed");
      v && r.values().ReadInteger(*v, r.Pointer("seed"), 0, kMaxStudySeed, &n)) {
    d->seed = static_cast<std::uint64_t>(n);
  }
}
void WriteRandomDesign(const Design& d, json* out) {
  (*out)["samples"] = d.samples.value_or(0);
  (*out)["seed"] = d.seed;
}

void ReadOptimizeDesign(ObjectReader& r, Design* d) {
  Optimization& o = d->optimize;
  const ValueReader& v = r.values();
  std::int64_t n = 0;
  r.Read("algorithm", &o.algorithm);  // optional: bobyqa
  if (const json* e = r.Get("evaluations", true, "the budget of evaluations per controller, >= 1");
      e && v.ReadInteger(*e, r.Pointer("evaluations"), 0, kMaxStudySeed, &n)) {
    o.evaluations = n;
  }
  if (const json* e = r.Get("seed");
      e && v.ReadInteger(*e, r.Pointer("seed"), 0, kMaxStudySeed, &n)) {
    d->seed = static_cast<std::uint64_t>(n);
  }
  if (const json* terms =
          r.Get("objective", true, "[{\"metric\": \"e_q.table_norm\", \"weight\": 1}, ...]")) {
    if (!terms->is_array()) {
      v.Fail(r.Pointer("objective"),
             std::string("must be an array of {metric, weight} terms (got ") + terms->type_name() +
                 ")");
    } else {
      for (std::size_t t = 0; t < terms->size(); ++t) {
        ObjectReader term((*terms)[t], r.Pointer("objective") + "/" + std::to_string(t),
                          v.issues());
        if (!term.valid()) continue;
        ObjectiveTerm& out = o.objective.emplace_back();
        term.Read("metric", &out.metric, true, "a scalar sample metric, e.g. e_q.table_norm");
        term.Read("weight", &out.weight);
        term.RejectUnknown();
      }
    }
  }
  r.Read("aggregate", &o.aggregate);
  r.Read("inner", &o.inner);
  const auto integer = [&](std::string_view key, auto* out) {
    if (const json* e = r.Get(key); e && v.ReadInteger(*e, r.Pointer(key), 0, kMaxStudySeed, &n)) {
      *out = static_cast<std::remove_reference_t<decltype(*out)>>(n);
      return true;
    }
    return false;
  };
  std::int64_t inner_samples = 0;
  if (integer("inner_samples", &inner_samples)) o.inner_samples = inner_samples;
  integer("inner_seed", &o.inner_seed);
  integer("validation_samples", &o.validation_samples);
  integer("validation_seed", &o.validation_seed);
}
void WriteOptimizeDesign(const Design& d, json* out) {
  const Optimization& o = d.optimize;
  json terms = json::array();
  for (const ObjectiveTerm& t : o.objective) {
    terms.push_back({{"metric", t.metric}, {"weight", t.weight}});
  }
  (*out)["algorithm"] = o.algorithm;
  (*out)["evaluations"] = o.evaluations;
  (*out)["seed"] = d.seed;
  (*out)["objective"] = std::move(terms);
  (*out)["aggregate"] = o.aggregate;
  (*out)["inner"] = o.inner;
  if (o.inner_samples) (*out)["inner_samples"] = *o.inner_samples;
  (*out)["inner_seed"] = o.inner_seed;
  (*out)["validation_samples"] = o.validation_samples;
  (*out)["validation_seed"] = o.validation_seed;
}

struct DesignShape {
  std::string_view type;
  void (*read)(ObjectReader&, Design*);
  void (*write)(const Design&, json*);
};
constexpr DesignShape kDesignShapes[] = {
    {"grid", ReadGridDesign, WriteGridDesign},
    {"monte_carlo", ReadRandomDesign, WriteRandomDesign},
    {"latin_hypercube", ReadRandomDesign, WriteRandomDesign},
    {"sobol", ReadRandomDesign, WriteRandomDesign},
    {"sobol_indices", ReadRandomDesign, WriteRandomDesign},
    {"optimize", ReadOptimizeDesign, WriteOptimizeDesign},
};

const DesignShape* FindDesignShape(std::string_view type) {
  for (const DesignShape& shape : kDesignShapes) {
    if (shape.type == type) return &shape;
  }
  return nullptr;
}

void ReadDesign(ObjectReader& r, Design* d) {
  std::vector<std::string> allowed;
  for (const DesignShape& shape : kDesignShapes) allowed.emplace_back(shape.type);
  const DesignShape* shape = nullptr;
  if (r.Read("type", &d->type, true, "one of " + Join(allowed))) {
    shape = FindDesignShape(d->type);
    if (!shape) {
      r.values().Fail(r.Pointer("type"),
                      "unknown design '" + d->type + "'; allowed: " + Join(allowed));
    }
  }
  if (!shape) {
    r.GiveUp();  // without a type, the allowed fields are unknown
    return;
  }
  shape->read(r, d);
  r.set_context(" for design '" + d->type + "'");
}

// ---------------------------------------------------------------------------------------------
// Parameters.

/// The optional numbers of a distribution, in document order.
constexpr std::pair<std::string_view, std::optional<double> Distribution::*> kDistributionFields[] =
    {{"min", &Distribution::min}, {"max", &Distribution::max}, {"mean", &Distribution::mean},
     {"sd", &Distribution::sd},   {"mu", &Distribution::mu},   {"sigma", &Distribution::sigma}};

void ReadDistribution(ObjectReader& r, Distribution* d) {
  r.Read("type", &d->type, true, "one of " + Join(DistributionTypes()));
  for (const auto& [name, member] : kDistributionFields) {
    double x = 0;
    if (r.Read(name, &x)) d->*member = x;
  }
}

/// [first, last, count] of a linspace or geomspace (logspace).
bool ReadSpacing(const json& v, const std::string& pointer, const ValueReader& values,
                 Spacing* out) {
  if (!v.is_array() || v.size() != 3) {
    values.Fail(pointer,
                std::string("must be [first, last, count] (got ") +
                    (v.is_array() ? std::to_string(v.size()) + " entries" : v.type_name()) + ")");
    return false;
  }
  const bool first = values.Read(v[0], pointer + "/0", &out->first);
  const bool last = values.Read(v[1], pointer + "/1", &out->last);
  // At least 1 here; the upper bound is the limit on samples, checked with the study's limits.
  const bool count = values.ReadInteger(v[2], pointer + "/2", 1,
                                        std::numeric_limits<std::int64_t>::max(), &out->count);
  return first && last && count;
}

constexpr std::string_view kNumberKinds[] = {"values", "linspace", "geomspace", "logspace",
                                             "distribution"};

void ReadParameter(ObjectReader& r, Parameter* p) {
  r.Read("pointer", &p->pointer, true,
         "a JSON pointer to a numeric field of the base, e.g. \"/plant/m\"");
  r.Read("relative_to", &p->relative_to);
  std::vector<std::string_view> present;
  for (std::string_view kind : kNumberKinds) {
    const json* v = r.Get(kind);
    if (!v) continue;
    present.push_back(kind);
    const std::string at = r.Pointer(kind);
    if (present.size() > 1) {
      r.values().Fail(at,
                      "a parameter takes one of values, linspace, geomspace or distribution; "
                      "this one has '" +
                          std::string(present[0]) + "' already");
      continue;
    }
    if (kind == "values") {
      std::vector<double> list;
      if (r.values().Read(*v, at, &list)) p->values = std::move(list);
    } else if (kind == "distribution") {
      ObjectReader sub(*v, at, r.values().issues());
      if (!sub.valid()) continue;
      Distribution d;
      ReadDistribution(sub, &d);
      sub.RejectUnknown();
      p->values = std::move(d);
    } else {
      Spacing s;
      s.geometric = kind == "geomspace" || kind == "logspace";
      s.logspace = kind == "logspace";
      if (ReadSpacing(*v, at, r.values(), &s)) p->values = s;
    }
  }
  const json* min = r.Get("min");
  const json* max = r.Get("max");
  const json* scale = r.Get("scale");
  if (min || max || scale) {
    if (!present.empty()) {
      r.values().Fail(r.Pointer(min   ? "min"
                                : max ? "max"
                                      : "scale"),
                      "min, max and scale are the search range of a tuned field; this parameter "
                      "has '" +
                          std::string(present[0]) + "' already");
      return;
    }
    SearchRange range;
    if (!min || !max) {
      r.values().Fail(r.Pointer(min ? "max" : "min"),
                      "a tuned field needs both min and max (its search range)");
    }
    const bool ok_min = min && r.values().Read(*min, r.Pointer("min"), &range.min);
    const bool ok_max = max && r.values().Read(*max, r.Pointer("max"), &range.max);
    std::string name = "linear";
    if (scale && r.values().Read(*scale, r.Pointer("scale"), &name) && name != "linear" &&
        name != "log") {
      r.values().Fail(r.Pointer("scale"), "unknown scale '" + name + "'; allowed: linear, log");
    }
    range.log = name == "log";
    if (ok_min && ok_max) p->values = range;
    return;
  }
  if (present.empty()) {
    r.values().Fail(r.Pointer("values"),
                    "a parameter needs its numbers: one of values [x, ...], linspace [first, "
                    "last, count], geomspace [first, last, count], distribution {type, ...} or, "
                    "for a tuned field of design 'optimize', min and max");
  }
}

void ReadParameters(const json& list, const std::string& pointer, Issues* issues,
                    std::vector<Parameter>* out) {
  const ValueReader values(issues);
  if (!list.is_array()) {
    values.Fail(pointer,
                std::string("must be an array of parameters (got ") + list.type_name() + ")");
    return;
  }
  if (list.size() > kMaxStudyParameters) {
    values.Fail(pointer, "at most " + std::to_string(kMaxStudyParameters) + " parameters (got " +
                             std::to_string(list.size()) + ")");
    return;
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    Parameter& p = out->emplace_back();
    ObjectReader r(list[i], pointer + "/" + std::to_string(i), issues);
    if (!r.valid()) continue;
    ReadParameter(r, &p);
    r.RejectUnknown();
  }
}

json EncodeParameter(const Parameter& p) {
  json out = {{"pointer", p.pointer}};
  if (!p.relative_to.empty()) out["relative_to"] = p.relative_to;
  if (const auto* list = std::get_if<std::vector<double>>(&p.values)) {
    out["values"] = *list;
  } else if (const auto* s = std::get_if<Spacing>(&p.values)) {
    out[std::string(SpacingName(*s))] = {s->first, s->last, s->count};
  } else if (const auto* range = std::get_if<SearchRange>(&p.values)) {
    out["min"] = range->min;
    out["max"] = range->max;
    out["scale"] = range->log ? "log" : "linear";
  } else {
    const Distribution& d = std::get<Distribution>(p.values);
    json dist = {{"type", d.type}};
    for (const auto& [name, member] : kDistributionFields) {
      if (d.*member) dist[std::string(name)] = *(d.*member);
    }
    out["distribution"] = std::move(dist);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// The base.

/// Decodes the scenario `doc` into `out`, its issues pointed below `at`.
void ReadScenarioAt(const json& doc, const std::string& at, const PresetFiles& plants,
                    Issues* issues, Scenario* out) {
  DecodeResult decoded = DecodeScenario(doc, plants);
  for (ScenarioIssue& issue : decoded.issues) {
    issues->push_back({at + issue.pointer, std::move(issue.message)});
  }
  if (decoded.issues.empty()) *out = std::move(decoded.scenario);
}

void ReadBase(const json& base, const PresetLookup& presets, const PresetFiles& plants,
              Issues* issues, Scenario* out) {
  const ValueReader values(issues);
  if (!base.is_object()) {
    values.Fail("/base", std::string("must be a scenario document or {\"preset\": NAME} (got ") +
                             base.type_name() + ")");
    return;
  }
  if (!base.contains("preset")) return ReadScenarioAt(base, "/base", plants, issues, out);
  ObjectReader r(base, "/base", issues);
  std::string name;
  if (r.Read("preset", &name)) {
    std::optional<json> doc = presets ? presets(name) : std::nullopt;
    if (!doc) {
      values.Fail("/base/preset", "no scenario preset named '" + name + "'");
    } else {
      ReadScenarioAt(*doc, "/base", plants, issues, out);
    }
  }
  r.set_context(" beside \"preset\" (a base is a whole scenario document or only a preset)");
  r.RejectUnknown();
}

}  // namespace

StudyDecodeResult ReadStudy(const json& doc, const PresetLookup& presets,
                            const PresetFiles& plants) {
  Issues issues;
  StudyDecodeResult result;
  Study& s = result.study;
  ObjectReader top(doc, "", &issues);
  top.ReadText("name", &s.name, kMaxNameChars);
  top.ReadText("description", &s.description, kMaxDescriptionChars);
  if (const json* base =
          top.Get("base", true, "a scenario document or {\"preset\": NAME}, e.g. paper-cdc2022")) {
    ReadBase(*base, presets, plants, &issues, &s.base);
  }
  top.Object("design", false, [&](ObjectReader& r) { ReadDesign(r, &s.design); });
  if (const json* list = top.Get("parameters", true, "an array of parameters to vary")) {
    ReadParameters(*list, top.Pointer("parameters"), &issues, &s.parameters);
  }
  top.RejectUnknown();
  for (ScenarioIssue& issue : issues) {
    result.issues.push_back({std::move(issue.pointer), std::move(issue.message), {}, {}});
  }
  return result;
}

StudyDecodeResult DecodeStudy(const json& doc, const PresetLookup& presets,
                              const StudyLimits& limits, const PresetFiles& plants) {
  StudyDecodeResult result = ReadStudy(doc, presets, plants);
  // Every error at once: what was read is checked too, except where reading failed already:
  // not at all when the base or the design's type could not be read (every check would be in
  // doubt), and not the design or a parameter that had an error (a field that could not be
  // read stands at its default and would be reported twice).
  const auto under = [](const std::string& p, const std::string& root) {
    return p.starts_with(root) && (p.size() == root.size() || p[root.size()] == '/');
  };
  const auto scope = [](const std::string& p) {  // "/design", "/parameters/3", "/name", ...
    std::size_t end = p.find('/', 1);
    if (p.starts_with("/parameters/")) end = p.find('/', end + 1);
    return p.substr(0, end);
  };
  std::vector<std::string> failed;
  for (const StudyIssue& i : result.issues) {
    if (i.pointer.empty() || under(i.pointer, "/base") || under(i.pointer, "/design/type") ||
        i.pointer == "/design" || i.pointer == "/parameters") {
      return result;
    }
    failed.push_back(scope(i.pointer));
    // A parameter that could not be read also leaves the set of parameters in doubt.
    if (i.pointer.starts_with("/parameters/")) failed.push_back("/parameters");
  }
  for (StudyIssue& issue : ValidateStudy(result.study, limits)) {
    if (std::find(failed.begin(), failed.end(), scope(issue.pointer)) == failed.end()) {
      result.issues.push_back(std::move(issue));
    }
  }
  return result;
}

json EncodeStudy(const Study& study) {
  json design = {{"type", study.design.type}};
  if (const DesignShape* shape = FindDesignShape(study.design.type)) {
    shape->write(study.design, &design);
  }
  json parameters = json::array();
  for (const Parameter& p : study.parameters) parameters.push_back(EncodeParameter(p));
  return {{"name", study.name},
          {"description", study.description},
          {"base", EncodeScenario(study.base)},
          {"design", std::move(design)},
          {"parameters", std::move(parameters)}};
}

// ---------------------------------------------------------------------------------------------
// API bodies.

namespace {

json OrNull(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

json Timestamp(const std::optional<std::int64_t>& ms) {
  return ms ? json(FormatTimestamp(*ms)) : json(nullptr);
}

std::string MetricName(std::size_t m) { return std::string(SampleMetrics()[m].name); }

/// Samples a study of N samples runs as shard `index` of `count`.
std::int64_t ShardSamples(std::int64_t n, std::int64_t index, std::int64_t count) {
  if (count <= 1) return n;
  return index < n ? (n - index + count - 1) / count : 0;
}

/// A value per grid point as an array (one parameter) or a matrix (two, the first the rows).
template <class F>
json GridArray(const GridTable& grid, F value) {
  const std::size_t cols = grid.axes.back().size();
  if (grid.axes.size() == 1) {
    json row = json::array();
    for (std::size_t g = 0; g < cols; ++g) row.push_back(value(g));
    return row;
  }
  json matrix = json::array();
  for (std::size_t i = 0; i < grid.axes[0].size(); ++i) {
    json row = json::array();
    for (std::size_t j = 0; j < cols; ++j) row.push_back(value(i * cols + j));
    matrix.push_back(std::move(row));
  }
  return matrix;
}

json EncodeProportion(const Proportion& p) {
  return {{"p", OrNull(p.rate)},
          {"lo", p.interval ? json(p.interval->low) : json(nullptr)},
          {"hi", p.interval ? json(p.interval->high) : json(nullptr)}};
}

json EncodeMetricSummary(const MetricSummary& m, const Ecdf& ecdf,
                         const std::vector<std::optional<double>>& spearman, const Study& study) {
  json rho = json::object();
  for (std::size_t p = 0; p < study.parameters.size() && p < spearman.size(); ++p) {
    rho[study.parameters[p].pointer] = OrNull(spearman[p]);
  }
  const auto sample = [](const std::optional<std::uint64_t>& k) {
    return k ? json(*k) : json(nullptr);
  };
  return {{"n", m.n},
          {"n_infinite", m.n_infinite},
          {"mean", OrNull(m.mean)},
          {"mean_lo", m.mean_interval ? json(m.mean_interval->low) : json(nullptr)},
          {"mean_hi", m.mean_interval ? json(m.mean_interval->high) : json(nullptr)},
          {"min", OrNull(m.min)},
          {"p5", OrNull(m.p5)},
          {"p25", OrNull(m.p25)},
          {"median", OrNull(m.median)},
          {"p75", OrNull(m.p75)},
          {"p95", OrNull(m.p95)},
          {"max", OrNull(m.max)},
          {"argmin", sample(m.argmin)},
          {"argmax", sample(m.argmax)},
          {"ecdf", {{"x", ecdf.x}, {"p", ecdf.p}}},
          {"spearman", std::move(rho)}};
}

/// Controller c's sensitivity to the varied parameters, as bar charts draw it: per metric a
/// value per parameter, in the parameters' order.
json EncodeSensitivity(const StudyReport& report, const Study& study, std::size_t c) {
  const StudyStatistics& st = report.statistics;
  const ControllerStatistics& cs = st.controllers.at(c);
  json pointers = json::array();
  json inputs = json::array();
  for (const Parameter& p : study.parameters) {
    pointers.push_back(p.pointer);
    if (std::holds_alternative<Distribution>(p.values)) inputs.push_back(p.pointer);
  }
  json spearman = json::object();
  for (std::size_t i = 0; i < st.metrics.size(); ++i) {
    json rho = json::array();
    for (const auto& per_parameter : cs.spearman) rho.push_back(OrNull(per_parameter.at(i)));
    spearman[MetricName(st.metrics[i])] = std::move(rho);
  }
  json sobol = nullptr;
  if (c < report.sobol.size()) {
    json per_metric = json::object();
    for (std::size_t i = 0; i < st.metrics.size(); ++i) {
      const std::optional<SobolIndices>& s = report.sobol[c].at(i);
      if (!s) {
        per_metric[MetricName(st.metrics[i])] = nullptr;
        continue;
      }
      json first = json::array(), first_lo = json::array(), first_hi = json::array();
      json total = json::array(), total_lo = json::array(), total_hi = json::array();
      for (const SobolIndex& x : s->inputs) {
        first.push_back(x.first);
        first_lo.push_back(x.first_interval.low);
        first_hi.push_back(x.first_interval.high);
        total.push_back(x.total);
        total_lo.push_back(x.total_interval.low);
        total_hi.push_back(x.total_interval.high);
      }
      per_metric[MetricName(st.metrics[i])] = {
          {"n", s->n},      {"first", first},       {"first_lo", first_lo}, {"first_hi", first_hi},
          {"total", total}, {"total_lo", total_lo}, {"total_hi", total_hi}};
    }
    sobol = {{"parameters", std::move(inputs)}, {"metrics", std::move(per_metric)}};
  }
  return {{"parameters", std::move(pointers)},
          {"spearman", std::move(spearman)},
          {"sobol", std::move(sobol)}};
}

json EncodePairedMetric(const PairedMetric& pm) {
  const json rate = EncodeProportion(pm.win_rate);
  return {{"n", pm.n},        {"wins", pm.wins},       {"losses", pm.losses},
          {"ties", pm.ties},  {"win_rate", rate["p"]}, {"lo", rate["lo"]},
          {"hi", rate["hi"]}, {"n_ratio", pm.n_ratio}, {"median_ratio", OrNull(pm.median_ratio)}};
}

void AppendCsvText(std::string& out, const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) {
    out += text;
    return;
  }
  out += '"';
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

}  // namespace

json EncodeShards(const std::vector<ShardStatus>& shards) {
  json out = json::array();
  for (const ShardStatus& s : shards) {
    out.push_back({{"index", s.index},
                   {"state", ToString(s.state)},
                   {"samples", s.samples},
                   {"samples_done", s.samples_done},
                   {"job", s.job.empty() ? json(nullptr) : json(s.job)}});
  }
  return out;
}

json EncodeStudySummary(const StudyRecord& record, const Study& study) {
  json controllers = json::array();
  for (std::size_t c = 0; c < study.base.controllers.size(); ++c) {
    const ControllerConfig& cfg = study.base.controllers[c];
    controllers.push_back({{"index", c}, {"type", ControllerType(cfg)}, {"label", cfg.label}});
  }
  json parameters = json::array();
  Scenario probe = study.base;
  for (const Parameter& p : study.parameters) {
    parameters.push_back(
        {{"pointer", p.pointer},
         {"unit", FindNumericLeaf(probe, p.pointer).unit},
         {"relative_to", p.relative_to.empty() ? json(nullptr) : json(p.relative_to)}});
  }
  std::int64_t succeeded = 0, failed = 0;
  json by_reason = json::object();
  for (const StudyCount& c : record.counts) {
    if (c.status == "succeeded") {
      succeeded += c.n;
    } else {
      failed += c.n;
      by_reason[c.reason] = c.n;
    }
  }
  const std::int64_t runs = ShardSamples(record.samples, record.shard_index, record.shard_count);
  json warnings = json::array();
  for (const StudyIssue& w : StudyWarnings(study)) {
    warnings.push_back({{"pointer", w.pointer}, {"message", w.message}});
  }
  return {{"id", record.id},
          {"name", record.name},
          {"description", record.description},
          {"design", record.design},
          {"status", ToString(record.state)},
          {"samples", record.samples},
          {"samples_done", record.samples_done},
          {"progress", runs > 0 ? std::min(1.0, static_cast<double>(record.samples_done) /
                                                    static_cast<double>(runs))
                                : 1.0},
          {"controllers", std::move(controllers)},
          {"parameters", std::move(parameters)},
          {"counts", {{"succeeded", succeeded}, {"failed", failed}, {"by_reason", by_reason}}},
          {"created_at", FormatTimestamp(record.created_ms)},
          {"started_at", Timestamp(record.started_ms)},
          {"finished_at", Timestamp(record.finished_ms)},
          {"error", record.error_reason.empty() ? json(nullptr)
                                                : json({{"reason", record.error_reason},
                                                        {"message", record.error_message}})},
          {"executor", record.executor},
          {"shard", {{"index", record.shard_index}, {"count", record.shard_count}}},
          {"tuned_job_id", record.tuned_job_id ? json(*record.tuned_job_id) : json(nullptr)},
          {"validation_study_id",
           record.validation_study_id ? json(*record.validation_study_id) : json(nullptr)},
          {"warnings", std::move(warnings)}};
}

json EncodeUnreadableStudySummary(const StudyRecord& record, const std::string& why) {
  json summary = EncodeStudySummary(record, Study{});
  summary["error"] = {{"reason", "unreadable"}, {"message", why}};
  return summary;
}

json EncodeStudyStatistics(const StudyReport& report, const Study& study,
                           const std::vector<std::size_t>& grid_metrics) {
  const StudyStatistics& st = report.statistics;
  json names = json::array();
  for (std::size_t m : st.metrics) names.push_back(MetricName(m));
  json controllers = json::array();
  for (std::size_t c = 0; c < st.controllers.size(); ++c) {
    const ControllerStatistics& cs = st.controllers[c];
    const ControllerConfig& cfg = study.base.controllers.at(c);
    json by_reason = json::object();
    for (const auto& [reason, n] : cs.failed_by_reason) by_reason[ToString(reason)] = n;
    json metrics = json::object();
    for (std::size_t i = 0; i < st.metrics.size(); ++i) {
      std::vector<std::optional<double>> rho;
      for (const auto& per_parameter : cs.spearman) rho.push_back(per_parameter.at(i));
      metrics[MetricName(st.metrics[i])] =
          EncodeMetricSummary(cs.metrics[i], report.ecdf.at(c).at(i), rho, study);
    }
    controllers.push_back(
        {{"index", c},
         {"label", cfg.label},
         {"type", ControllerType(cfg)},
         {"n", cs.n},
         {"n_succeeded", cs.n_succeeded},
         {"n_failed", cs.n_failed},
         {"failed_by_reason", std::move(by_reason)},
         {"failure_rate", EncodeProportion(cs.failure_rate)},
         {"assumption2_fraction", cs.assumption2 ? OrNull(cs.assumption2->rate) : json(nullptr)},
         {"metrics", std::move(metrics)},
         {"sensitivity", EncodeSensitivity(report, study, c)}});
  }
  json paired = json::array();
  for (const PairStatistics& pair : st.pairs) {
    json metrics = json::object();
    for (std::size_t i = 0; i < st.metrics.size(); ++i) {
      metrics[MetricName(st.metrics[i])] = EncodePairedMetric(pair.metrics[i]);
    }
    paired.push_back({{"a", pair.a}, {"b", pair.b}, {"metrics", std::move(metrics)}});
  }
  json grid = nullptr;
  if (st.grid) {
    const GridTable& g = *st.grid;
    json pointers = json::array();
    for (std::size_t p : g.parameters) pointers.push_back(study.parameters.at(p).pointer);
    json cells = json::object();
    for (std::size_t m : grid_metrics) {
      const auto i = static_cast<std::size_t>(std::find(st.metrics.begin(), st.metrics.end(), m) -
                                              st.metrics.begin());
      if (i == st.metrics.size()) continue;
      json per_controller = json::array();
      for (const std::vector<GridCell>& c : g.cells) {
        per_controller.push_back(
            GridArray(g, [&](std::size_t at) { return OrNull(c[at].median[i]); }));
      }
      cells[MetricName(m)] = std::move(per_controller);
    }
    json failed = json::array();
    for (const std::vector<GridCell>& c : g.cells) {
      failed.push_back(GridArray(g, [&](std::size_t at) { return c[at].n_failed; }));
    }
    json boundary = nullptr;
    if (!report.tbar_boundary.empty()) {
      boundary = json::array();
      for (const auto& [x, y] : report.tbar_boundary) boundary.push_back({x, y});
    }
    grid = {{"parameters", std::move(pointers)},
            {"values", g.axes},
            {"cells", std::move(cells)},
            {"failed", std::move(failed)},
            {"tbar_boundary", std::move(boundary)}};
  }
  json tuning = nullptr;
  if (!report.tuning.empty()) {
    const auto finite = [](const std::vector<double>& v) {
      json out = json::array();
      for (double x : v) out.push_back(std::isfinite(x) ? json(x) : json(nullptr));
      return out;
    };
    tuning = json::array();
    for (std::size_t c = 0; c < report.tuning.size(); ++c) {
      const TuningSeries& t = report.tuning[c];
      json pointers = json::array();
      for (std::size_t i : t.parameters) pointers.push_back(study.parameters.at(i).pointer);
      tuning.push_back(
          {{"index", c},
           {"label", study.base.controllers.at(c).label},
           {"parameters", std::move(pointers)},
           {"start_gains", t.start_gains},
           {"best_gains", t.best_gains.empty() ? json(nullptr) : json(t.best_gains)},
           {"best_objective",
            std::isfinite(t.best_objective) ? json(t.best_objective) : json(nullptr)},
           {"best_evaluation", t.best_evaluation ? json(*t.best_evaluation) : json(nullptr)},
           {"evaluations", t.evaluations},
           {"evaluation", t.evaluation},
           {"objective", finite(t.objective)},
           {"best_so_far", finite(t.best_so_far)}});
    }
  }
  return {{"samples", report.samples_done},
          {"metrics", std::move(names)},
          {"controllers", std::move(controllers)},
          {"paired", std::move(paired)},
          {"grid", std::move(grid)},
          {"tuning", std::move(tuning)}};
}

json EncodeStudyComparison(const StudyComparison& comparison) {
  const std::size_t m = comparison.metric;
  json studies = json::array();
  for (const ComparedStudy& s : comparison.studies) {
    const StudyStatistics& st = s.report->statistics;
    const auto at = static_cast<std::size_t>(std::find(st.metrics.begin(), st.metrics.end(), m) -
                                             st.metrics.begin());
    json controllers = json::array();
    for (std::size_t c = 0; c < st.controllers.size(); ++c) {
      const ControllerStatistics& cs = st.controllers[c];
      const ControllerConfig& cfg = s.study.base.controllers.at(c);
      const Ecdf& ecdf = s.report->ecdf.at(c).at(at);
      controllers.push_back({{"index", c},
                             {"label", cfg.label},
                             {"type", ControllerType(cfg)},
                             {"n", cs.n},
                             {"n_succeeded", cs.n_succeeded},
                             {"n_failed", cs.n_failed},
                             {"median", OrNull(cs.metrics.at(at).median)},
                             {"ecdf", {{"x", ecdf.x}, {"p", ecdf.p}}}});
    }
    studies.push_back({{"id", s.record.id},
                       {"name", s.record.name},
                       {"state", ToString(s.record.state)},
                       {"design", s.record.design},
                       {"samples", s.record.samples},
                       {"samples_done", s.report->samples_done},
                       {"controllers", std::move(controllers)}});
  }
  json paired = nullptr;
  if (!comparison.unpaired) {
    paired = json::array();
    for (const StudyPairing& p : comparison.pairs) {
      paired.push_back(
          {{"a",
            {{"study", comparison.studies[p.study_a].record.id}, {"controller", p.controller_a}}},
           {"b",
            {{"study", comparison.studies[p.study_b].record.id}, {"controller", p.controller_b}}},
           {"statistics", EncodePairedMetric(p.metric)}});
    }
  }
  return {{"metric", MetricName(m)},
          {"unit", std::string(SampleMetrics()[m].unit)},
          {"studies", std::move(studies)},
          {"paired", std::move(paired)},
          {"reason", comparison.unpaired ? json(*comparison.unpaired) : json(nullptr)}};
}

json EncodeSampleRow(const SampleRow& row, const Study& study) {
  const bool failed = row.status == RunStatus::kFailed;
  json metrics = json::object();
  json partial = failed ? json::object() : json(nullptr);
  for (std::size_t m = 0; m < kSampleMetricCount; ++m) {
    const double v = row.metrics[m];
    const json number = std::isfinite(v) ? json(v) : json(nullptr);
    metrics[MetricName(m)] = failed ? json(nullptr) : number;
    if (failed) partial[MetricName(m)] = number;
  }
  return {
      {"sample", row.sample},
      {"controller", row.controller},
      {"label", study.base.controllers.at(row.controller).label},
      {"status", ToString(row.status)},
      {"reason", row.reason == FailureReason::kNone ? json(nullptr) : json(ToString(row.reason))},
      {"message", row.message.empty() ? json(nullptr) : json(row.message)},
      {"t_reached", row.t_reached},
      {"parameters", row.values},
      {"metrics", std::move(metrics)},
      {"partial_metrics", std::move(partial)},
      {"t_norm", row.t_norm},
      {"assumption2_holds", row.assumption2 ? json(*row.assumption2) : json(nullptr)},
      {"rhs_evals", row.rhs_evals},
      {"wall_time", row.wall_time},
      {"objective",
       row.objective && std::isfinite(*row.objective) ? json(*row.objective) : json(nullptr)}};
}

json EncodeSamplePage(const std::vector<SampleRow>& rows, const Study& study,
                      const std::optional<std::string>& next_cursor) {
  json pointers = json::array();
  for (const Parameter& p : study.parameters) pointers.push_back(p.pointer);
  json metrics = json::array();
  for (std::size_t m = 0; m < kSampleMetricCount; ++m) metrics.push_back(MetricName(m));
  json samples = json::array();
  for (const SampleRow& row : rows) samples.push_back(EncodeSampleRow(row, study));
  return {{"parameters", std::move(pointers)},
          {"metrics", std::move(metrics)},
          {"samples", std::move(samples)},
          {"next_cursor", next_cursor ? json(*next_cursor) : json(nullptr)}};
}

std::string StudyCsvHeader(const Study& study) {
  std::string out = "sample,controller,label,status,reason,t_reached";
  for (const Parameter& p : study.parameters) {
    out += ',';
    AppendCsvText(out, p.pointer);
  }
  for (std::size_t m = 0; m < kSampleMetricCount; ++m) {
    out += ',';
    out += SampleMetrics()[m].name;
  }
  return out + ",t_norm,assumption2_holds,rhs_evals,wall_time\n";
}

void AppendStudyCsvRow(std::string& out, const SampleRow& row, const Study& study) {
  out += std::to_string(row.sample) + ',' + std::to_string(row.controller) + ',';
  AppendCsvText(out, study.base.controllers.at(row.controller).label);
  out += ',' + ToString(row.status) + ',' + ToString(row.reason) + ',';
  AppendCsvNumber(out, row.t_reached);
  for (double v : row.values) {
    out += ',';
    AppendCsvNumber(out, v);
  }
  for (double v : row.metrics) {
    out += ',';
    // A failed run's metrics cover only [0, t_reached]: empty cells, not numbers to average.
    if (row.status != RunStatus::kFailed) AppendCsvNumber(out, v);
  }
  out += ',';
  AppendCsvNumber(out, row.t_norm);
  out += row.assumption2 ? (*row.assumption2 ? ",true," : ",false,") : ",,";
  out += std::to_string(row.rhs_evals) + ',';
  AppendCsvNumber(out, row.wall_time);
  out += '\n';
}

json EncodeScatter(const std::string& x, const std::string& y, const Study& study,
                   const std::vector<ScatterSeries>& series) {
  json controllers = json::array();
  for (std::size_t c = 0; c < series.size(); ++c) {
    const ScatterSeries& s = series[c];
    json ys = json::array();
    for (double v : s.y) ys.push_back(std::isfinite(v) ? json(v) : json(nullptr));
    controllers.push_back({{"index", c},
                           {"label", study.base.controllers.at(c).label},
                           {"n_succeeded", s.n_succeeded},
                           {"n_failed", s.n_failed},
                           {"sample", s.sample},
                           {"x", s.x},
                           {"y", std::move(ys)},
                           {"failed", s.failed}});
  }
  return {{"x", x}, {"y", y}, {"controllers", std::move(controllers)}};
}

namespace {

/// An end of an allowed range: null when unbounded.
json EndOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

json EncodeNumericFields(const std::vector<NumericField>& fields) {
  json out = json::array();
  for (const NumericField& f : fields) {
    const FieldRange& a = f.allowed;
    json field = {{"pointer", f.pointer},
                  {"description", f.description},
                  {"unit", f.unit},
                  {"value", f.value},
                  {"default", OrNull(f.default_value)},
                  {"min", f.min},
                  {"max", f.max},
                  {"log_scale", f.log_scale},
                  {"integer", f.integer},
                  {"allowed",
                   {{"min", EndOrNull(a.lo)},
                    {"min_open", std::isfinite(a.lo) && a.lo_open},
                    {"max", EndOrNull(a.hi)},
                    {"max_open", std::isfinite(a.hi) && a.hi_open},
                    {"nonzero", a.nonzero},
                    {"text", Describe(a)}}}};
    if (f.nominal) field["nominal"] = *f.nominal;
    out.push_back(std::move(field));
  }
  return out;
}

}  // namespace nonholo

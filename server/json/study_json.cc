// The study document <-> engine structs.
#include "server/json/study_json.h"

#include <algorithm>
#include <span>
#include <string_view>
#include <utility>
#include <variant>

#include "server/json/json_reader.h"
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

/// [first, last, count] of a linspace or logspace.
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
  const bool count = values.ReadInteger(v[2], pointer + "/2", 0, kMaxStudySeed, &out->count);
  return first && last && count;
}

constexpr std::string_view kNumberKinds[] = {"values", "linspace", "logspace", "distribution"};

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
                      "a parameter takes one of values, linspace, logspace or distribution; "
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
      s.geometric = kind == "logspace";
      if (ReadSpacing(*v, at, r.values(), &s)) p->values = s;
    }
  }
  if (present.empty()) {
    r.values().Fail(r.Pointer("values"),
                    "a parameter needs its numbers: one of values [x, ...], linspace [first, "
                    "last, count], logspace [first, last, count] or distribution {type, ...}");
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
    out[s->geometric ? "logspace" : "linspace"] = {s->first, s->last, s->count};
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
void ReadScenarioAt(const json& doc, const std::string& at, Issues* issues, Scenario* out) {
  DecodeResult decoded = DecodeScenario(doc);
  for (ScenarioIssue& issue : decoded.issues) {
    issues->push_back({at + issue.pointer, std::move(issue.message)});
  }
  if (decoded.issues.empty()) *out = std::move(decoded.scenario);
}

void ReadBase(const json& base, const PresetLookup& presets, Issues* issues, Scenario* out) {
  const ValueReader values(issues);
  if (!base.is_object()) {
    values.Fail("/base", std::string("must be a scenario document or {\"preset\": NAME} (got ") +
                             base.type_name() + ")");
    return;
  }
  if (!base.contains("preset")) return ReadScenarioAt(base, "/base", issues, out);
  ObjectReader r(base, "/base", issues);
  std::string name;
  if (r.Read("preset", &name)) {
    std::optional<json> doc = presets ? presets(name) : std::nullopt;
    if (!doc) {
      values.Fail("/base/preset", "no scenario preset named '" + name + "'");
    } else {
      ReadScenarioAt(*doc, "/base", issues, out);
    }
  }
  r.set_context(" beside \"preset\" (a base is a whole scenario document or only a preset)");
  r.RejectUnknown();
}

}  // namespace

StudyDecodeResult ReadStudy(const json& doc, const PresetLookup& presets) {
  Issues issues;
  StudyDecodeResult result;
  Study& s = result.study;
  ObjectReader top(doc, "", &issues);
  top.Read("name", &s.name);
  top.Read("description", &s.description);
  if (const json* base =
          top.Get("base", true, "a scenario document or {\"preset\": NAME}, e.g. paper-cdc2022")) {
    ReadBase(*base, presets, &issues, &s.base);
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
                              const StudyLimits& limits) {
  StudyDecodeResult result = ReadStudy(doc, presets);
  if (result.issues.empty()) result.issues = ValidateStudy(result.study, limits);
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

}  // namespace nonholo

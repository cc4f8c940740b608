// The scenario document <-> engine structs, and the result objects as JSON.
#include "server/json/scenario_json.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <type_traits>
#include <utility>
#include <variant>

#include "engine/scenario/scenario_fields.h"
#include "engine/simulation/registry.h"
#include "server/json/json_reader.h"
#include "server/json/plant_json.h"

namespace nonholo {

using nlohmann::json;

namespace {

// ---------------------------------------------------------------------------------------------
// Parsing with limits.

/// A SAX handler that builds the DOM like nlohmann's own, and also tracks the JSON pointer of
/// the value being read, limits the nesting depth and rejects duplicate keys.
class LimitedDomBuilder {
 public:
  explicit LimitedDomBuilder(int max_depth) : max_depth_(max_depth) {}

  bool null() { return Put(nullptr); }
  bool boolean(bool v) { return Put(v); }
  bool number_integer(json::number_integer_t v) { return Put(v); }
  bool number_unsigned(json::number_unsigned_t v) { return Put(v); }
  bool number_float(json::number_float_t v, const json::string_t& literal) {
    // strtod gives 0 for a literal below the smallest subnormal double: refuse it rather than
    // let 1e-400 pass as 0. (A document that is a bare number is refused later, as no object.)
    if (!stack_.empty() && v == 0 &&
        std::any_of(literal.begin(), literal.begin() + MantissaEnd(literal),
                    [](char c) { return c >= '1' && c <= '9'; })) {
      return Fail(NextPointer(),
                  "number " + literal + " is below the smallest positive double (4.9e-324)");
    }
    return Put(v);
  }
  bool string(json::string_t& v) { return Put(std::move(v)); }
  bool binary(json::binary_t& v) { return Put(std::move(v)); }
  bool start_object(std::size_t) { return Open(json::object()); }
  bool start_array(std::size_t) { return Open(json::array()); }
  bool end_object() { return Close(); }
  bool end_array() { return Close(); }

  bool key(json::string_t& k) {
    if (stack_.back().value->contains(k)) {
      return Fail(PointerTo(stack_.size() - 1) + "/" + EscapeToken(k), "duplicate key '" + k + "'");
    }
    stack_.back().key = std::move(k);
    return true;
  }

  bool parse_error(std::size_t position, const std::string& last_token, const json::exception& ex) {
    result_.position = position;
    std::string what = ex.what();
    // Drop the "[json.exception.parse_error.101] " prefix; the rest says line and column.
    if (const auto end = what.find("] ");
        what.starts_with("[json.exception") && end != std::string::npos) {
      what.erase(0, end + 2);
    }
    // NaN, Infinity, -Infinity (nan, inf) as a value: what the lexer read of them, after the
    // separator and white space that the token string may still hold ('"Ic": N').
    std::string_view read = last_token;
    if (const auto sep = read.find_last_of(":,["); sep != std::string_view::npos) {
      read.remove_prefix(sep + 1);
    }
    while (!read.empty() && (read.front() == ' ' || read.front() == '\t' || read.front() == '\n' ||
                             read.front() == '\r')) {
      read.remove_prefix(1);
    }
    const bool non_finite =
        read == "N" || read == "I" || read == "-I" || read == "na" || read == "i" || read == "-i";
    if (ex.id == 101 && non_finite) {
      result_.pointer = NextPointer();
      what += "; NaN and Infinity are not JSON numbers: give a finite number";
    }
    if (ex.id == 406) {  // a number out of double range, e.g. 1e999
      result_.pointer = NextPointer();
      what = "number " + last_token + " is out of double range (largest 1.7976931348623157e+308)";
    }
    result_.error = std::move(what);
    return false;
  }

  ParseResult Take(bool ok) {
    if (ok) result_.value = std::move(root_);
    return std::move(result_);
  }

 private:
  struct Frame {
    json* value;
    std::string key;  ///< the current key, for an object
  };

  /// The pointer of the open container at depth `depth` (0: the root; stack_.size(): the
  /// value that the parser is about to produce).
  std::string PointerTo(std::size_t depth) const {
    std::string out;
    for (std::size_t i = 0; i < depth; ++i) {
      const json& v = *stack_[i].value;
      // Inside an array, the open child is the last element; the next value goes after it.
      const std::size_t index = v.size() - (i + 1 < stack_.size() ? 1 : 0);
      out += '/';
      out += v.is_array() ? std::to_string(index) : EscapeToken(stack_[i].key);
    }
    return out;
  }
  std::string NextPointer() const { return PointerTo(stack_.size()); }

  /// Length of the mantissa of a JSON number literal (up to its exponent, if any).
  static std::size_t MantissaEnd(const std::string& literal) {
    const std::size_t e = literal.find_first_of("eE");
    return e == std::string::npos ? literal.size() : e;
  }

  bool Fail(std::string pointer, std::string message) {
    result_.pointer = std::move(pointer);
    result_.error = std::move(message);
    return false;
  }

  json* Place(json&& v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    json& parent = *stack_.back().value;
    if (parent.is_array()) {
      parent.push_back(std::move(v));
      return &parent.back();
    }
    json& slot = parent[stack_.back().key];
    slot = std::move(v);
    return &slot;
  }

  bool Put(json&& v) {
    Place(std::move(v));
    return true;
  }

  bool Open(json&& container) {
    if (static_cast<int>(stack_.size()) >= max_depth_) {
      return Fail(NextPointer(),
                  "nesting deeper than " + std::to_string(max_depth_) + " arrays/objects");
    }
    stack_.push_back({Place(std::move(container)), {}});
    return true;
  }

  bool Close() {
    stack_.pop_back();
    return true;
  }

  int max_depth_;
  json root_;
  std::vector<Frame> stack_;
  ParseResult result_;
};

// ---------------------------------------------------------------------------------------------
// Field tables: the engine's (engine/scenario/scenario_fields.h), used both to decode and to
// encode. The "type" fields of the plant, the reference and the controllers are read and
// written separately: they are required and select the other fields.

namespace t = scenario_fields;

/// A field table; in function parameters, T is deduced from the struct argument.
template <class T>
using FieldsArg = std::type_identity_t<std::span<const Field<T>>>;

constexpr std::pair<ModelKnowledge, std::string_view> kKnowledgeNames[] = {
    {ModelKnowledge::kNominal, "nominal"}, {ModelKnowledge::kExact, "exact"}};

// ---------------------------------------------------------------------------------------------
// Decoding.

void ReadReference(ObjectReader& r, ReferenceConfig* out) {
  const std::string allowed = Join(ReferenceTypes());
  const scenario_fields::ReferenceShape* shape = nullptr;
  if (r.Read("type", &out->type, true, "one of " + allowed)) {
    shape = FindReferenceShape(out->type);
    if (!shape) {
      r.values().Fail(r.Pointer("type"), "unknown type '" + out->type + "'; allowed: " + allowed);
    }
  }
  if (!shape) {
    r.GiveUp();  // without a type, the allowed fields are unknown
    return;
  }
  r.ReadFields(shape->fields, out);
  r.set_context(" for reference type '" + out->type + "'");
}

/// Makes `c->params` hold the alternative whose type name is `type`; false if there is none.
template <std::size_t I = 0>
bool EmplaceParams(const std::string& type, ControllerConfig* c) {
  if constexpr (I < std::variant_size_v<decltype(c->params)>) {
    c->params.emplace<I>();
    return ControllerType(*c) == type || EmplaceParams<I + 1>(type, c);
  } else {
    return false;
  }
}

void ReadControllers(const json& list, const std::string& pointer, Issues* issues,
                     std::vector<ControllerConfig>* out) {
  ValueReader values(issues);
  if (!list.is_array()) {
    values.Fail(pointer,
                std::string("must be an array of controllers (got ") + list.type_name() + ")");
    return;
  }
  if (list.size() > kMaxControllers) {
    values.Fail(pointer, "at most " + std::to_string(kMaxControllers) + " controllers (got " +
                             std::to_string(list.size()) + ")");
    return;
  }
  const std::string allowed = Join(ControllerTypes());
  for (std::size_t i = 0; i < list.size(); ++i) {
    // A placeholder keeps the indices of the later controllers; it is never used when the
    // decode reported an issue.
    ControllerConfig& c = out->emplace_back();
    ObjectReader r(list[i], pointer + "/" + std::to_string(i), issues);
    if (!r.valid()) continue;
    std::string type;
    if (!r.Read("type", &type, true, "one of " + allowed)) continue;
    if (!EmplaceParams(type, &c)) {
      values.Fail(r.Pointer("type"), "unknown type '" + type + "'; allowed: " + allowed);
      c = ControllerConfig{};
      continue;
    }
    if (!r.ReadText("label", &c.label, kMaxNameChars)) c.label = type;
    std::visit([&](auto& params) { r.ReadFields(ControllerFields(params), &params); }, c.params);
    r.set_context(" for controller type '" + type + "'");
    r.RejectUnknown();
  }
}

// ---------------------------------------------------------------------------------------------
// Encoding.

json ToJson(double v) { return v; }
json ToJson(const std::vector<double>& v) { return v; }
json ToJson(const std::string& v) { return v; }
json ToJson(bool v) { return v; }
json ToJson(const std::map<std::string, double>& v) { return json(v); }
json ToJson(const std::map<std::string, std::string>& v) { return json(v); }
json ToJson(ModelKnowledge v) {
  for (const auto& [value, name] : kKnowledgeNames) {
    if (value == v) return std::string(name);
  }
  return nullptr;
}

template <class T>
void WriteFields(FieldsArg<T> fields, const T& in, json* out) {
  for (const auto& f : fields) {
    std::visit(
        [&](auto member) {
          json value = ToJson(in.*member);
          // An empty list or map is a default of an optional field (kj, reference.initial,
          // reference.velocities): left out, as the document leaves it out.
          if ((value.is_array() || value.is_object()) && value.empty()) return;
          (*out)[std::string(f.name)] = std::move(value);
        },
        f.member);
  }
}

template <class T>
json FieldsToJson(FieldsArg<T> fields, const T& in) {
  json out = json::object();
  WriteFields(fields, in, &out);
  return out;
}

/// The label of a controller; a struct built without one shows its type.
std::string LabelOf(const ControllerConfig& c) {
  return c.label.empty() ? ControllerType(c) : c.label;
}

json EncodeSignal(const SignalMetrics& s) {
  return {{"table_norm", s.table_norm},
          {"l2", s.l2},
          {"rms", s.rms},
          {"max", s.max},
          {"final", s.final},
          {"iae", s.iae},
          {"max_abs", s.max_abs},
          {"settling_time", s.settling_time ? json(*s.settling_time) : json(nullptr)},
          {"ultimate_bound", s.ultimate_bound}};
}

}  // namespace

bool ValueReader::Read(const json& v, const std::string& pointer, ModelKnowledge* out) const {
  std::string name;
  if (!Read(v, pointer, &name)) return false;
  std::vector<std::string> allowed;
  for (const auto& [value, known] : kKnowledgeNames) {
    if (known == name) {
      *out = value;
      return true;
    }
    allowed.emplace_back(known);
  }
  Fail(pointer, "unknown value '" + name + "'; allowed: " + Join(allowed));
  return false;
}

ParseResult ParseJsonLimited(std::string_view body, int max_depth) {
  LimitedDomBuilder builder(max_depth);
  const bool ok = json::sax_parse(body.begin(), body.end(), &builder);
  return builder.Take(ok);
}

DecodeResult DecodeScenario(const json& doc) {
  return DecodeScenario(doc, PresetFiles(kDefaultPlantsDir));
}

DecodeResult DecodeScenario(const json& doc, const PresetFiles& plants) {
  DecodeResult result;
  Scenario& s = result.scenario;
  Issues& issues = result.issues;
  ObjectReader top(doc, "", &issues);
  top.ReadText("name", &s.name, kMaxNameChars);
  top.ReadText("description", &s.description, kMaxDescriptionChars);
  DescribedPlantSection described;
  top.Object("plant", true, [&](ObjectReader& r) {
    r.Read("type", &s.plant.type, true, "one of " + Join(PlantTypes()));
    if (s.plant.type == kDescribedPlantType) {
      r.set_context(" for plant type 'described'");
      ReadDescribedPlant(r, plants, &described);
    } else {
      r.ReadFields(t::kPlant, &s.plant);
    }
  });
  top.Object("nominal", false, [&](ObjectReader& r) {
    if (described.present) {
      r.set_context(" for plant type 'described'");
      ReadDescribedNominal(r, &described);
    } else {
      r.ReadFields(t::kNominal, &s.nominal);
    }
  });
  top.Object("initial", false, [&](ObjectReader& r) { r.ReadFields(t::kInitial, &s.initial); });
  top.Object("reference", true, [&](ObjectReader& r) { ReadReference(r, &s.reference); });
  top.Object("disturbance", false,
             [&](ObjectReader& r) { r.ReadFields(t::kDisturbance, &s.disturbance); });
  if (const json* list = top.Get("controllers", true, "an array of controllers")) {
    ReadControllers(*list, top.Pointer("controllers"), &issues, &s.controllers);
  }
  top.Object("simulation", false,
             [&](ObjectReader& r) { r.ReadFields(t::kSimulation, &s.simulation); });
  top.RejectUnknown();
  if (!top.valid()) return result;
  if (described.present && issues.empty()) ResolveDescribedPlant(described, &s, &issues);
  if (described.present && !s.plant.model) return result;

  MergeIssues(issues, Validate(s));
  return result;
}

void MergeIssues(std::vector<ScenarioIssue>& issues, std::vector<ScenarioIssue> more) {
  const std::size_t before = issues.size();
  for (ScenarioIssue& issue : more) {
    const bool reported = std::any_of(
        issues.begin(), issues.begin() + static_cast<std::ptrdiff_t>(before),
        [&](const ScenarioIssue& seen) { return PointersOverlap(seen.pointer, issue.pointer); });
    if (!reported) issues.push_back(std::move(issue));
  }
}

json EncodeScenario(const Scenario& s) {
  json plant = {{"type", s.plant.type}};
  json nominal = FieldsToJson(t::kNominal, s.nominal);
  if (s.plant.type == kDescribedPlantType && s.plant.model) {
    EncodeDescribedPlant(s, &plant, &nominal);
  } else {
    WriteFields(t::kPlant, s.plant, &plant);
  }
  json reference = {{"type", s.reference.type}};
  if (const scenario_fields::ReferenceShape* shape = FindReferenceShape(s.reference.type)) {
    WriteFields(shape->fields, s.reference, &reference);
  }
  json controllers = json::array();
  for (const ControllerConfig& c : s.controllers) {
    const std::string type = ControllerType(c);
    json entry = {{"type", type}, {"label", LabelOf(c)}};
    std::visit([&](const auto& params) { WriteFields(ControllerFields(params), params, &entry); },
               c.params);
    controllers.push_back(std::move(entry));
  }
  return {{"name", s.name},
          {"description", s.description},
          {"plant", std::move(plant)},
          {"nominal", std::move(nominal)},
          {"initial", FieldsToJson(t::kInitial, s.initial)},
          {"reference", std::move(reference)},
          {"disturbance", FieldsToJson(t::kDisturbance, s.disturbance)},
          {"controllers", std::move(controllers)},
          {"simulation", FieldsToJson(t::kSimulation, s.simulation)}};
}

json EncodeMetrics(const Metrics& m) {
  return {
      {"rate", m.rate},
      {"samples", m.samples},
      {"table1", {{"e_q", m.e_q.table_norm}, {"e_u", m.e_u.table_norm}, {"tau", m.tau.table_norm}}},
      {"e_q", EncodeSignal(m.e_q)},
      {"e_u", EncodeSignal(m.e_u)},
      {"tau", EncodeSignal(m.tau)},
      {"effort", m.effort}};
}

json EncodeAssumptions(const AssumptionReport& a) {
  return {{"t_norm", a.t_norm},
          {"tbar", a.tbar ? json(*a.tbar) : json(nullptr)},
          {"assumption2_holds", a.assumption2_holds ? json(*a.assumption2_holds) : json(nullptr)},
          {"bbar_rank", a.bbar_rank},
          {"r", a.r},
          {"property3_residual", a.property3_residual},
          {"mbar_min_eigenvalue", a.mbar_min_eigenvalue},
          {"mbar_max_eigenvalue", a.mbar_max_eigenvalue},
          {"mbar_condition", a.mbar_condition},
          {"constraint_residual", a.constraint_residual},
          {"warnings", a.warnings}};
}

json EncodeRunStats(const RunStats& s) {
  return {{"rhs_evals", s.rhs_evals},
          {"steps", s.steps},
          {"rejected_steps", s.rejected_steps},
          {"wall_time", s.wall_time}};
}

json EncodeRunSummary(const Scenario& s, std::size_t index, const RunResult& r) {
  const ControllerConfig& c = s.controllers.at(index);
  return {{"controller", ControllerType(c)},
          {"label", LabelOf(c)},
          {"status", ToString(r.status)},
          {"reason", r.reason == FailureReason::kNone ? json(nullptr) : json(ToString(r.reason))},
          {"message", r.message.empty() ? json(nullptr) : json(r.message)},
          {"t_reached", r.t_reached},
          {"metrics", EncodeMetrics(r.metrics)},
          {"assumptions", EncodeAssumptions(r.assumptions)},
          {"stats", EncodeRunStats(r.stats)}};
}

json EncodeIssues(const std::vector<ScenarioIssue>& issues) {
  json out = json::array();
  for (const auto& issue : issues)
    out.push_back({{"pointer", issue.pointer}, {"message", issue.message}});
  return out;
}

}  // namespace nonholo

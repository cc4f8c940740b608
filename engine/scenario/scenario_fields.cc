// Numeric leaves of a scenario by JSON pointer, and the list of them, from the field table.
#include "engine/scenario/scenario_fields.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "engine/format.h"
#include "engine/plants/described_plant.h"

namespace nonholo {

namespace {

using scenario_fields::kReferenceShapes;

std::string Join(const std::vector<std::string_view>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

template <class T>
bool IsNumeric(const Field<T>& f) {
  return std::holds_alternative<double T::*>(f.member) ||
         std::holds_alternative<std::vector<double> T::*>(f.member) ||
         std::holds_alternative<std::map<std::string, double> T::*>(f.member);
}

template <class T>
std::vector<std::string_view> NumericNames(std::span<const Field<T>> fields) {
  std::vector<std::string_view> names;
  for (const auto& f : fields) {
    if (IsNumeric(f)) names.push_back(f.name);
  }
  return names;
}

/// The unit of entry `entry`: the field's one unit, or its entry's (mixed, "", past the
/// robot's entries of a field with one unit per entry: a plant sized otherwise).
std::string_view UnitOf(const FieldInfo& info, std::size_t entry) {
  if (info.units.empty() || (info.units.size() > 1 && entry >= info.units.size())) return {};
  return info.units[std::min(entry, info.units.size() - 1)];
}

constexpr std::string_view kTypeName[] = {"type"};
constexpr std::string_view kTypeAndLabel[] = {"type", "label"};
constexpr std::string_view kReferenceType = "reference type";
constexpr std::string_view kControllerType = "controller type";

/// One object of the scenario with a field table: the plant, a controller's parameters, ...
/// (cheap to build: what messages need is derived from it only when there is an error).
template <class T>
struct Section {
  T* object;
  std::span<const Field<T>> fields;
  std::string prefix;     ///< its pointer: "/plant", "/controllers/1"
  std::string_view what;  ///< for messages: "the plant"; empty for typed sections
  std::span<const std::string_view> strings = {};  ///< names outside the table: "type", "label"
  std::string_view kind = {};                      ///< kReferenceType, kControllerType or empty
  std::string type = {};                           ///< its reference or controller type
};

/// Calls fn(section) for every section of `s` in document order.
template <class Fn>
void ForEachSection(Scenario& s, Fn fn) {
  fn(Section<PlantConfig>{&s.plant, scenario_fields::kPlant, "/plant", "the plant", kTypeName});
  fn(Section<NominalConfig>{&s.nominal, scenario_fields::kNominal, "/nominal", "nominal"});
  fn(Section<InitialConfig>{&s.initial, scenario_fields::kInitial, "/initial", "initial"});
  fn(Section<ReferenceConfig>{&s.reference,
                              ReferenceFields(s.reference.type),
                              "/reference",
                              {},
                              kTypeName,
                              kReferenceType,
                              s.reference.type});
  fn(Section<DisturbanceConfig>{&s.disturbance, scenario_fields::kDisturbance, "/disturbance",
                                "disturbance"});
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    ControllerConfig& c = s.controllers[i];
    std::visit(
        [&](auto& params) {
          using P = std::remove_cvref_t<decltype(params)>;
          fn(Section<P>{&params,
                        ControllerFields(params),
                        "/controllers/" + std::to_string(i),
                        {},
                        kTypeAndLabel,
                        kControllerType,
                        ControllerType(c)});
        },
        c.params);
  }
  fn(Section<SimulationConfig>{&s.simulation, scenario_fields::kSimulation, "/simulation",
                               "simulation"});
}

/// For messages: "the plant", "reference type 'circle'", "controller 1 ('double_stage')".
template <class T>
std::string What(const Section<T>& sec) {
  if (sec.kind == kReferenceType) return "reference type '" + sec.type + "'";
  if (sec.kind == kControllerType) {
    return "controller " + sec.prefix.substr(sec.prefix.rfind('/') + 1) + " ('" + sec.type + "')";
  }
  return std::string(sec.what);
}

/// The types of the section's kind, other than its own, that have a numeric field `name`.
template <class T>
std::vector<std::string_view> OtherOwners(const Section<T>& sec, const std::string& name) {
  std::vector<std::string_view> owners;
  const auto add = [&](std::string_view type, auto fields) {
    const std::vector<std::string_view> names = NumericNames(fields);
    if (type != sec.type && std::find(names.begin(), names.end(), name) != names.end()) {
      owners.push_back(type);
    }
  };
  if (sec.kind == kReferenceType) {
    for (const auto& shape : kReferenceShapes) add(shape.type, shape.fields);
  } else if (sec.kind == kControllerType) {
    add("single_stage", ControllerFields(SingleStageConfig{}));
    add("double_stage", ControllerFields(DoubleStageConfig{}));
  }
  return owners;
}

// ---------------------------------------------------------------------------------------------
// Lookup.

/// The reference tokens of a pointer, unescaped, with the length of the pointer up to and
/// including each token (for messages that name a prefix such as "/plant/friction").
struct Tokens {
  std::string_view pointer;
  std::vector<std::string> names;
  std::vector<std::size_t> ends;
  std::string Prefix(std::size_t i) const { return std::string(pointer.substr(0, ends[i])); }
};

/// Splits an RFC 6901 pointer; returns an error for a pointer that does not start with "/" or
/// holds a "~" not followed by 0 or 1.
std::optional<std::string> Split(std::string_view pointer, Tokens* out) {
  out->pointer = pointer;
  if (pointer.empty()) return "is the whole scenario; name a numeric field, e.g. /plant/m";
  if (pointer[0] != '/') return "is not a JSON pointer (it must start with '/', e.g. /plant/m)";
  std::string token;
  for (std::size_t i = 1; i <= pointer.size(); ++i) {
    if (i == pointer.size() || pointer[i] == '/') {
      out->names.push_back(std::move(token));
      out->ends.push_back(i);
      token.clear();
    } else if (pointer[i] == '~') {
      if (i + 1 == pointer.size() || (pointer[i + 1] != '0' && pointer[i + 1] != '1')) {
        return "holds '~' not followed by 0 or 1 (write '~0' for '~', '~1' for '/')";
      }
      token += pointer[++i] == '0' ? '~' : '/';
    } else {
      token += pointer[i];
    }
  }
  return std::nullopt;
}

/// An array index token: "0" or digits without a leading zero (RFC 6901); nullopt otherwise.
std::optional<std::size_t> ParseIndex(std::string_view token) {
  if (token.empty() || token.size() > 9 || (token.size() > 1 && token[0] == '0')) {
    return std::nullopt;
  }
  std::size_t index = 0;
  for (const char c : token) {
    if (c < '0' || c > '9') return std::nullopt;
    index = index * 10 + static_cast<std::size_t>(c - '0');
  }
  return index;
}

NumericLeaf Fail(const Tokens& t, const std::string& reason) {
  NumericLeaf leaf;
  leaf.error = "'" + std::string(t.pointer) + "' " + reason;
  return leaf;
}

/// Resolves the tokens after the section's own (`first` on) inside the section.
template <class T>
NumericLeaf ResolveIn(const Section<T>& sec, const Tokens& t, std::size_t first) {
  if (first == t.names.size()) {
    return Fail(t, "is an object (" + What(sec) +
                       "); name one of its numeric fields: " + Join(NumericNames(sec.fields)));
  }
  const std::string& name = t.names[first];
  if (std::find(sec.strings.begin(), sec.strings.end(), name) != sec.strings.end()) {
    return Fail(t, "is a name (a string), not a number");
  }
  const auto field = std::find_if(sec.fields.begin(), sec.fields.end(),
                                  [&](const Field<T>& f) { return f.name == name; });
  if (field == sec.fields.end()) {
    const std::vector<std::string_view> owners = OtherOwners(sec, name);
    const std::string hint = owners.empty() ? std::string()
                                            : " ('" + name + "' is a field of " +
                                                  std::string(sec.kind) + " " + Join(owners) + ")";
    return Fail(t, "names no field: " + What(sec) + " has no field '" + name + "'" + hint +
                       "; its numeric fields: " + Join(NumericNames(sec.fields)));
  }
  const std::size_t rest = t.names.size() - first - 1;  // tokens after the field's name
  return std::visit(
      [&](auto member) -> NumericLeaf {
        auto& value = sec.object->*member;
        using M = std::remove_cvref_t<decltype(value)>;
        if constexpr (std::is_same_v<M, double>) {
          if (rest > 0) return Fail(t, "goes past the number " + t.Prefix(first));
          return {&value, &field->info, std::string(UnitOf(field->info, 0)), {}};
        } else if constexpr (std::is_same_v<M, std::vector<double>>) {
          const std::string prefix = t.Prefix(first);
          const std::string entries = value.empty()
                                          ? std::string("it has no entries")
                                          : "name an entry, " + prefix + "/0 to " + prefix + "/" +
                                                std::to_string(value.size() - 1);
          if (rest == 0) {
            return Fail(t,
                        "is an array of " + std::to_string(value.size()) + " numbers; " + entries);
          }
          const std::optional<std::size_t> index = ParseIndex(t.names[first + 1]);
          if (!index || *index >= value.size()) {
            return Fail(t, "names no entry of " + prefix + "; " + entries);
          }
          if (rest > 1) return Fail(t, "goes past the number " + t.Prefix(first + 1));
          return {&value[*index], &field->info, std::string(UnitOf(field->info, *index)), {}};
        } else if constexpr (std::is_same_v<M, std::map<std::string, double>>) {
          const std::string prefix = t.Prefix(first);
          std::vector<std::string_view> names;
          for (const auto& entry : value) names.push_back(entry.first);
          const std::string entries =
              names.empty() ? std::string("it has no entries") : "its entries: " + Join(names);
          if (rest == 0) return Fail(t, "is an object of numbers by name; " + entries);
          const auto entry = value.find(t.names[first + 1]);
          if (entry == value.end()) return Fail(t, "names no entry of " + prefix + "; " + entries);
          if (rest > 1) return Fail(t, "goes past the number " + t.Prefix(first + 1));
          return {&entry->second, &field->info, std::string(UnitOf(field->info, 0)), {}};
        } else if constexpr (std::is_same_v<M, bool>) {
          return Fail(t, "is a flag (true or false), not a number");
        } else {
          return Fail(t, "is a name (a string), not a number");
        }
      },
      field->member);
}

constexpr std::string_view kTopLevelNames[] = {"name",        "description", "plant",
                                               "nominal",     "initial",     "reference",
                                               "disturbance", "controllers", "simulation"};

/// What a study offers for a described plant's parameter: [v/2, 2 v] (its unit is the
/// description's).
constexpr FieldInfo kDescribedParameterInfo =
    scenario_fields::Linear("a parameter of the described plant", scenario_fields::kMixed);

bool IsDescribed(const Scenario& s) {
  return s.plant.type == kDescribedPlantType && s.plant.model != nullptr;
}

/// /plant/parameters/NAME and /nominal/parameters/NAME of a described plant (the only numeric
/// fields of its plant and nominal sections).
NumericLeaf ResolveDescribedParameter(Scenario& s, const Tokens& t) {
  const PlantDescription& d = s.plant.model->description();
  std::vector<double>& values = t.names[0] == "plant" ? s.plant.parameters : s.nominal.parameters;
  std::vector<std::string_view> names;
  for (const auto& p : d.parameters) names.push_back(p.name);
  const std::string at = "/" + t.names[0] + "/parameters";
  if (t.names.size() < 2 || t.names[1] != "parameters") {
    return Fail(t, "names no field: the numeric fields of a described plant are " + at +
                       "/NAME, NAME one of: " + Join(names));
  }
  if (t.names.size() == 2) return Fail(t, "is an object; name a parameter: " + Join(names));
  for (std::size_t i = 0; i < d.parameters.size() && i < values.size(); ++i) {
    if (d.parameters[i].name != t.names[2]) continue;
    if (t.names.size() > 3) return Fail(t, "goes past the number " + t.Prefix(2));
    return {&values[i], &kDescribedParameterInfo, d.parameters[i].unit, {}};
  }
  return Fail(t, "names no parameter of plant '" + d.name + "'; its parameters: " + Join(names));
}

NumericLeaf Resolve(Scenario& s, const Tokens& t) {
  const std::string& top = t.names[0];
  if (IsDescribed(s) && (top == "plant" || top == "nominal")) {
    return ResolveDescribedParameter(s, t);
  }
  if (top == "name" || top == "description") return Fail(t, "is a string, not a number");
  if (top == "controllers") {
    const std::size_t count = s.controllers.size();
    const std::string range = count == 0 ? std::string("the scenario has no controllers")
                                         : "controllers 0 to " + std::to_string(count - 1);
    if (t.names.size() == 1) {
      return Fail(t, "is the array of controllers; name a field of one, /controllers/0/... (" +
                         range + ")");
    }
    const std::optional<std::size_t> index = ParseIndex(t.names[1]);
    if (!index || *index >= count) return Fail(t, "names no controller (" + range + ")");
  }
  NumericLeaf leaf;
  bool found = false;
  ForEachSection(s, [&](const auto& sec) {
    const std::size_t depth = top == "controllers" ? 2 : 1;
    if (!found && t.names.size() >= depth && t.Prefix(depth - 1) == sec.prefix) {
      found = true;
      leaf = ResolveIn(sec, t, depth);
    }
  });
  if (found) return leaf;
  std::vector<std::string_view> names(std::begin(kTopLevelNames), std::end(kTopLevelNames));
  return Fail(t,
              "names no field: a scenario has no field '" + top + "'; its fields: " + Join(names));
}

}  // namespace

bool Allows(const FieldRange& range, double v) {
  return std::isfinite(v) && (range.lo_open ? v > range.lo : v >= range.lo) &&
         (range.hi_open ? v < range.hi : v <= range.hi) && !(range.nonzero && v == 0);
}

std::string Describe(const FieldRange& range) {
  const bool low = std::isfinite(range.lo), high = std::isfinite(range.hi);
  std::string out;
  if (low && high) {
    out = std::string("in ") + (range.lo_open ? "(" : "[") + FormatNumber(range.lo) + ", " +
          FormatNumber(range.hi) + (range.hi_open ? ")" : "]");
  } else if (low) {
    out = (range.lo_open ? "> " : ">= ") + FormatNumber(range.lo);
  } else if (high) {
    out = (range.hi_open ? "< " : "<= ") + FormatNumber(range.hi);
  }
  if (range.nonzero) out += out.empty() ? "!= 0" : " and != 0";
  return out.empty() ? "finite" : out;
}

FieldRange RangeOf(const DescribedParameter& p) {
  FieldRange range;
  if (p.min) range.lo = *p.min;
  if (p.max) range.hi = *p.max;
  return range;
}

const scenario_fields::ReferenceShape* FindReferenceShape(std::string_view type) {
  for (const auto& shape : kReferenceShapes) {
    if (shape.type == type) return &shape;
  }
  return nullptr;
}

std::span<const Field<ReferenceConfig>> ReferenceFields(std::string_view type) {
  const scenario_fields::ReferenceShape* shape = FindReferenceShape(type);
  return shape ? shape->fields : std::span<const Field<ReferenceConfig>>{};
}

std::span<const Field<SingleStageConfig>> ControllerFields(const SingleStageConfig&) {
  return scenario_fields::kSingleStage;
}

std::span<const Field<DoubleStageConfig>> ControllerFields(const DoubleStageConfig&) {
  return scenario_fields::kDoubleStage;
}

NumericLeaf FindNumericLeaf(Scenario& s, std::string_view pointer) {
  Tokens tokens;
  if (const std::optional<std::string> error = Split(pointer, &tokens)) {
    return Fail(tokens, *error);
  }
  return Resolve(s, tokens);
}

double GetNumericField(const Scenario& s, std::string_view pointer) {
  // The lookup only reads; it hands out a mutable address, never used to write here.
  const NumericLeaf leaf = FindNumericLeaf(const_cast<Scenario&>(s), pointer);
  if (!leaf.value) throw std::invalid_argument(leaf.error);
  return *leaf.value;
}

void SetNumericField(Scenario& s, std::string_view pointer, double value) {
  const NumericLeaf leaf = FindNumericLeaf(s, pointer);
  if (!leaf.value) throw std::invalid_argument(leaf.error);
  *leaf.value = value;
}

bool PointersOverlap(std::string_view a, std::string_view b) {
  if (a.size() > b.size()) std::swap(a, b);
  return b.starts_with(a) && (a.size() == b.size() || b[a.size()] == '/');
}

// ---------------------------------------------------------------------------------------------
// The list of numeric fields.

namespace {

/// The offered range of a value v of a field (see NumericField::min).
NumericField Offer(std::string pointer, const FieldInfo& info, std::size_t entry, double v) {
  NumericField f;
  f.pointer = std::move(pointer);
  f.description = std::string(info.description);
  f.unit = std::string(UnitOf(info, entry));
  f.value = v;
  f.integer = info.integer;
  f.allowed = info.allowed;
  if (info.scale == FieldScale::kOffset) {
    f.min = v - info.span;
    f.max = v + info.span;
  } else if (v == 0) {
    f.min = 0.0;
    f.max = info.span;
  } else {
    const double factor = info.scale == FieldScale::kLog ? 10.0 : 2.0;
    f.min = std::min(v / factor, v * factor);
    f.max = std::max(v / factor, v * factor);
    f.log_scale = info.scale == FieldScale::kLog && v > 0;
  }
  f.max = std::min(f.max, std::max(info.cap, v));
  if (f.integer) {
    f.min = std::floor(f.min);
    f.max = std::ceil(f.max);
  }
  return f;
}

/// A scenario of the plant, reference type and controller types of `s` that gives nothing else:
/// every other field at its member's initializer, a described plant's parameters at the
/// description's values and nominal values.
Scenario Defaults(const Scenario& s) {
  Scenario d;
  d.plant.type = s.plant.type;
  if (IsDescribed(s)) {
    d.plant.model = s.plant.model;
    d.plant.parameters = s.plant.model->TrueParameters();
    d.nominal.parameters = s.plant.model->NominalParameters(d.plant.parameters);
  }
  d.reference.type = s.reference.type;
  for (const ControllerConfig& c : s.controllers) {
    ControllerConfig& fresh = d.controllers.emplace_back();
    std::visit([&](const auto& params) { fresh.params = std::remove_cvref_t<decltype(params)>{}; },
               c.params);
  }
  return d;
}

/// Sets each field's default_value from Defaults(s).
void SetDefaults(const Scenario& s, std::vector<NumericField>& fields) {
  Scenario defaults = Defaults(s);
  for (NumericField& f : fields) {
    const NumericLeaf leaf = FindNumericLeaf(defaults, f.pointer);
    if (leaf.value) f.default_value = *leaf.value;
  }
}

/// A described plant's units of its initial conditions and reference coordinates: q_j(0) and
/// q_d,j(0) in the unit of coordinate j, q'_j(0) in that unit per second.
void SetCoordinateUnits(const Scenario& s, std::vector<NumericField>& fields) {
  if (!IsDescribed(s)) return;
  const std::vector<DescribedVariable>& q = s.plant.model->description().coordinates;
  const auto entry = [](std::string_view pointer, std::string_view prefix) {
    return pointer.starts_with(prefix) ? ParseIndex(pointer.substr(prefix.size()))
                                       : std::optional<std::size_t>();
  };
  for (NumericField& f : fields) {
    if (const auto j = entry(f.pointer, "/initial/q/"); j && *j < q.size()) {
      f.unit = q[*j].unit;
    } else if (const auto k = entry(f.pointer, "/initial/qdot/"); k && *k < q.size()) {
      f.unit = q[*k].unit.empty() ? "" : q[*k].unit + "/s";
    } else if (f.pointer.starts_with("/reference/initial/")) {
      for (const DescribedVariable& c : q) {
        if (f.pointer == "/reference/initial/" + EscapeToken(c.name)) f.unit = c.unit;
      }
    }
  }
}

/// A described plant's parameters, true then nominal, without their defaults.
std::vector<NumericField> DescribedParameters(const Scenario& s) {
  std::vector<NumericField> out;
  if (!IsDescribed(s)) return out;
  const PlantDescription& d = s.plant.model->description();
  for (const auto& [prefix, values] :
       {std::pair{"/plant", &s.plant.parameters}, std::pair{"/nominal", &s.nominal.parameters}}) {
    for (std::size_t i = 0; i < d.parameters.size() && i < values->size(); ++i) {
      NumericField f = Offer(std::string(prefix) + "/parameters/" + d.parameters[i].name,
                             kDescribedParameterInfo, 0, (*values)[i]);
      f.description = d.parameters[i].doc;
      f.unit = d.parameters[i].unit;
      f.allowed = RangeOf(d.parameters[i]);
      if (values == &s.plant.parameters && i < s.nominal.parameters.size()) {
        f.nominal = s.nominal.parameters[i];
      }
      out.push_back(std::move(f));
    }
  }
  return out;
}

}  // namespace

std::vector<NumericField> PlantParameterFields(const Scenario& s) {
  std::vector<NumericField> out = DescribedParameters(s);
  SetDefaults(s, out);
  return out;
}

std::vector<NumericField> NumericFields(const Scenario& s) {
  std::vector<NumericField> out = DescribedParameters(s);
  const bool described = IsDescribed(s);
  // The walk only reads the scenario.
  ForEachSection(const_cast<Scenario&>(s), [&](const auto& sec) {
    if (described && (sec.prefix == "/plant" || sec.prefix == "/nominal")) return;
    for (const auto& field : sec.fields) {
      std::visit(
          [&](auto member) {
            const auto& value = sec.object->*member;
            using M = std::remove_cvref_t<decltype(value)>;
            const std::string at = sec.prefix + "/" + std::string(field.name);
            if constexpr (std::is_same_v<M, double>) {
              out.push_back(Offer(at, field.info, 0, value));
            } else if constexpr (std::is_same_v<M, std::vector<double>>) {
              for (std::size_t i = 0; i < value.size(); ++i) {
                out.push_back(Offer(at + "/" + std::to_string(i), field.info, i, value[i]));
              }
            } else if constexpr (std::is_same_v<M, std::map<std::string, double>>) {
              for (const auto& [name, v] : value) {
                out.push_back(Offer(at + "/" + EscapeToken(name), field.info, 0, v));
              }
            }
          },
          field.member);
    }
  });
  SetCoordinateUnits(s, out);
  SetDefaults(s, out);
  return out;
}

}  // namespace nonholo

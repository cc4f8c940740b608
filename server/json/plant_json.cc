#include "server/json/plant_json.h"

#include <utility>

#include "engine/plants/described_plant.h"
#include "engine/plants/plant_checks.h"

namespace nonholo {

namespace {

using Field = DescriptionLocation::Field;
using nlohmann::json;

/// Most characters of a description's `name`, of a variable's name and unit, of a point's or
/// domain's name, of a parameter's unit; most of its `description` and of a parameter's `doc`.
constexpr std::size_t kMaxLabelChars = 200;
constexpr std::size_t kMaxDocChars = 2000;

const char* FieldName(Field f) {
  switch (f) {
    case Field::kDescription:
      return "";
    case Field::kCoordinates:
      return "coordinates";
    case Field::kVelocities:
      return "velocities";
    case Field::kInputs:
      return "inputs";
    case Field::kParameters:
      return "parameters";
    case Field::kNominal:
      return "nominal";
    case Field::kKineticEnergy:
      return "kinetic_energy";
    case Field::kInertia:
      return "inertia";
    case Field::kPotential:
      return "potential";
    case Field::kFriction:
      return "friction";
    case Field::kInputMatrix:
      return "input_matrix";
    case Field::kConstraints:
      return "constraints";
    case Field::kNullSpace:
      return "null_space";
    case Field::kPose:
      return "pose";
    case Field::kJoints:
      return "joints";
    case Field::kPoints:
      return "points";
    case Field::kDomain:
      return "domain";
  }
  return "";
}

/// Reads an array member `key` of objects or values with `fn(element, pointer)`.
template <class Fn>
void ReadArray(ObjectReader& r, std::string_view key, bool required, Fn fn) {
  const json* v = r.Get(key, required);
  if (!v) return;
  const std::string pointer = r.Pointer(key);
  if (!v->is_array()) {
    r.values().Fail(pointer, std::string("must be an array (got ") + v->type_name() + ")");
    return;
  }
  for (std::size_t i = 0; i < v->size(); ++i) fn((*v)[i], pointer + "/" + std::to_string(i));
}

/// Reads the required string member `key` of at most `max_chars` characters.
void RequiredText(ObjectReader& r, std::string_view key, std::string* out, std::size_t max_chars) {
  if (const json* v = r.Get(key, true)) r.values().ReadText(*v, r.Pointer(key), out, max_chars);
}

void ReadVariables(ObjectReader& r, std::string_view key, std::vector<DescribedVariable>* out) {
  ReadArray(r, key, true, [&](const json& e, const std::string& pointer) {
    ObjectReader item(e, pointer, r.values().issues());
    DescribedVariable var;
    RequiredText(item, "name", &var.name, kMaxLabelChars);
    RequiredText(item, "unit", &var.unit, kMaxLabelChars);
    item.RejectUnknown();
    out->push_back(std::move(var));
  });
}

void ReadOptional(ObjectReader& r, std::string_view key, std::optional<double>* out) {
  double x = 0.0;
  if (r.Read(key, &x)) *out = x;
}

void ReadExpression(const json& v, const std::string& pointer, const ValueReader& values,
                    std::string* out) {
  values.Read(v, pointer, out);
}

void ReadExpressions(ObjectReader& r, std::string_view key, std::vector<std::string>* out) {
  ReadArray(r, key, false, [&](const json& e, const std::string& pointer) {
    out->emplace_back();
    ReadExpression(e, pointer, r.values(), &out->back());
  });
}

void ReadMatrix(ObjectReader& r, std::string_view key, bool required, ExpressionMatrix* out) {
  ReadArray(r, key, required, [&](const json& row, const std::string& pointer) {
    out->emplace_back();
    if (!row.is_array()) {
      r.values().Fail(pointer,
                      std::string("must be an array of expressions (got ") + row.type_name() + ")");
      return;
    }
    for (std::size_t j = 0; j < row.size(); ++j) {
      out->back().emplace_back();
      ReadExpression(row[j], pointer + "/" + std::to_string(j), r.values(), &out->back().back());
    }
  });
}

void ReadParameters(ObjectReader& r, std::vector<DescribedParameter>* out) {
  ReadArray(r, "parameters", false, [&](const json& e, const std::string& pointer) {
    ObjectReader item(e, pointer, r.values().issues());
    DescribedParameter p;
    RequiredText(item, "name", &p.name, kMaxLabelChars);
    item.Read("value", &p.value, true);
    RequiredText(item, "unit", &p.unit, kMaxLabelChars);
    ReadOptional(item, "min", &p.min);
    ReadOptional(item, "max", &p.max);
    item.ReadText("doc", &p.doc, kMaxDocChars);
    item.RejectUnknown();
    out->push_back(std::move(p));
  });
}

void ReadPose(ObjectReader& r, std::optional<DescribedPose>* out) {
  r.Object("pose", false, [&](ObjectReader& p) {
    DescribedPose pose;
    p.Read("x", &pose.x, true);
    p.Read("y", &pose.y, true);
    p.Read("heading", &pose.heading, true);
    p.Read("speed", &pose.speed, true);
    p.Read("turn_rate", &pose.turn_rate, true);
    *out = std::move(pose);
  });
}

void ReadJoints(ObjectReader& r, std::vector<DescribedJoint>* out) {
  const json* v = r.Get("joints");
  if (!v) return;
  const std::string pointer = r.Pointer("joints");
  if (!v->is_object()) {
    r.values().Fail(pointer, std::string("must be an object {velocity: coordinate} (got ") +
                                 v->type_name() + ")");
    return;
  }
  for (const auto& [velocity, coordinate] : v->items()) {
    DescribedJoint joint{velocity, {}};
    if (r.values().Read(coordinate, pointer + "/" + EscapeToken(velocity), &joint.coordinate)) {
      out->push_back(std::move(joint));
    }
  }
}

/// Reads an object {NAME: number} at member `key` of `r`.
void ReadNamedValues(ObjectReader& r, std::string_view key,
                     std::vector<std::pair<std::string, double>>* out) {
  const json* v = r.Get(key);
  if (!v) return;
  const std::string pointer = r.Pointer(key);
  if (!v->is_object()) {
    r.values().Fail(
        pointer, std::string("must be an object {parameter: value} (got ") + v->type_name() + ")");
    return;
  }
  for (const auto& [name, value] : v->items()) {
    double x = 0.0;
    if (r.values().Read(value, pointer + "/" + EscapeToken(name), &x)) out->emplace_back(name, x);
  }
}

void ReadPoints(ObjectReader& r, std::vector<DescribedPoint>* out) {
  ReadArray(r, "points", false, [&](const json& e, const std::string& pointer) {
    ObjectReader item(e, pointer, r.values().issues());
    DescribedPoint p;
    RequiredText(item, "name", &p.name, kMaxLabelChars);
    item.Read("x", &p.x, true);
    item.Read("y", &p.y, true);
    item.RejectUnknown();
    out->push_back(std::move(p));
  });
}

void ReadDomain(ObjectReader& r, std::vector<DescribedDomain>* out) {
  ReadArray(r, "domain", false, [&](const json& e, const std::string& pointer) {
    ObjectReader item(e, pointer, r.values().issues());
    DescribedDomain d;
    RequiredText(item, "name", &d.name, kMaxLabelChars);
    item.Read("expression", &d.expression, true);
    ReadOptional(item, "min", &d.min);
    ReadOptional(item, "max", &d.max);
    item.RejectUnknown();
    out->push_back(std::move(d));
  });
}

json EncodeVariables(const std::vector<DescribedVariable>& vars) {
  json out = json::array();
  for (const auto& v : vars) out.push_back({{"name", v.name}, {"unit", v.unit}});
  return out;
}

}  // namespace

std::string DescriptionPointer(const std::string& base, const DescriptionLocation& where) {
  std::string p = base;
  const auto token = [&p](const std::string& t) {
    p += '/';
    p += t;
  };
  if (where.field != Field::kDescription) token(FieldName(where.field));
  if (where.row >= 0) token(std::to_string(where.row));
  if (where.col >= 0) token(std::to_string(where.col));
  if (!where.member.empty()) token(EscapeToken(where.member));
  return p;
}

std::vector<ScenarioIssue> DescriptionIssues(const std::string& base,
                                             const std::vector<DescriptionIssue>& issues) {
  std::vector<ScenarioIssue> out;
  out.reserve(issues.size());
  for (const auto& i : issues) out.push_back({DescriptionPointer(base, i.where), i.message});
  return out;
}

PlantDecodeResult DecodePlantDescription(const json& doc, const std::string& pointer) {
  PlantDecodeResult result;
  Issues& issues = result.issues;
  if (doc.is_object()) {
    const std::size_t bytes = doc.dump().size();
    if (bytes > kMaxDescriptionBytes) {
      issues.push_back({pointer, "a description must be at most " +
                                     std::to_string(kMaxDescriptionBytes) + " bytes (got " +
                                     std::to_string(bytes) + ")"});
      return result;
    }
  }
  ObjectReader top(doc, pointer, &issues);
  if (!top.valid()) return result;
  PlantDescription& d = result.description;
  RequiredText(top, "name", &d.name, kMaxLabelChars);
  top.ReadText("description", &d.description, kMaxDocChars);
  ReadVariables(top, "coordinates", &d.coordinates);
  ReadVariables(top, "velocities", &d.velocities);
  ReadVariables(top, "inputs", &d.inputs);
  ReadParameters(top, &d.parameters);
  ReadNamedValues(top, "nominal", &d.nominal);
  top.Read("kinetic_energy", &d.kinetic_energy);
  ReadMatrix(top, "inertia", false, &d.inertia);
  top.Read("potential", &d.potential);
  ReadExpressions(top, "friction", &d.friction);
  ReadMatrix(top, "input_matrix", true, &d.input_matrix);
  ReadMatrix(top, "constraints", true, &d.constraints);
  ReadMatrix(top, "null_space", true, &d.null_space);
  ReadPose(top, &d.pose);
  ReadJoints(top, &d.joints);
  ReadPoints(top, &d.points);
  ReadDomain(top, &d.domain);
  top.RejectUnknown();
  if (issues.empty()) issues = DescriptionIssues(pointer, ValidateDescription(d));
  return result;
}

json EncodePlantDescription(const PlantDescription& d) {
  json out = {{"name", d.name},
              {"description", d.description},
              {"coordinates", EncodeVariables(d.coordinates)},
              {"velocities", EncodeVariables(d.velocities)},
              {"inputs", EncodeVariables(d.inputs)}};
  json params = json::array();
  for (const auto& p : d.parameters) {
    json e = {{"name", p.name}, {"value", p.value}, {"unit", p.unit}};
    if (p.min) e["min"] = *p.min;
    if (p.max) e["max"] = *p.max;
    e["doc"] = p.doc;
    params.push_back(std::move(e));
  }
  out["parameters"] = std::move(params);
  json nominal = json::object();
  for (const auto& [name, value] : d.nominal) nominal[name] = value;
  out["nominal"] = std::move(nominal);
  if (d.inertia.empty()) {
    out["kinetic_energy"] = d.kinetic_energy;
  } else {
    out["inertia"] = d.inertia;
  }
  out["potential"] = d.potential;
  if (!d.friction.empty()) out["friction"] = d.friction;
  out["input_matrix"] = d.input_matrix;
  out["constraints"] = d.constraints;
  out["null_space"] = d.null_space;
  if (d.pose) {
    out["pose"] = {{"x", d.pose->x},
                   {"y", d.pose->y},
                   {"heading", d.pose->heading},
                   {"speed", d.pose->speed},
                   {"turn_rate", d.pose->turn_rate}};
  }
  if (!d.joints.empty()) {
    json joints = json::object();
    for (const auto& j : d.joints) joints[j.velocity] = j.coordinate;
    out["joints"] = std::move(joints);
  }
  if (!d.points.empty()) {
    json points = json::array();
    for (const auto& p : d.points) points.push_back({{"name", p.name}, {"x", p.x}, {"y", p.y}});
    out["points"] = std::move(points);
  }
  if (!d.domain.empty()) {
    json domain = json::array();
    for (const auto& dom : d.domain) {
      json e = {{"name", dom.name}, {"expression", dom.expression}};
      if (dom.min) e["min"] = *dom.min;
      if (dom.max) e["max"] = *dom.max;
      domain.push_back(std::move(e));
    }
    out["domain"] = std::move(domain);
  }
  return out;
}

namespace {

/// Overrides `values` (one per parameter of `d`) by name; reports unknown names at
/// PREFIX/parameters/NAME.
void Override(const PlantDescription& d, const std::vector<std::pair<std::string, double>>& by_name,
              const std::string& prefix, std::vector<double>* values, Issues* issues) {
  for (const auto& [name, value] : by_name) {
    bool found = false;
    for (std::size_t i = 0; i < d.parameters.size(); ++i) {
      if (d.parameters[i].name != name) continue;
      (*values)[i] = value;
      found = true;
    }
    if (found) continue;
    std::vector<std::string> allowed;
    for (const auto& p : d.parameters) allowed.push_back(p.name);
    issues->push_back(
        {prefix + "/parameters/" + EscapeToken(name),
         "unknown parameter '" + name + "' of plant '" + d.name + "'; allowed: " + Join(allowed)});
  }
}

/// The issues of checking one plant instance, at their pointers below /plant/model, with `what`
/// ("the true plant", "the nominal model") said.
void AddCheckIssues(const DescribedPlant& plant, const Vec& q0, const std::string& what,
                    Issues* issues) {
  const PlantCheckReport report = CheckDescribedPlant(plant, q0);
  for (auto issue : DescriptionIssues("/plant/model", report.issues)) {
    issue.message = what + ": " + issue.message;
    issues->push_back(std::move(issue));
  }
}

}  // namespace

void ReadDescribedPlant(ObjectReader& plant, const PresetFiles& plants,
                        DescribedPlantSection* out) {
  out->present = true;
  const std::string pointer = plant.Pointer("model");
  Issues* issues = plant.values().issues();
  if (const json* model = plant.Get("model", true, "a name of data/plants or a description")) {
    if (model->is_string()) {
      const std::string name = model->get<std::string>();
      const std::optional<json> doc = plants.Find(name);
      if (!doc) {
        const std::vector<std::string> names = plants.Names();
        issues->push_back({pointer, "unknown plant model '" + name + "'; looked in " +
                                        plants.Where() +
                                        "; available: " + (names.empty() ? "none" : Join(names))});
      } else {
        PlantDecodeResult decoded = DecodePlantDescription(*doc, "");
        for (const auto& issue : decoded.issues) {
          issues->push_back(
              {pointer, *plants.PathOf(name) + " at '" + issue.pointer + "': " + issue.message});
        }
        out->description = std::move(decoded.description);
      }
    } else if (model->is_object()) {
      PlantDecodeResult decoded = DecodePlantDescription(*model, pointer);
      issues->insert(issues->end(), decoded.issues.begin(), decoded.issues.end());
      out->description = std::move(decoded.description);
    } else {
      issues->push_back({pointer, std::string("must be a name of data/plants or a description "
                                              "object (got ") +
                                      model->type_name() + ")"});
    }
  }
  ReadNamedValues(plant, "parameters", &out->parameters);
}

void ReadDescribedNominal(ObjectReader& nominal, DescribedPlantSection* out) {
  ReadNamedValues(nominal, "parameters", &out->nominal);
}

void ResolveDescribedPlant(const DescribedPlantSection& section, Scenario* s, Issues* issues) {
  std::shared_ptr<const DescribedModel> model;
  try {
    model = DescribedModel::Compile(section.description);
  } catch (const DescriptionError& e) {
    const auto more = DescriptionIssues("/plant/model", e.issues());
    issues->insert(issues->end(), more.begin(), more.end());
    return;
  }
  const PlantDescription& d = model->description();
  const std::size_t before = issues->size();
  std::vector<double> values = model->TrueParameters();
  Override(d, section.parameters, "/plant", &values, issues);
  std::vector<double> nominal = model->NominalParameters(values);
  Override(d, section.nominal, "/nominal", &nominal, issues);
  if (issues->size() != before) return;
  s->plant.model = model;
  s->plant.parameters = values;
  s->nominal.parameters = nominal;
  // The checks need valid values (Validate reports the others) and q(0) of the plant's size.
  for (const ScenarioIssue& issue : Validate(*s)) {
    if (issue.pointer.rfind("/plant", 0) == 0 || issue.pointer.rfind("/nominal", 0) == 0) return;
  }
  const Vec q0 = static_cast<int>(s->initial.q.size()) == model->n() ? ToVec(s->initial.q)
                                                                     : Vec(Vec::Zero(model->n()));
  AddCheckIssues(DescribedPlant(model, values, true), q0, "the true plant", issues);
  AddCheckIssues(DescribedPlant(model, nominal, false), q0, "the nominal model", issues);
}

void EncodeDescribedPlant(const Scenario& s, json* plant, json* nominal) {
  const PlantDescription& d = s.plant.model->description();
  json values = json::object(), nominal_values = json::object();
  for (std::size_t i = 0; i < d.parameters.size(); ++i) {
    if (i < s.plant.parameters.size()) values[d.parameters[i].name] = s.plant.parameters[i];
    if (i < s.nominal.parameters.size()) {
      nominal_values[d.parameters[i].name] = s.nominal.parameters[i];
    }
  }
  *plant = {{"type", kDescribedPlantType},
            {"model", EncodePlantDescription(d)},
            {"parameters", std::move(values)}};
  *nominal = {{"parameters", std::move(nominal_values)}};
}

}  // namespace nonholo

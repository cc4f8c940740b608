#include "engine/plants/plant_description.h"

#include <algorithm>
#include <cctype>
#include <set>

#include "engine/format.h"
#include "engine/types.h"

namespace nonholo {

namespace {

using Field = DescriptionLocation::Field;

constexpr std::size_t kMaxIdentifierChars = 64;

bool IsIdentifier(const std::string& s) {
  if (s.empty() || s.size() > kMaxIdentifierChars) return false;
  if (!(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

class Checker {
 public:
  explicit Checker(std::vector<DescriptionIssue>* issues) : issues_(issues) {}

  void Fail(Field field, int row, int col, std::string message, std::string member = {}) {
    issues_->push_back({{field, row, col, std::move(member)}, std::move(message)});
  }

  /// A name of the shared namespace of expressions: a valid identifier, not taken yet.
  bool Name(const std::string& name, Field field, int row) {
    if (!IsIdentifier(name)) {
      Fail(field, row, -1,
           "name '" + name + "' must be an identifier: a letter or '_', then letters, digits or "
           "'_', at most " + std::to_string(kMaxIdentifierChars) + " characters",
           "name");
      return false;
    }
    if (!taken_.insert(name).second) {
      Fail(field, row, -1,
           "name '" + name + "' is already used (coordinates, their NAME_dot, velocities, "
           "parameters and pi share one namespace)",
           "name");
      return false;
    }
    return true;
  }

  void Expression(const std::string& e, Field field, int row, int col, std::string member = {}) {
    if (e.empty()) Fail(field, row, col, "must be an expression (got an empty string)", member);
    if (e.size() > kMaxExpressionChars) {
      Fail(field, row, col,
           "must be at most " + std::to_string(kMaxExpressionChars) + " characters (got " +
               std::to_string(e.size()) + ")",
           std::move(member));
    }
  }

  /// A rows x cols matrix of expressions.
  void Matrix(const ExpressionMatrix& m, Field field, int rows, int cols, const char* what) {
    if (static_cast<int>(m.size()) != rows) {
      Fail(field, -1, -1,
           "must have " + std::to_string(rows) + " rows (" + what + ") (got " +
               std::to_string(m.size()) + ")");
      return;
    }
    for (int i = 0; i < rows; ++i) {
      const auto& row = m[static_cast<std::size_t>(i)];
      if (static_cast<int>(row.size()) != cols) {
        Fail(field, i, -1,
             "must have " + std::to_string(cols) + " entries (got " + std::to_string(row.size()) +
                 ")");
        continue;
      }
      for (int j = 0; j < cols; ++j) Expression(row[static_cast<std::size_t>(j)], field, i, j);
    }
  }

  void Bounds(const DescribedParameter& p, double value, Field field, int row, std::string member) {
    if ((p.min && value < *p.min) || (p.max && value > *p.max)) {
      Fail(field, row, -1,
           "parameter '" + p.name + "' must be " + RangeText(p.min, p.max) + " (got " +
               FormatNumber(value) + ")",
           std::move(member));
    }
  }

  static std::string RangeText(const std::optional<double>& lo, const std::optional<double>& hi) {
    if (lo && hi) return "from " + FormatNumber(*lo) + " to " + FormatNumber(*hi);
    if (lo) return "at least " + FormatNumber(*lo);
    return "at most " + FormatNumber(*hi);
  }

 private:
  std::vector<DescriptionIssue>* issues_;
  std::set<std::string> taken_{"pi"};
};

int IndexOf(const std::vector<DescribedVariable>& vars, const std::string& name) {
  for (std::size_t i = 0; i < vars.size(); ++i) {
    if (vars[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::string NamesOf(const std::vector<DescribedVariable>& vars) {
  std::string out;
  for (const auto& v : vars) out += (out.empty() ? "" : ", ") + v.name;
  return out;
}

}  // namespace

const DescribedParameter* FindParameter(const PlantDescription& d, const std::string& name) {
  for (const auto& p : d.parameters) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

std::vector<DescriptionIssue> ValidateDescription(const PlantDescription& d) {
  std::vector<DescriptionIssue> issues;
  Checker c(&issues);
  const int n = d.n(), r = d.r();
  if (n < 1 || n > kMaxDof) {
    c.Fail(Field::kCoordinates, -1, -1,
           "must have 1 to " + std::to_string(kMaxDof) + " entries (got " + std::to_string(n) + ")");
  }
  if (r < 1 || r > n) {
    c.Fail(Field::kVelocities, -1, -1,
           "must have 1 to n = " + std::to_string(n) + " entries (got " + std::to_string(r) + ")");
  }
  if (static_cast<int>(d.inputs.size()) != r) {
    c.Fail(Field::kInputs, -1, -1,
           "must have r = " + std::to_string(r) + " entries, one per velocity (got " +
               std::to_string(d.inputs.size()) + ")");
  }
  if (!issues.empty()) return issues;  // the sizes below need n and r

  for (int i = 0; i < n; ++i) {
    const std::string& name = d.coordinates[static_cast<std::size_t>(i)].name;
    if (c.Name(name, Field::kCoordinates, i)) c.Name(name + "_dot", Field::kCoordinates, i);
  }
  for (int i = 0; i < r; ++i) c.Name(d.velocities[static_cast<std::size_t>(i)].name, Field::kVelocities, i);
  for (std::size_t i = 0; i < d.parameters.size(); ++i) {
    const auto& p = d.parameters[i];
    const int row = static_cast<int>(i);
    c.Name(p.name, Field::kParameters, row);
    if (p.min && p.max && *p.min > *p.max) {
      c.Fail(Field::kParameters, row, -1, "min must not exceed max", "max");
    } else {
      c.Bounds(p, p.value, Field::kParameters, row, "value");
    }
  }
  for (std::size_t i = 0; i < d.nominal.size(); ++i) {
    const auto& [name, value] = d.nominal[i];
    const DescribedParameter* p = FindParameter(d, name);
    if (!p) {
      c.Fail(Field::kNominal, -1, -1, "unknown parameter '" + name + "'", name);
    } else {
      c.Bounds(*p, value, Field::kNominal, -1, name);
    }
  }

  if (d.kinetic_energy.empty() == d.inertia.empty()) {
    c.Fail(Field::kDescription, -1, -1,
           "give exactly one of kinetic_energy (T(q, q')) and inertia (M(q), n x n)");
  } else if (d.kinetic_energy.empty()) {
    c.Matrix(d.inertia, Field::kInertia, n, n, "n x n");
  } else {
    c.Expression(d.kinetic_energy, Field::kKineticEnergy, -1, -1);
  }
  c.Expression(d.potential, Field::kPotential, -1, -1);
  if (!d.friction.empty()) {
    if (static_cast<int>(d.friction.size()) != n) {
      c.Fail(Field::kFriction, -1, -1,
             "must have n = " + std::to_string(n) + " entries (got " +
                 std::to_string(d.friction.size()) + ")");
    } else {
      for (int i = 0; i < n; ++i) c.Expression(d.friction[static_cast<std::size_t>(i)], Field::kFriction, i, -1);
    }
  }
  c.Matrix(d.input_matrix, Field::kInputMatrix, n, r, "n x r");
  c.Matrix(d.constraints, Field::kConstraints, n - r, n, "m = n - r constraint rows of n");
  c.Matrix(d.null_space, Field::kNullSpace, n, r, "n x r");

  std::set<std::string> driven;  // velocities the pose or a joint already uses
  const auto coordinate = [&](const std::string& name, Field field, int row, const char* member) {
    if (IndexOf(d.coordinates, name) < 0) {
      c.Fail(field, row, -1, "'" + name + "' is not a coordinate; allowed: " + NamesOf(d.coordinates),
             member);
    }
  };
  const auto velocity = [&](const std::string& name, Field field, int row, const char* member) {
    if (IndexOf(d.velocities, name) < 0) {
      c.Fail(field, row, -1, "'" + name + "' is not a velocity; allowed: " + NamesOf(d.velocities),
             member);
    } else if (!driven.insert(name).second) {
      c.Fail(field, row, -1, "velocity '" + name + "' already drives another coordinate", member);
    }
  };
  if (d.pose) {
    coordinate(d.pose->x, Field::kPose, -1, "x");
    coordinate(d.pose->y, Field::kPose, -1, "y");
    coordinate(d.pose->heading, Field::kPose, -1, "heading");
    velocity(d.pose->speed, Field::kPose, -1, "speed");
    velocity(d.pose->turn_rate, Field::kPose, -1, "turn_rate");
  }
  for (std::size_t i = 0; i < d.joints.size(); ++i) {
    velocity(d.joints[i].velocity, Field::kJoints, -1, d.joints[i].velocity.c_str());
    coordinate(d.joints[i].coordinate, Field::kJoints, -1, d.joints[i].velocity.c_str());
  }
  for (std::size_t i = 0; i < d.points.size(); ++i) {
    const int row = static_cast<int>(i);
    if (d.points[i].name.empty()) c.Fail(Field::kPoints, row, -1, "must not be empty", "name");
    c.Expression(d.points[i].x, Field::kPoints, row, -1, "x");
    c.Expression(d.points[i].y, Field::kPoints, row, -1, "y");
  }
  for (std::size_t i = 0; i < d.domain.size(); ++i) {
    const auto& dom = d.domain[i];
    const int row = static_cast<int>(i);
    if (dom.name.empty()) c.Fail(Field::kDomain, row, -1, "must not be empty", "name");
    c.Expression(dom.expression, Field::kDomain, row, -1, "expression");
    if (!dom.min && !dom.max) {
      c.Fail(Field::kDomain, row, -1, "a domain needs min, max or both", "max");
    } else if (dom.min && dom.max && *dom.min > *dom.max) {
      c.Fail(Field::kDomain, row, -1, "min must not exceed max", "max");
    }
  }
  return issues;
}

}  // namespace nonholo

#include "engine/plants/description_terms.h"

namespace nonholo {

namespace {

using Field = DescriptionLocation::Field;

void AddMatrix(const ExpressionMatrix& m, Field field, std::vector<DescribedTerm>* out) {
  for (std::size_t i = 0; i < m.size(); ++i) {
    for (std::size_t j = 0; j < m[i].size(); ++j) {
      out->push_back({{field, static_cast<int>(i), static_cast<int>(j), {}}, &m[i][j]});
    }
  }
}

/// The issue of expression error `e` at `where`.
TermIssue Issue(const DescriptionLocation& where, const ExpressionError& e) {
  TermIssue issue;
  issue.where = where;
  issue.column = e.column();
  issue.message = e.what();
  return issue;
}

}  // namespace

std::vector<DescribedTerm> DescriptionTerms(const PlantDescription& d) {
  std::vector<DescribedTerm> out;
  if (d.inertia.empty()) {
    out.push_back({{Field::kKineticEnergy, -1, -1, {}}, &d.kinetic_energy});
  } else {
    AddMatrix(d.inertia, Field::kInertia, &out);
  }
  out.push_back({{Field::kPotential, -1, -1, {}}, &d.potential});
  for (std::size_t i = 0; i < d.friction.size(); ++i) {
    out.push_back({{Field::kFriction, static_cast<int>(i), -1, {}}, &d.friction[i]});
  }
  AddMatrix(d.input_matrix, Field::kInputMatrix, &out);
  AddMatrix(d.constraints, Field::kConstraints, &out);
  AddMatrix(d.null_space, Field::kNullSpace, &out);
  for (std::size_t i = 0; i < d.points.size(); ++i) {
    out.push_back({{Field::kPoints, static_cast<int>(i), -1, "x"}, &d.points[i].x});
    out.push_back({{Field::kPoints, static_cast<int>(i), -1, "y"}, &d.points[i].y});
  }
  for (std::size_t i = 0; i < d.domain.size(); ++i) {
    out.push_back(
        {{Field::kDomain, static_cast<int>(i), -1, "expression"}, &d.domain[i].expression});
  }
  return out;
}

TermsReport CompileDescriptionTerms(const PlantDescription& d) {
  TermsReport report;
  ExpressionGraph graph;
  // A name ValidateDescription let through can still be a function's ("sin"): named there.
  const auto declare = [&](const std::string& name, Field field, std::size_t row) {
    try {
      graph.DeclareVariable(name);
    } catch (const ExpressionError& e) {
      DescriptionLocation where;
      where.field = field;
      where.row = static_cast<int>(row);
      where.member = "name";
      report.issues.push_back(Issue(where, e));
    }
  };
  for (std::size_t i = 0; i < d.coordinates.size(); ++i) {
    declare(d.coordinates[i].name, Field::kCoordinates, i);
  }
  for (std::size_t i = 0; i < d.coordinates.size(); ++i) {
    declare(d.coordinates[i].name + "_dot", Field::kCoordinates, i);
  }
  for (std::size_t i = 0; i < d.parameters.size(); ++i) {
    declare(d.parameters[i].name, Field::kParameters, i);
  }
  report.variables = graph.variable_count();
  if (!report.issues.empty()) return report;
  std::vector<NodeId> roots;
  for (const DescribedTerm& term : DescriptionTerms(d)) {
    try {
      roots.push_back(graph.Parse(*term.text));
    } catch (const ExpressionError& e) {
      report.issues.push_back(Issue(term.where, e));
    }
  }
  report.expressions = static_cast<int>(roots.size() + report.issues.size());
  report.graph_nodes = graph.size();
  if (!report.issues.empty()) return report;
  try {
    const Tape tape(graph, roots);
    report.operations = tape.size();
    report.cost = tape.cost();
  } catch (const ExpressionError& e) {
    report.issues.push_back(Issue(DescriptionLocation{}, e));
  }
  return report;
}

}  // namespace nonholo

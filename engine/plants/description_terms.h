#pragma once
/// @file description_terms.h
/// Every expression of a plant description (SPEC 9.1) parsed into one graph and compiled into one
/// tape: where each expression is, the parse errors at their expression and column, and the size
/// and cost of the terms' tape. The first step of the load-time checks (SPEC 9.3), and what
/// `POST /api/plants/check` and `nonholo plant check` report before the numerical checks.

#include <string>
#include <vector>

#include "engine/plants/plant_description.h"
#include "engine/plants/tape.h"

namespace nonholo {

/// One expression of a description and where it is.
struct DescribedTerm {
  DescriptionLocation where;
  const std::string* text = nullptr;  ///< into the description
};

/// The expressions of `d` in document order: kinetic_energy or every inertia entry, potential,
/// friction, input_matrix, constraints, null_space, then each point's x and y and each domain's
/// expression.
std::vector<DescribedTerm> DescriptionTerms(const PlantDescription& d);

/// An expression that does not parse: where it is, and the 1-based column of the offending
/// character (0 when the error is about the whole expression, e.g. its length).
struct TermIssue {
  DescriptionLocation where;
  int column = 0;
  std::string message;
};

/// What compiling the terms gives.
struct TermsReport {
  int expressions = 0;            ///< expressions parsed
  int variables = 0;              ///< inputs of the tape: q (n), q' (n, `NAME_dot`), the parameters
  int graph_nodes = 0;            ///< nodes of the shared graph (common subexpressions merged)
  int operations = 0;             ///< instructions of the tape of every term (0 when an issue)
  TapeCost cost;                  ///< what one evaluation of every term costs
  std::vector<TermIssue> issues;  ///< every expression that does not parse; empty: all did
};

/// Parses every term of `d` (which passed ValidateDescription) with the variables q, `NAME_dot`
/// of each coordinate and the parameters declared, in that order, and compiles them into one
/// tape. Reports every parse error, not the first; the tape only when there is none (its bound
/// of kMaxTapeOperations is an issue of the whole description).
TermsReport CompileDescriptionTerms(const PlantDescription& d);

}  // namespace nonholo

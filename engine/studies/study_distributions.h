#pragma once
/// @file study_distributions.h
/// The numbers of one study parameter (SPEC section 8): the list of a spacing and the inverse
/// CDF of a distribution, shared by the study's validation and its expansion.

#include <vector>

#include "engine/studies/study.h"

namespace nonholo {

/// The values of a spacing (count >= 1): linspace x_i = first + i (last - first) / (count - 1),
/// geomspace x_i = 10^(lg first + i (lg last - lg first) / (count - 1)), i = 0..count-1, with
/// x_0 = first and x_(count-1) = last exactly.
std::vector<double> SpacedValues(const Spacing& s);

/// A parameter's list: its `values`, or SpacedValues of its spacing; empty for a distribution
/// or a search range.
std::vector<double> ListOf(const Parameter& p);

/// P(min <= X <= max) of a normal or lognormal distribution whose fields are valid, computed in
/// the upper tail (F(min) > 1/2) from the survival function 1 - F, which keeps its precision.
double TruncationMass(const Distribution& d);

/// The inverse CDF F^-1(u) of a valid distribution at u in (0, 1), clamped to [min, max]:
/// uniform min + u (max - min); loguniform exp(ln min + u (ln max - ln min)); normal and
/// lognormal truncated to [min, max]: F^-1(F(min) + u (F(max) - F(min))) (Boost.Math).
double InverseCdf(const Distribution& d, double u);

}  // namespace nonholo

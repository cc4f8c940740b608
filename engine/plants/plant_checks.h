#pragma once
/// @file plant_checks.h
/// The checks of a described plant when it is loaded (SPEC 9.3), and their report (the answer of
/// `nonholo plant check` and `POST /api/plants/check`).

#include <string>
#include <vector>

#include "engine/plants/described_plant.h"

namespace nonholo {

/// Sample points of the checks besides q(0).
inline constexpr int kCheckPoints = 64;
/// Draws of one sample point before a domain that rejects all of them is an error.
inline constexpr int kCheckDraws = 1000;

/// One check over every sample point: its worst value (a residual, relative as stated per check,
/// or for a rank a ratio of singular values) and where it was seen.
struct PlantCheck {
  std::string name;        ///< e.g. "M positive definite"
  std::string condition;   ///< what is checked, e.g. "|A S| <= 1e-9 |A| |S|"
  double worst = 0.0;      ///< worst value over the points
  double tolerance = 0.0;  ///< the largest value allowed (the smallest with `minimum`)
  bool minimum = false;    ///< whether the value is bounded from below (a rank's sigma ratio)
  int worst_point = -1;    ///< the sample point of the worst value (0: q(0)); -1: none
  bool passed = true;
};

/// The report of the checks of SPEC 9.3 on one plant instance.
struct PlantCheckReport {
  int n = 0, m = 0, r = 0;
  std::vector<PlantCheck> checks;
  /// Sample points: (q, q' = S(q) u) with q within +-1 of q(0) and u within +-1; [0] at q(0).
  std::vector<Vec> q, qdot;
  double mbar_eigenvalue_min = 0.0;  ///< smallest eigenvalue of Mbar over the points
  double mbar_eigenvalue_max = 0.0;  ///< largest eigenvalue of Mbar over the points
  double mbar_condition = 0.0;       ///< largest condition number of Mbar over the points
  int tape_instructions = 0;         ///< instructions of the whole tape
  int rhs_ad_instructions = 0;       ///< instructions one right-hand side evaluates on AutoDiff
  int rhs_double_instructions = 0;   ///< ... and on doubles
  double rhs_seconds = 0.0;          ///< measured time of one Reduce() (s)
  /// Every failure: the field by its location, the point in the message.
  std::vector<DescriptionIssue> issues;
  bool ok() const { return issues.empty(); }
};

/// Runs the checks of SPEC 9.3 on `plant` at q(0) = `q0` (n entries) and at kCheckPoints points
/// drawn with a fixed seed: every term finite; M symmetric (1e-12 relative) and positive definite
/// (Cholesky); |A S| <= 1e-9 |A| |S|; sigma_min(S) >= 1e-9 sigma_max(S); sigma_min(Bbar) >=
/// 1e-9 sigma_max(Bbar) (Assumption 1); the Property 3' residual of Cbar <= 1e-9 (|Mbar'| +
/// 2 |Cbar|); with a kinetic energy, the polarization identities M_ii = 2 T(e_i), M_ij =
/// T(e_i + e_j) - T(e_i) - T(e_j) (1e-9 relative to max |M_ij|); a pose moving as a unicycle in S
/// and each joint's row of S the unit vector of its velocity (1e-12). A point outside a declared
/// domain is drawn again (at most kCheckDraws times; then the domain is named as the problem).
PlantCheckReport CheckDescribedPlant(const DescribedPlant& plant, const Vec& q0);

/// A compiled description and the report of the checks of its true plant.
struct CheckedDescription {
  std::shared_ptr<const DescribedModel> model;
  PlantCheckReport report;
};

/// Compiles `d` (the one compile step: throws DescriptionError with every issue of compiling,
/// each parse error with its column) and checks its true plant at q(0) = `q0` (zeros when
/// empty); the failures of the checks are the report's issues. What `nonholo plant check` and
/// `POST /api/plants/check` report.
CheckedDescription CompileAndCheck(PlantDescription d, const std::vector<double>& q0 = {});

/// CompileAndCheck, throwing DescriptionError also with every issue of the checks.
std::shared_ptr<const DescribedModel> LoadDescribedModel(PlantDescription d,
                                                         const std::vector<double>& q0 = {});

}  // namespace nonholo

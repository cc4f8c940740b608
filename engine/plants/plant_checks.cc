#include "engine/plants/plant_checks.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include "engine/format.h"

namespace nonholo {

namespace {

using Field = DescriptionLocation::Field;

DescriptionLocation Loc(Field field, int row = -1, int col = -1) {
  DescriptionLocation where;
  where.field = field;
  where.row = row;
  where.col = col;
  return where;
}

/// The point (q, q') with each coordinate by its name: "x = 0.1, th0 = 0; x_dot = -0.96, ...".
std::string PointText(const std::vector<DescribedVariable>& coordinates, const Vec& q,
                      const Vec& qdot) {
  std::string at, rate;
  for (std::size_t i = 0; i < coordinates.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    const std::string sep = i ? ", " : "";
    at += sep + coordinates[i].name + " = " + FormatNumber(q(k));
    rate += sep + coordinates[i].name + "_dot = " + FormatNumber(qdot(k));
  }
  return at + "; " + rate;
}

double SigmaRatio(const Mat& X) {
  const Eigen::JacobiSVD<Mat> svd(X);
  const auto& s = svd.singularValues();
  return s.maxCoeff() > 0.0 ? s.minCoeff() / s.maxCoeff() : 0.0;
}

/// Accumulates one check over the sample points and records the first failure as an issue.
class Checks {
 public:
  /// `coordinates` name q's entries in the point of a failure.
  Checks(PlantCheckReport* report, const std::vector<DescribedVariable>& coordinates)
      : report_(report), coordinates_(coordinates) {}

  /// Adds a check; a failure names `field` unless Record names a more precise place.
  int Add(std::string name, std::string condition, double tolerance, Field field,
          bool minimum = false) {
    report_->checks.push_back(
        {std::move(name), std::move(condition), 0.0, tolerance, minimum, -1, true});
    fields_.push_back(field);
    return static_cast<int>(report_->checks.size()) - 1;
  }

  /// The value of check `index` at point `point`; a failure names `where`.
  void Record(int index, int point, double residual, DescriptionLocation where = {}) {
    PlantCheck& c = report_->checks[static_cast<std::size_t>(index)];
    // NaN fails and is the worst.
    const double sign = c.minimum ? -1.0 : 1.0;
    const bool bad = !(sign * residual <= sign * c.tolerance);
    if (c.worst_point < 0 || !(sign * residual <= sign * c.worst)) {
      c.worst = residual;
      c.worst_point = point;
    }
    if (!bad || !c.passed) return;
    c.passed = false;
    if (where.field == Field::kDescription) where.field = fields_[static_cast<std::size_t>(index)];
    const auto p = static_cast<std::size_t>(point);
    report_->issues.push_back(
        {where, c.name + " fails (" + c.condition + "; got " + FormatNumber(residual) + ") at " +
                    PointText(coordinates_, report_->q[p], report_->qdot[p])});
  }

 private:
  PlantCheckReport* report_;
  const std::vector<DescribedVariable>& coordinates_;
  std::vector<Field> fields_;
};

/// The first non-finite entry of X, as (row, col), or (-1, -1).
std::pair<int, int> FirstNonFinite(const Mat& X) {
  for (int i = 0; i < X.rows(); ++i) {
    for (int j = 0; j < X.cols(); ++j) {
      if (!std::isfinite(X(i, j))) return {i, j};
    }
  }
  return {-1, -1};
}

/// The index of the first domain of `plant` that (q, q') lies outside of (NaN is outside).
std::optional<int> OutsideDomain(const DescribedPlant& plant,
                                 const std::vector<PlantDomain>& domains, const Vec& q,
                                 const Vec& qdot) {
  std::vector<double> values(domains.size());
  plant.DomainValues(q, qdot, values);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    if (!(v == v) || (domains[i].min && v < *domains[i].min) ||
        (domains[i].max && v > *domains[i].max)) {
      return static_cast<int>(i);
    }
  }
  return std::nullopt;
}

}  // namespace

PlantCheckReport CheckDescribedPlant(const DescribedPlant& plant, const Vec& q0) {
  const DescribedModel& model = plant.model();
  const PlantDescription& d = model.description();
  const int n = model.n(), r = model.r(), m = model.m();
  PlantCheckReport report;
  report.n = n;
  report.m = m;
  report.r = r;
  report.tape_instructions = model.tape().size();
  report.rhs_ad_instructions = model.rhs_cost_ad().total();
  report.rhs_double_instructions = model.rhs_cost_double().total();

  // The sample points: q(0), then 64 drawn with a fixed seed; u within +-1, q' = S(q) u.
  const std::vector<PlantDomain> domains = plant.domains();
  std::mt19937_64 rng(20221206);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int p = 0; p <= kCheckPoints; ++p) {
    bool inside = false;
    for (int draw = 0; draw < kCheckDraws && !inside; ++draw) {
      Vec q = q0, u(r);
      if (p > 0) {
        for (int i = 0; i < n; ++i) q(i) += unit(rng);
      }
      for (int i = 0; i < r; ++i) u(i) = unit(rng);
      const Vec qdot = plant.S(q) * u;
      const std::optional<int> outside = OutsideDomain(plant, domains, q, qdot);
      if (outside && p == 0) {
        report.issues.push_back({Loc(Field::kDomain, *outside),
                                 "q(0) (" + PointText(d.coordinates, q, qdot) +
                                     ") lies outside the domain '" +
                                     d.domain[static_cast<std::size_t>(*outside)].name + "'"});
        return report;
      }
      if (outside && draw + 1 == kCheckDraws) {
        report.issues.push_back({Loc(Field::kDomain, *outside),
                                 "no sample point within +-1 of q(0) lies inside the domain '" +
                                     d.domain[static_cast<std::size_t>(*outside)].name +
                                     "' after " + std::to_string(kCheckDraws) + " draws"});
        return report;
      }
      if (outside) continue;
      inside = true;
      report.q.push_back(q);
      report.qdot.push_back(qdot);
    }
  }

  const Field inertia = d.inertia.empty() ? Field::kKineticEnergy : Field::kInertia;
  Checks checks(&report, d.coordinates);
  const int finite = checks.Add("finite", "every term finite", 0.0, Field::kDescription);
  const int symmetric = checks.Add("M symmetric", "|M - M^T| <= 1e-12 |M|", 1e-12, inertia);
  const int definite = checks.Add("M positive definite", "Cholesky of M succeeds", 0.0, inertia);
  const int as = checks.Add("A S = 0", "|A S| <= 1e-9 |A| |S|", 1e-9, Field::kNullSpace);
  const int s_rank = checks.Add("S full column rank", "sigma_min(S) / sigma_max(S) >= 1e-9", 1e-9,
                                Field::kNullSpace, true);
  const int b_rank =
      checks.Add("Bbar of rank r (Assumption 1)", "sigma_min(S^T B) / sigma_max(S^T B) >= 1e-9",
                 1e-9, Field::kInputMatrix, true);
  const int p3 = checks.Add("Property 3'", "|sym(Mbar' - 2 Cbar)| <= 1e-9 (|Mbar'| + 2 |Cbar|)",
                            1e-9, Field::kDescription);
  const int polar = d.inertia.empty()
                        ? checks.Add("T quadratic in q'",
                                     "M_ii = 2 T(e_i), M_ij = T(e_i + e_j) - T(e_i) - T(e_j) "
                                     "within 1e-9 max |M_ij|",
                                     1e-9, Field::kKineticEnergy)
                        : -1;
  const int pose = d.pose ? checks.Add("pose moves as a unicycle",
                                       "x' = speed cos heading, y' = speed sin heading, heading' = "
                                       "turn_rate in S, within 1e-12",
                                       1e-12, Field::kNullSpace)
                          : -1;
  const int joints = d.joints.empty()
                         ? -1
                         : checks.Add("joints drive their coordinates",
                                      "row of the coordinate of S = e_velocity, within 1e-12",
                                      1e-12, Field::kNullSpace);

  report.mbar_eigenvalue_min = INFINITY;
  report.mbar_eigenvalue_max = -INFINITY;
  for (std::size_t p = 0; p < report.q.size(); ++p) {
    const int pt = static_cast<int>(p);
    const Vec& q = report.q[p];
    const Vec& qdot = report.qdot[p];
    const DescribedTerms t = plant.Terms(q, qdot);
    const Mat A = plant.A(q);

    // Finite: the first non-finite entry of the first term that has one.
    const std::pair<const Mat*, Field> terms[] = {
        {&t.M, inertia},           {&t.C, inertia},           {&t.B, Field::kInputMatrix},
        {&A, Field::kConstraints}, {&t.S, Field::kNullSpace}, {&t.Sdot, Field::kNullSpace}};
    bool all_finite = true;
    for (const auto& [X, field] : terms) {
      const auto [i, j] = FirstNonFinite(*X);
      if (i < 0) continue;
      all_finite = false;
      checks.Record(finite, pt, INFINITY,
                    field == Field::kKineticEnergy ? Loc(field) : Loc(field, i, j));
      break;
    }
    if (all_finite && !t.G.allFinite()) {
      all_finite = false;
      checks.Record(finite, pt, INFINITY, Loc(Field::kPotential));
    }
    if (all_finite && !t.F.allFinite()) {
      all_finite = false;
      const auto [i, j] = FirstNonFinite(t.F);
      checks.Record(finite, pt, INFINITY, Loc(Field::kFriction, i));
    }
    if (!all_finite) continue;
    checks.Record(finite, pt, 0.0);

    const double mmax = t.M.cwiseAbs().maxCoeff();
    checks.Record(symmetric, pt, (t.M - t.M.transpose()).cwiseAbs().maxCoeff() / mmax);
    const Eigen::LLT<Mat> llt(t.M);
    checks.Record(definite, pt, llt.info() == Eigen::Success ? 0.0 : 1.0);
    checks.Record(as, pt, (A * t.S).norm() / std::max(A.norm() * t.S.norm(), 1e-300));
    checks.Record(s_rank, pt, SigmaRatio(t.S));
    const Mat Bbar = t.S.transpose() * t.B;
    checks.Record(b_rank, pt, SigmaRatio(Bbar));

    const ReducedDynamics red = plant.Reduce(q, qdot);
    const Mat Mbard = ReducedInertiaDot<Plant>(plant, q, qdot);
    const Mat N = Mbard - 2.0 * red.Cbar;
    const Mat sym = 0.5 * (N + N.transpose());
    const double scale = Mbard.norm() + 2.0 * red.Cbar.norm();
    checks.Record(p3, pt, scale > 0.0 ? sym.norm() / scale : sym.norm());

    const Eigen::SelfAdjointEigenSolver<Mat> eig(red.Mbar, Eigen::EigenvaluesOnly);
    const double lo = eig.eigenvalues().minCoeff(), hi = eig.eigenvalues().maxCoeff();
    report.mbar_eigenvalue_min = std::min(report.mbar_eigenvalue_min, lo);
    report.mbar_eigenvalue_max = std::max(report.mbar_eigenvalue_max, hi);
    report.mbar_condition = std::max(report.mbar_condition, lo > 0.0 ? hi / lo : INFINITY);

    if (polar >= 0) {
      Vec T1(n);
      for (int i = 0; i < n; ++i) T1(i) = plant.KineticEnergy(q, Vec::Unit(n, i));
      double worst = 0.0;
      for (int i = 0; i < n; ++i) {
        for (int j = i; j < n; ++j) {
          const double polarized =
              i == j ? 2.0 * T1(i)
                     : plant.KineticEnergy(q, Vec::Unit(n, i) + Vec::Unit(n, j)) - T1(i) - T1(j);
          worst = std::max(worst, std::abs(t.M(i, j) - polarized));
        }
      }
      checks.Record(polar, pt, worst / mmax);
    }
    if (pose >= 0) {
      const PoseIndices pi = *plant.pose();
      const double heading = q(pi.heading);
      double worst = 0.0;
      int worst_row = pi.x;
      for (const auto& [row, expected] :
           {std::pair{pi.x, Vec(Vec::Unit(r, pi.speed) * std::cos(heading))},
            std::pair{pi.y, Vec(Vec::Unit(r, pi.speed) * std::sin(heading))},
            std::pair{pi.heading, Vec(Vec::Unit(r, pi.turn_rate))}}) {
        const double e = (t.S.row(row).transpose() - expected).cwiseAbs().maxCoeff();
        if (e > worst) {
          worst = e;
          worst_row = row;
        }
      }
      checks.Record(pose, pt, worst, Loc(Field::kNullSpace, worst_row));
    }
    if (joints >= 0) {
      double worst = 0.0;
      int worst_row = 0;
      for (const Joint& j : plant.joints()) {
        const double e =
            (t.S.row(j.coordinate).transpose() - Vec::Unit(r, j.velocity)).cwiseAbs().maxCoeff();
        if (e > worst) {
          worst = e;
          worst_row = j.coordinate;
        }
      }
      checks.Record(joints, pt, worst, Loc(Field::kNullSpace, worst_row));
    }
  }

  // The cost of one right-hand side, measured.
  constexpr int kRuns = 200;
  const auto start = std::chrono::steady_clock::now();
  double sink = 0.0;
  for (int k = 0; k < kRuns; ++k) sink += plant.Reduce(report.q[0], report.qdot[0]).Mbar(0, 0);
  report.rhs_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / kRuns;
  if (!std::isfinite(sink)) report.rhs_seconds = INFINITY;
  return report;
}

CheckedDescription CompileAndCheck(PlantDescription d, const std::vector<double>& q0) {
  const int n = d.n();
  CheckedDescription out;
  out.model = DescribedModel::Compile(std::move(d));
  const Vec start = q0.empty() ? Vec(Vec::Zero(n)) : ToVec(q0);
  out.report = CheckDescribedPlant(DescribedPlant::True(out.model), start);
  return out;
}

std::shared_ptr<const DescribedModel> LoadDescribedModel(PlantDescription d,
                                                         const std::vector<double>& q0) {
  CheckedDescription checked = CompileAndCheck(std::move(d), q0);
  if (!checked.report.ok()) throw DescriptionError(std::move(checked.report.issues));
  return std::move(checked.model);
}

}  // namespace nonholo

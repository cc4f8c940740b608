#pragma once
/// @file study.h
/// Studies (SPEC section 8): a base scenario, a list of parameters (scenario fields by JSON
/// pointer) and a design expand into N samples, each one complete scenario on which every
/// controller of the base runs. Sample k depends only on the study and k, so any sample is
/// produced alone, by any thread, shard or restarted process.
///
/// Expansion of sample k (G grid points x S inner samples, N = G S):
/// - The list-valued parameters (`values`, `linspace`, `geomspace`) form the grid, the first one
///   varying slowest. A `grid` design has only those: S = 1, grid point g = k.
/// - In the random designs (`monte_carlo`, `latin_hypercube`, `sobol`, S = `samples`), sample k
///   is grid point g = floor(k / S) with inner sample j = k mod S, and every grid point gets the
///   same inner samples. The distribution-valued parameters p = 0..P-1 (in list order) take
///   uniform numbers u_p in (0, 1) from the design (below), then x_p = F_p^-1(u_p).
///   - monte_carlo: u_p = U(the p-th output of stream j),
///   - latin_hypercube: u_p = (pi_p(j) + U(the p-th output of stream j)) / S, where pi_p is the
///     p-th random permutation (RandomRanks) drawn from the design stream: one sample per
///     stratum [i/S, (i+1)/S) of each parameter,
///   - sobol: u_p = U(coordinate p of point j of Boost's Sobol sequence, scrambled by a linear
///     matrix scramble and digital shift drawn from the design stream),
///   - sobol_indices (distributions only, no grid; `samples` is the n rows of the matrices, so
///     S = n (P + 2)): the radial design of Saltelli et al. (2010) for Sobol indices
///     (engine/sensitivity.h). Row b = floor(j / (P + 2)) is point b of the scrambled Sobol
///     sequence of dimension 2P: A_b its first P coordinates, B_b its last P; draw r = j mod
///     (P + 2) takes u = A_b (r = 0), B_b (r = 1) or A_b with coordinate i = r - 2 from B_b
///     (A_B^(i), r >= 2),
///   where U is ToUnitInterval, stream j is RandomEngine seeded with StreamSeed(seed, j), and the
///   design stream is RandomEngine seeded with StreamSeed(seed, kDesignStream) (engine/random.h).
/// - Inverse CDFs F^-1: uniform a + u (b - a); loguniform exp(ln a + u (ln b - ln a)); normal
///   and lognormal truncated to [a, b]: F^-1(F(a) + u (F(b) - F(a))) with Boost.Math's cdf and
///   quantile (in the upper tail, through their complements, for precision), clamped to [a, b].
/// - The value set in the scenario is the number x, times the value of `relative_to` in the same
///   sample (that of an earlier parameter with that pointer, else the base's) when given, and
///   rounded to a whole number for an integer field (a count).
///
/// This header is the public face of studies; the implementation is split by concept:
/// study.cc (the document's vocabulary), study_distributions.cc (a parameter's list or inverse
/// CDF, study_distributions.h), study_validation.cc (ValidateStudy, StudyWarnings) and
/// study_expansion.cc (StudyExpansion).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "engine/scenario/scenario.h"
#include "engine/studies/random.h"

namespace nonholo {

/// A distribution of a parameter. Which fields a type takes:
/// - "uniform" {min, max}: x uniform on [min, max];
/// - "loguniform" {min, max}: ln x uniform on [ln min, ln max], 0 < min;
/// - "normal" {mean, sd, min, max}: N(mean, sd^2) truncated to [min, max];
/// - "lognormal" {mu, sigma, min, max}: ln x ~ N(mu, sigma^2), truncated to [min, max], 0 < min.
/// min < max is required for every type; an absent field is nullopt (and a field the type does
/// not take must be absent).
struct Distribution {
  std::string type;             ///< "uniform", "loguniform", "normal" or "lognormal"
  std::optional<double> min;    ///< lower end of the support or of the truncation
  std::optional<double> max;    ///< upper end of the support or of the truncation
  std::optional<double> mean;   ///< normal: mean
  std::optional<double> sd;     ///< normal: standard deviation (> 0)
  std::optional<double> mu;     ///< lognormal: mean of ln x
  std::optional<double> sigma;  ///< lognormal: standard deviation of ln x (> 0)
};

/// `linspace` [first, last, count] (x_i = first + i (last - first) / (count - 1), as NumPy's
/// linspace) or, when geometric, `geomspace` [first, last, count] from first to last
/// geometrically (x_i = 10^(lg first + i (lg last - lg first) / (count - 1)), as NumPy's
/// geomspace); the last entry is `last` exactly; count = 1 gives [first]. `logspace` is an
/// older name of geomspace (not NumPy's logspace, whose ends are exponents).
struct Spacing {
  double first = 0.0;
  double last = 0.0;
  std::int64_t count = 0;  ///< >= 1
  bool geometric = false;  ///< geomspace (0 < first, last)
  bool logspace = false;   ///< geometric, written "logspace" (kept so a document reads back)
};

/// The name of a spacing in a study document: "linspace", "geomspace" or "logspace".
std::string_view SpacingName(const Spacing& s);

/// The search interval of a tuned controller field (design "optimize"): the optimiser searches
/// x in [min, max], on a linear scale or, when `log`, in ln x (0 < min).
struct SearchRange {
  double min = 0.0;
  double max = 0.0;
  bool log = false;  ///< scale "log" (else "linear")
};

/// One varied scenario field.
struct Parameter {
  std::string pointer;  ///< numeric leaf of the base (see engine/scenario_fields.h)
  /// Its numbers: a list (`values`), a spacing, a distribution (random designs and the inner
  /// plants of "optimize") or a search range (the tuned controller fields of "optimize").
  std::variant<std::vector<double>, Spacing, Distribution, SearchRange> values;
  std::string relative_to;  ///< a numeric leaf; empty: the numbers are the values themselves
};

/// One term of a tuning objective: weight w times the scalar sample metric `metric`.
struct ObjectiveTerm {
  std::string metric;  ///< a name of SampleMetrics(), e.g. "e_q.table_norm"
  double weight = 1.0;
};

/// The settings of design "optimize" (engine/tuning.h): every controller is tuned over its own
/// SearchRange parameters by the same algorithm, budget, seed and objective
///   J(gains) = A_j( sum_t w_t m_t(gains, plant j) ),
/// A the aggregate over the inner plants j (the non-controller parameters as a study of their
/// own: a grid of their lists times `inner_samples` draws of their distributions), a failed run
/// counting +infinity.
struct Optimization {
  std::string algorithm = "bobyqa";  ///< one of TuningAlgorithms()
  std::int64_t evaluations = 0;      ///< the budget per controller (>= 1), used exactly
  std::vector<ObjectiveTerm> objective;
  std::string aggregate = "mean";     ///< "mean", "p90" or "max" over the inner plants
  std::string inner = "monte_carlo";  ///< the inner design: monte_carlo, latin_hypercube, sobol
  std::optional<std::int64_t> inner_samples;  ///< its draws; required iff a distribution
  std::uint64_t inner_seed = 0;               ///< its seed
  /// The validation study of the tuned controllers: this many draws of the same distributions
  /// (seed validation_seed, which should differ from inner_seed: plants the tuning never saw).
  std::int64_t validation_samples = 100;
  std::uint64_t validation_seed = 1;
};

/// The design and its sample count and seed.
struct Design {
  /// "grid", "monte_carlo", "latin_hypercube", "sobol", "sobol_indices" or "optimize"
  std::string type = "grid";
  /// Inner samples S per grid point: required (>= 1) by the random designs, absent for "grid"
  /// and "optimize".
  std::optional<std::int64_t> samples;
  std::uint64_t seed = 0;  ///< seed of the random designs; of the optimiser for "optimize"
  Optimization optimize;   ///< design "optimize" only
};

/// A study document as structs (the JSON codec maps the document onto these).
struct Study {
  std::string name = "unnamed";
  std::string description;
  Scenario base;  ///< the resolved base scenario (defaults applied, a preset expanded)
  Design design;
  std::vector<Parameter> parameters;
};

/// Names accepted for /design/type and /parameters/i/distribution/type.
std::vector<std::string> DesignTypes();        ///< {"grid", "monte_carlo", ...}
std::vector<std::string> DistributionTypes();  ///< {"uniform", "loguniform", ...}
/// Names accepted for /design/algorithm: "bobyqa", "sbplx", "neldermead", "cobyla", "crs2",
/// "isres", "direct_l" (NLopt's LN_BOBYQA, LN_SBPLX, LN_NELDERMEAD, LN_COBYLA, GN_CRS2_LM,
/// GN_ISRES, GN_DIRECT_L).
std::vector<std::string> TuningAlgorithms();
/// Names accepted for /design/aggregate: "mean", "p90", "max".
std::vector<std::string> TuningAggregates();

/// Whether a design type is a random one: "monte_carlo", "latin_hypercube", "sobol" or
/// "sobol_indices".
bool IsRandomDesign(const std::string& type);
/// Whether the study's design is "sobol_indices".
bool IsSobolIndices(const Study& study);
/// Whether the study's design is "optimize".
bool IsOptimize(const Study& study);
/// The number of distribution-valued parameters of a study: the inputs of its random design.
std::size_t CountDistributions(const Study& study);

/// Whether a pointer names a controller field ("/controllers/...").
bool IsControllerPointer(std::string_view pointer);
/// The study of the inner plants of an "optimize" study: its base, its non-controller
/// parameters and the inner design (a grid without distributions), or, with `validation`, the
/// validation draws (validation_samples, validation_seed). No parameters when it has none.
Study InnerStudy(const Study& study, bool validation = false);

/// Most parameters one study may vary.
inline constexpr std::size_t kMaxStudyParameters = 32;

/// Bounds a caller (the server, the command line) puts on studies.
struct StudyLimits {
  std::uint64_t max_samples = 100000;  ///< largest N
};

/// One problem found in a study: the JSON pointer into the study document and what is wrong.
/// A problem of one sample also names the sample and the scenario field.
struct StudyIssue {
  std::string pointer;                  ///< e.g. "/parameters/1/pointer", "/design/samples"
  std::string message;                  ///< what is wrong and what is allowed
  std::optional<std::uint64_t> sample;  ///< the sample k that is invalid, if it is about one
  std::string field;  ///< the scenario field of that sample (or at that bound) that is invalid
};

/// Checks a study before anything runs, in this order (a stage runs only when the ones before
/// found nothing):
/// 1. the definition: the base (Validate; pointers "/base/..."); the design type, `samples`
///    (>= 1, required by and only for the random designs); at least one and at most
///    kMaxStudyParameters parameters; every `pointer` and `relative_to` names a numeric leaf of
///    the base (relative_to: itself, an earlier parameter or an unvaried field, not a later
///    parameter); no pointer twice; lists not empty and finite, spacing counts >= 1, logspace
///    ends > 0; distributions of a known type with their fields (and no others), finite,
///    min < max, sd and sigma > 0, min > 0 for loguniform and lognormal, a truncation interval
///    holding a probability of at least 1e-12; distributions only in random designs, and at
///    least one in a random design; spacing counts and N = G S at most limits.max_samples;
/// 2. each parameter alone (the others at the base's values, relative_to at the base's value):
///    every `values` entry, both ends of a spacing and both bounds [min, max] of a distribution
///    make a valid scenario (pointer at that number, e.g. "/parameters/0/values/2",
///    "/parameters/0/linspace/1", "/parameters/1/distribution/max"; the first bad number of
///    each parameter is reported);
///    a search range's ends likewise ("/parameters/0/min", "/parameters/0/max");
/// 3. every one of the N samples (for "optimize": every inner plant) makes a valid scenario: the
/// first invalid sample is reported
///    (pointer "/parameters/i" of the parameter that sets the invalid field, else
///    "/parameters"), with the number of invalid samples. Checking all N is cheap: about
///    5 microseconds a sample (expand, materialize, Validate), half a second of CPU for 100,000
///    (tests/bench/engine_study_bench).
/// Returns every issue found (empty: valid).
std::vector<StudyIssue> ValidateStudy(const Study& study, const StudyLimits& limits = {});

/// Stage 1 of ValidateStudy alone (the definition, N = G S at most limits.max_samples): what
/// StudyExpansion requires. Returns every issue found (empty: the study expands).
std::vector<StudyIssue> DefinitionIssues(const Study& study, const StudyLimits& limits);

/// What a valid study does that its author may not mean (pointer and message; sample and field
/// empty): a `logspace` (read as geomspace); a varied field the base ignores (a /disturbance/
/// field with the disturbance disabled, /simulation/dt under dopri5, /simulation/rtol, atol or
/// max_step under rk4); a Sobol design whose S is not a power of two (its balance properties
/// hold for powers of two).
std::vector<StudyIssue> StudyWarnings(const Study& study);

/// One sample of a study.
struct Sample {
  std::uint64_t index = 0;       ///< k
  std::uint64_t grid_point = 0;  ///< g = floor(k / S)
  std::uint64_t draw = 0;        ///< inner sample j = k mod S (0 for a grid)
  std::vector<double> numbers;   ///< per parameter, its number x (list entry or draw)
  std::vector<double> values;    ///< per parameter, the value set in the scenario
};

/// A study made ready for expansion: its grid lists, permutations and Sobol scramble computed
/// once (O(S P) memory for a Latin hypercube, O(P) otherwise). Immutable, so one expansion
/// serves any number of threads.
class StudyExpansion {
 public:
  /// Throws std::invalid_argument naming the first issue when the study's definition (stage 1
  /// of ValidateStudy, which bounds N by `limits`) is invalid. The samples themselves are not
  /// validated here.
  explicit StudyExpansion(Study study, const StudyLimits& limits = {});

  const Study& study() const { return study_; }
  /// N = G S; for "optimize" the evaluations of each controller (sample k = evaluation k, every
  /// sample the base: the gains of an evaluation are in its row, not in the sample).
  std::uint64_t size() const { return grid_points_ * samples_; }
  std::uint64_t grid_points() const { return grid_points_; }    ///< G (1 without lists)
  std::uint64_t samples_per_point() const { return samples_; }  ///< S (1 for a grid)
  /// Indices of the list-valued parameters, the first varying slowest.
  const std::vector<std::size_t>& grid_parameters() const { return grid_parameters_; }
  /// The distribution-valued parameters (the inputs of a random design), in order.
  const std::vector<std::size_t>& random_parameters() const { return random_parameters_; }
  /// The list of parameter i (empty for a distribution).
  const std::vector<double>& list(std::size_t i) const { return lists_[i]; }

  /// Sample k < size() (std::out_of_range otherwise).
  Sample Expand(std::uint64_t k) const;
  /// The scenario of a sample: the base with every parameter's value set.
  Scenario Materialize(const Sample& sample) const;

 private:
  /// The numbers x of the distribution-valued parameters for inner sample j.
  std::vector<double> Draws(std::uint64_t j) const;

  Study study_;
  std::vector<std::vector<double>> lists_;      ///< per parameter: its list, or empty
  std::vector<std::size_t> grid_parameters_;    ///< list-valued parameters
  std::vector<std::size_t> random_parameters_;  ///< distribution-valued parameters
  std::vector<bool> integer_;                   ///< per parameter: an integer field
  std::vector<int> relative_source_;    ///< per parameter: earlier parameter of relative_to, or -1
  std::vector<double> base_reference_;  ///< per parameter: the base's value of relative_to
  std::vector<double> base_values_;     ///< "optimize": per parameter, the base's value
  std::uint64_t grid_points_ = 1;
  std::uint64_t samples_ = 1;
  std::vector<std::vector<std::uint32_t>> strata_;  ///< Latin hypercube: pi_p per parameter
  std::optional<SobolPoints> sobol_;
};

/// Sample k of a study, without expanding the others (builds a StudyExpansion: for many samples
/// build one and call Expand).
Sample ExpandSample(const Study& study, std::uint64_t k, const StudyLimits& limits = {});

}  // namespace nonholo

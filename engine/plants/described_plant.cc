#include "engine/plants/described_plant.h"

#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <unsupported/Eigen/AutoDiff>
#include <utility>

namespace nonholo {

namespace {

using Field = DescriptionLocation::Field;
/// A value and its N partials with respect to q (N = n: the AutoDiff pass carries no partial of
/// a coordinate the plant does not have).
template <int N>
using AdN = Eigen::AutoDiffScalar<Eigen::Matrix<double, N, 1>>;

/// Calls f.template operator()<N>() with N = n, 1 <= n <= kMaxDof (ValidateDescription bounds a
/// model's n): the one place where a run-time n selects the fixed-size code.
template <class F>
decltype(auto) WithDof(int n, F&& f) {
  static_assert(kMaxDof == 6, "one case per n");
  switch (n) {
    case 1:
      return f.template operator()<1>();
    case 2:
      return f.template operator()<2>();
    case 3:
      return f.template operator()<3>();
    case 4:
      return f.template operator()<4>();
    case 5:
      return f.template operator()<5>();
    default:
      return f.template operator()<6>();
  }
}

DescriptionLocation Loc(Field field, int row = -1, int col = -1, std::string member = "") {
  DescriptionLocation where;
  where.field = field;
  where.row = row;
  where.col = col;
  where.member = std::move(member);
  return where;
}

std::string JoinIssues(const std::vector<DescriptionIssue>& issues) {
  std::string out = "invalid plant description:";
  for (const auto& i : issues) out += " " + i.message + ";";
  out.pop_back();
  return out;
}

/// A thread's workspace of scalars T and the identity of the DescribedPlant whose parameter
/// values it holds in its parameter slots (0: none yet).
template <class T>
struct ThreadWorkspaceState {
  std::vector<T> values;
  std::uint64_t parameters_of = 0;
};

/// A few workspaces of scalars T per thread, so that the plants a run alternates between (the
/// true plant and the nominal model) each keep their own parameters in place.
template <class T>
struct ThreadWorkspaces {
  std::array<ThreadWorkspaceState<T>, 4> states;
  std::size_t next = 0;  ///< the workspace a plant that holds none takes (round robin)
};

/// The calling thread's workspace of scalars T for the plant `identity`: the one that holds its
/// parameters, else the next in turn (the caller fills it). Grown to `size` on first use (growing
/// keeps the values, and so the parameters it holds), then reused.
template <class T>
ThreadWorkspaceState<T>& ThreadWorkspace(std::size_t size, std::uint64_t identity) {
  thread_local ThreadWorkspaces<T> w;
  ThreadWorkspaceState<T>* state = nullptr;
  for (ThreadWorkspaceState<T>& s : w.states) {
    if (s.parameters_of == identity) state = &s;
  }
  if (state == nullptr) {
    state = &w.states[w.next];
    w.next = (w.next + 1) % w.states.size();
  }
  if (state->values.size() < size) state->values.resize(size);
  return *state;
}

/// Writes `values` into `slots` (a workspace's parameter slots) unless `state` already holds
/// those of the plant `identity`: evaluations write only the slots after the inputs, so the
/// parameter slots keep the values of the last plant that filled them.
template <class T>
void HoldParameters(std::uint64_t identity, const std::vector<double>& values, std::span<T> slots,
                    ThreadWorkspaceState<T>* state) {
  if (state->parameters_of == identity) return;
  for (std::size_t k = 0; k < values.size(); ++k) slots[k] = T(values[k]);
  state->parameters_of = identity;
}

/// sum_{k < N} a_k b_k, summed in the order of Eigen's vectorized reduction of a run-time
/// length (Redux.h, LinearVectorizedTraversal without unrolling), which computes each coefficient
/// of a run-time-size product: lane l of two packet sums of P products takes the products
/// l, l + 2P, ... and l + P, l + 3P, ...; the two are added, then the remaining whole packet,
/// then the lanes (halving, as predux does), then the tail one by one.
template <int N>
[[gnu::always_inline]] inline double PacketOrderDot(const double* a, const double* b) {
  constexpr int P = Eigen::internal::packet_traits<double>::size;
  constexpr int kAligned = N / P * P, kAligned2 = N / (2 * P) * (2 * P);
  if constexpr (kAligned == 0) {
    double sum = a[0] * b[0];
    for (int k = 1; k < N; ++k) sum += a[k] * b[k];
    return sum;
  } else {
    std::array<double, P> p0;
    for (int l = 0; l < P; ++l) p0[l] = a[l] * b[l];
    if constexpr (kAligned > P) {
      std::array<double, P> p1;
      for (int l = 0; l < P; ++l) p1[l] = a[P + l] * b[P + l];
      for (int k = 2 * P; k < kAligned2; k += 2 * P) {
        for (int l = 0; l < P; ++l) {
          p0[l] += a[k + l] * b[k + l];
          p1[l] += a[k + P + l] * b[k + P + l];
        }
      }
      for (int l = 0; l < P; ++l) p0[l] += p1[l];
      if constexpr (kAligned > kAligned2) {
        for (int l = 0; l < P; ++l) p0[l] += a[kAligned2 + l] * b[kAligned2 + l];
      }
    }
    for (int half = P / 2; half >= 1; half /= 2) {
      for (int l = 0; l < half; ++l) p0[l] += p0[l + half];
    }
    double sum = p0[0];
    for (int k = kAligned; k < N; ++k) sum += a[k] * b[k];
    return sum;
  }
}

/// A new DescribedPlant identity: unique in the process, never 0.
std::uint64_t NewPlantIdentity() {
  static std::atomic<std::uint64_t> last{0};
  return last.fetch_add(1, std::memory_order_relaxed) + 1;
}

/// Calls f.template operator()<N, R>() with N = n and R = r, 1 <= r <= n <= kMaxDof (the sizes
/// ValidateDescription allows): the reduction's matrices then have sizes fixed at compile time.
template <int N = 1, int R = 1, class F>
decltype(auto) WithSizes(int n, int r, F&& f) {
  if constexpr (N == kMaxDof && R == kMaxDof) {
    return f.template operator()<N, R>();
  } else {
    if (n == N && r == R) return f.template operator()<N, R>();
    if constexpr (R < N) {
      return WithSizes<N, R + 1>(n, r, f);
    } else {
      return WithSizes<N + 1, 1>(n, r, f);
    }
  }
}

/// Parses the expressions of a description into one graph, remembering the problems.
class Parser {
 public:
  Parser(ExpressionGraph* g, std::vector<DescriptionIssue>* issues) : g_(g), issues_(issues) {}

  NodeId Parse(const std::string& text, DescriptionLocation where) {
    try {
      return g_->Parse(text);
    } catch (const ExpressionError& e) {
      issues_->push_back({std::move(where), e.what(), e.column()});
      return kNoNode;
    }
  }

  std::vector<NodeId> Matrix(const ExpressionMatrix& m, Field field) {
    std::vector<NodeId> out;
    for (std::size_t i = 0; i < m.size(); ++i) {
      for (std::size_t j = 0; j < m[i].size(); ++j) {
        out.push_back(Parse(m[i][j], Loc(field, static_cast<int>(i), static_cast<int>(j))));
      }
    }
    return out;
  }

 private:
  ExpressionGraph* g_;
  std::vector<DescriptionIssue>* issues_;
};

/// The values at the workspace slots `slots` (row-major) into *out (already sized).
template <class T, class Out>
void ReadValues(std::span<const T> w, const std::vector<int>& slots, Out* out) {
  const auto rows = out->rows(), cols = out->cols();
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      (*out)(i, j) = expression_math::Value(
          w[static_cast<std::size_t>(slots[static_cast<std::size_t>(i * cols + j)])]);
    }
  }
}

/// The values at the workspace slots `slots` as a rows x cols matrix.
template <class T>
Mat Values(std::span<const T> w, const std::vector<int>& slots, int rows, int cols) {
  Mat out(rows, cols);
  ReadValues(w, slots, &out);
  return out;
}

/// The directional derivative sum_k dX/dq_k q'_k of the outputs at the workspace slots `slots`
/// (rows x cols) from their N AutoDiff partials, into *out (already rows x cols).
template <int N, class Out>
void Directional(std::span<const AdN<N>> w, const std::vector<int>& slots,
                 const Eigen::Matrix<double, N, 1>& qdot, Out* out) {
  const auto rows = out->rows(), cols = out->cols();
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      (*out)(i, j) = w[static_cast<std::size_t>(slots[static_cast<std::size_t>(i * cols + j)])]
                         .derivatives()
                         .dot(qdot);
    }
  }
}

}  // namespace

DescriptionError::DescriptionError(std::vector<DescriptionIssue> issues)
    : std::invalid_argument(JoinIssues(issues)), issues_(std::move(issues)) {}

std::shared_ptr<const DescribedModel> DescribedModel::Compile(PlantDescription d) {
  std::vector<DescriptionIssue> issues = ValidateDescription(d);
  if (!issues.empty()) throw DescriptionError(std::move(issues));
  std::shared_ptr<DescribedModel> model(new DescribedModel(std::move(d)));
  const PlantDescription& desc = model->d_;
  const int n = desc.n(), r = desc.r();
  model->n_ = n;
  model->r_ = r;

  model->graph_ = std::make_unique<ExpressionGraph>();
  ExpressionGraph& g = *model->graph_;
  // A name ValidateDescription let through can still be a function's ("sin"): named there.
  const auto declare = [&](const std::string& name, Field field, std::size_t row) {
    try {
      g.DeclareVariable(name);
    } catch (const ExpressionError& e) {
      issues.push_back({Loc(field, static_cast<int>(row), -1, "name"), e.what()});
    }
  };
  for (std::size_t i = 0; i < desc.coordinates.size(); ++i) {
    declare(desc.coordinates[i].name, Field::kCoordinates, i);
  }
  for (std::size_t i = 0; i < desc.coordinates.size(); ++i) {
    declare(desc.coordinates[i].name + "_dot", Field::kCoordinates, i);
  }
  for (std::size_t i = 0; i < desc.parameters.size(); ++i) {
    declare(desc.parameters[i].name, Field::kParameters, i);
  }
  if (!issues.empty()) throw DescriptionError(std::move(issues));

  Parser parse(&g, &issues);
  std::vector<NodeId> M;
  NodeId T = kNoNode;
  if (!desc.kinetic_energy.empty()) {
    T = parse.Parse(desc.kinetic_energy, Loc(Field::kKineticEnergy, -1, -1));
  } else {
    M = parse.Matrix(desc.inertia, Field::kInertia);
  }
  const NodeId V = parse.Parse(desc.potential, Loc(Field::kPotential, -1, -1));
  std::vector<NodeId> F;
  for (std::size_t i = 0; i < desc.friction.size(); ++i) {
    F.push_back(parse.Parse(desc.friction[i], Loc(Field::kFriction, static_cast<int>(i), -1)));
  }
  const std::vector<NodeId> B = parse.Matrix(desc.input_matrix, Field::kInputMatrix);
  const std::vector<NodeId> A = parse.Matrix(desc.constraints, Field::kConstraints);
  const std::vector<NodeId> S = parse.Matrix(desc.null_space, Field::kNullSpace);
  std::vector<NodeId> points, domain;
  for (std::size_t i = 0; i < desc.points.size(); ++i) {
    const int row = static_cast<int>(i);
    points.push_back(parse.Parse(desc.points[i].x, Loc(Field::kPoints, row, -1, "x")));
    points.push_back(parse.Parse(desc.points[i].y, Loc(Field::kPoints, row, -1, "y")));
  }
  for (std::size_t i = 0; i < desc.domain.size(); ++i) {
    domain.push_back(parse.Parse(desc.domain[i].expression,
                                 Loc(Field::kDomain, static_cast<int>(i), -1, "expression")));
  }
  if (!issues.empty()) throw DescriptionError(std::move(issues));
  if (T != kNoNode) {
    // M_ij = d^2 T / dq'_i dq'_j: the upper triangle, mirrored.
    M.assign(static_cast<std::size_t>(n * n), kNoNode);
    for (int i = 0; i < n; ++i) {
      const NodeId dTi = g.Derivative(T, n + i);
      for (int j = i; j < n; ++j) {
        M[static_cast<std::size_t>(i * n + j)] = M[static_cast<std::size_t>(j * n + i)] =
            g.Derivative(dTi, n + j);
      }
    }
  }
  if (F.empty()) F.assign(static_cast<std::size_t>(n), g.Constant(0.0));

  std::vector<NodeId> outputs;
  const auto add = [&outputs](const std::vector<NodeId>& nodes, std::vector<int>* out) {
    for (NodeId id : nodes) {
      out->push_back(static_cast<int>(outputs.size()));
      outputs.push_back(id);
    }
  };
  add(M, &model->out_M_);
  add(S, &model->out_S_);
  add(B, &model->out_B_);
  add(A, &model->out_A_);
  add(F, &model->out_F_);
  add(points, &model->out_points_);
  add(domain, &model->out_domain_);
  model->out_V_ = static_cast<int>(outputs.size());
  outputs.push_back(V);
  if (T != kNoNode) {
    model->out_T_ = static_cast<int>(outputs.size());
    outputs.push_back(T);
  }
  try {
    model->tape_ = std::make_unique<Tape>(g, std::span<const NodeId>(outputs));
  } catch (const ExpressionError& e) {
    throw DescriptionError({{Loc(Field::kDescription, -1, -1), e.what()}});
  }
  const Tape& tape = *model->tape_;

  // Terms of q alone must not read a velocity (structurally).
  const auto only_q = [&](const std::vector<int>& outs, int cols, Field field, const char* what) {
    for (std::size_t k = 0; k < outs.size(); ++k) {
      for (int i = 0; i < n; ++i) {
        if (!tape.DependsOn(outs[k], n + i)) continue;
        // cols = 0: a scalar term; a point has its x and y.
        const int row = cols ? static_cast<int>(k) / cols : -1;
        const int col = cols ? static_cast<int>(k) % cols : -1;
        const DescriptionLocation where = field == Field::kPoints
                                              ? Loc(field, row, -1, col == 0 ? "x" : "y")
                                              : Loc(field, row, col);
        issues.push_back({where, std::string(what) + " must depend on q only (got " +
                                     desc.coordinates[static_cast<std::size_t>(i)].name + "_dot)"});
        break;
      }
    }
  };
  if (T != kNoNode) {
    for (std::size_t k = 0; k < model->out_M_.size(); ++k) {
      for (int i = 0; i < n; ++i) {
        if (!tape.DependsOn(model->out_M_[k], n + i)) continue;
        issues.push_back({Loc(Field::kKineticEnergy, -1, -1),
                          "T must be a quadratic form in q' (d^2 T / dq'_" +
                              std::to_string(static_cast<int>(k) / n) + " dq'_" +
                              std::to_string(static_cast<int>(k) % n) + " depends on " +
                              desc.coordinates[static_cast<std::size_t>(i)].name + "_dot)"});
        k = model->out_M_.size() - 1;
        break;
      }
    }
  } else {
    only_q(model->out_M_, n, Field::kInertia, "the inertia");
  }
  only_q({model->out_V_}, 0, Field::kPotential, "V");
  only_q(model->out_B_, r, Field::kInputMatrix, "B");
  only_q(model->out_A_, n, Field::kConstraints, "A");
  only_q(model->out_S_, r, Field::kNullSpace, "S");
  only_q(model->out_points_, 2, Field::kPoints, "a point");
  if (!issues.empty()) throw DescriptionError(std::move(issues));

  const auto join = [](std::initializer_list<const std::vector<int>*> parts) {
    std::vector<int> all;
    for (const auto* p : parts) all.insert(all.end(), p->begin(), p->end());
    return all;
  };
  const std::vector<int> v = {model->out_V_};
  Tape& t = *model->tape_;
  model->group_ad_ = t.AddGroup(join({&model->out_M_, &model->out_S_, &v}));
  // B and F on doubles after the AutoDiff pass, from its values (only their own instructions).
  const std::vector<int> bf = join({&model->out_B_, &model->out_F_}), ad = {model->group_ad_};
  model->group_bf_ = t.AddGroup(bf, ad);
  model->group_b_ = t.AddGroup(model->out_B_, ad);
  model->group_sb_ = t.AddGroup(join({&model->out_S_, &model->out_B_}));
  model->group_s_ = t.AddGroup(model->out_S_);
  model->group_a_ = t.AddGroup(model->out_A_);
  model->group_v_ = t.AddGroup(v);
  model->group_t_ = model->out_T_ >= 0 ? t.AddGroup({model->out_T_}) : Tape::kAll;
  model->group_points_ = t.AddGroup(model->out_points_);
  model->group_domain_ = t.AddGroup(model->out_domain_);
  const auto slots = [&tape](const std::vector<int>& outs) {
    std::vector<int> out;
    for (int o : outs) out.push_back(tape.output_slot(o));
    return out;
  };
  model->slot_M_ = slots(model->out_M_);
  model->slot_S_ = slots(model->out_S_);
  model->slot_B_ = slots(model->out_B_);
  model->slot_A_ = slots(model->out_A_);
  model->slot_F_ = slots(model->out_F_);
  model->slot_V_ = tape.output_slot(model->out_V_);
  for (std::size_t e = 0; e < model->out_M_.size(); ++e) {
    for (int i = 0; i < n; ++i) {
      if (tape.DependsOn(model->out_M_[e], i)) {
        model->varying_M_.push_back(static_cast<int>(e));
        break;
      }
    }
  }
  return model;
}

std::vector<double> DescribedModel::TrueParameters() const {
  std::vector<double> out;
  for (const auto& p : d_.parameters) out.push_back(p.value);
  return out;
}

std::vector<double> DescribedModel::NominalParameters(std::vector<double> true_values) const {
  std::vector<double> out = true_values.empty() ? TrueParameters() : std::move(true_values);
  for (const auto& [name, value] : d_.nominal) {
    for (std::size_t i = 0; i < d_.parameters.size(); ++i) {
      if (d_.parameters[i].name == name) out[i] = value;
    }
  }
  return out;
}

DescribedPlant::DescribedPlant(std::shared_ptr<const DescribedModel> model,
                               std::vector<double> parameters, bool friction)
    : model_(std::move(model)),
      parameters_(std::move(parameters)),
      friction_(friction),
      identity_(NewPlantIdentity()) {
  if (parameters_.size() != model_->d_.parameters.size()) {
    throw std::invalid_argument("DescribedPlant: expected " +
                                std::to_string(model_->d_.parameters.size()) +
                                " parameter values, got " + std::to_string(parameters_.size()));
  }
}

DescribedPlant DescribedPlant::True(std::shared_ptr<const DescribedModel> model) {
  std::vector<double> p = model->TrueParameters();
  return DescribedPlant(std::move(model), std::move(p), true);
}

DescribedPlant DescribedPlant::Nominal(std::shared_ptr<const DescribedModel> model) {
  std::vector<double> p = model->NominalParameters();
  return DescribedPlant(std::move(model), std::move(p), false);
}

namespace {

template <class Get>
std::vector<std::string> Each(const std::vector<DescribedVariable>& vars, Get get) {
  std::vector<std::string> out;
  for (const auto& v : vars) out.push_back(get(v));
  return out;
}
const auto kName = [](const DescribedVariable& v) { return v.name; };
const auto kUnit = [](const DescribedVariable& v) { return v.unit; };

}  // namespace

std::vector<std::string> DescribedPlant::coordinate_names() const {
  return Each(model_->d_.coordinates, kName);
}
std::vector<std::string> DescribedPlant::velocity_names() const {
  return Each(model_->d_.velocities, kName);
}
std::vector<std::string> DescribedPlant::input_names() const {
  return Each(model_->d_.inputs, kName);
}
std::vector<std::string> DescribedPlant::coordinate_units() const {
  return Each(model_->d_.coordinates, kUnit);
}
std::vector<std::string> DescribedPlant::velocity_units() const {
  return Each(model_->d_.velocities, kUnit);
}
std::vector<std::string> DescribedPlant::input_units() const {
  return Each(model_->d_.inputs, kUnit);
}

template <class T>
std::span<T> DescribedPlant::Workspace(const Vec& q) const {
  const auto size = static_cast<std::size_t>(model_->tape_->workspace_size());
  ThreadWorkspaceState<T>& state = ThreadWorkspace<T>(size, identity_);
  const std::span<T> w(state.values.data(), size);
  const int n = model_->n_;
  for (int i = 0; i < n; ++i) {
    if constexpr (!std::is_same_v<T, double>) {
      w[static_cast<std::size_t>(i)] = T(q(i), T::DerType::RowsAtCompileTime, i);
    } else {
      w[static_cast<std::size_t>(i)] = q(i);
    }
  }
  HoldParameters(identity_, parameters_, w.subspan(static_cast<std::size_t>(2 * n)), &state);
  return w;
}

template <class T>
std::span<T> DescribedPlant::Workspace(const Vec& q, const Vec& qdot) const {
  const std::span<T> w = Workspace<T>(q);
  const int n = model_->n_;
  for (int i = 0; i < n; ++i) w[static_cast<std::size_t>(n + i)] = T(qdot(i));
  return w;
}

/// DescribedTerms with N = n and R = r fixed at compile time.
template <int N, int R>
struct DescribedTermsN {
  using MatN = Eigen::Matrix<double, N, N>;
  using MatNR = MatT<N, R>;
  MatN M, Mdot, C;
  Eigen::Matrix<double, N, 1> G, F;
  MatNR B, S, Sdot;

  DescribedTerms General() const { return {M, Mdot, C, G, F, B, S, Sdot}; }
};

template <int N, int R>
DescribedTermsN<N, R> DescribedPlant::TermsAt(const Vec& q, const Vec& qdot, bool with_bf) const {
  using Terms = DescribedTermsN<N, R>;
  const DescribedModel& md = *model_;
  const Tape& tape = *md.tape_;
  const Eigen::Matrix<double, N, 1> v = qdot;
  Terms t;
  std::span<AdN<N>> w = Workspace<AdN<N>>(q, qdot);
  tape.Evaluate<AdN<N>>(md.group_ad_, w);
  const std::span<const AdN<N>> cw = w;
  // C = 1/2 (M' + W - W^T) with W_ij = sum_k dM_ik/dq_j q'_k: the Christoffel symbols.
  // An entry of M that depends on no coordinate has zero partials: its terms of M' and W are
  // zeros, which change no sum (W starts at +0), so only the varying entries are summed.
  typename Terms::MatN W = Terms::MatN::Zero();
  ReadValues(cw, md.slot_M_, &t.M);
  t.Mdot.setZero();
  for (const int e : md.varying_M_) {
    const int i = e / N, k = e % N;
    const AdN<N>& m_ik = cw[static_cast<std::size_t>(md.slot_M_[static_cast<std::size_t>(e)])];
    t.Mdot(i, k) = m_ik.derivatives().dot(v);
    W.row(i) += v(k) * m_ik.derivatives().transpose();
  }
  t.C = 0.5 * (t.Mdot + W - W.transpose());
  ReadValues(cw, md.slot_S_, &t.S);
  Directional<N>(cw, md.slot_S_, v, &t.Sdot);
  t.G = w[static_cast<std::size_t>(md.slot_V_)].derivatives();
  t.F.setZero();
  t.B.setZero();
  if (with_bf) {
    // The AutoDiff pass's values (the inputs and every slot it wrote) seed the double pass.
    const auto size = static_cast<std::size_t>(tape.workspace_size());
    ThreadWorkspaceState<double>& state = ThreadWorkspace<double>(size, identity_);
    const std::span<double> wd(state.values.data(), size);
    for (std::size_t i = 0; i < static_cast<std::size_t>(2 * N); ++i) wd[i] = cw[i].value();
    HoldParameters(identity_, parameters_, wd.subspan(static_cast<std::size_t>(2 * N)), &state);
    for (int slot : tape.written(md.group_ad_)) {
      wd[static_cast<std::size_t>(slot)] = cw[static_cast<std::size_t>(slot)].value();
    }
    tape.Evaluate<double>(friction_ ? md.group_bf_ : md.group_b_, wd);
    const std::span<const double> cwd = wd;
    ReadValues(cwd, md.slot_B_, &t.B);
    if (friction_) ReadValues(cwd, md.slot_F_, &t.F);
  }
  return t;
}

DescribedTerms DescribedPlant::TermsAt(const Vec& q, const Vec& qdot, bool with_bf) const {
  return WithSizes(n(), r(),
                   [&]<int N, int R>() { return TermsAt<N, R>(q, qdot, with_bf).General(); });
}

DescribedTerms DescribedPlant::Terms(const Vec& q, const Vec& qdot) const {
  return TermsAt(q, qdot, true);
}

Mat DescribedPlant::M(const Vec& q) const { return TermsAt(q, Vec::Zero(n()), false).M; }
Mat DescribedPlant::Mdot(const Vec& q, const Vec& qdot) const {
  return TermsAt(q, qdot, false).Mdot;
}
Mat DescribedPlant::C(const Vec& q, const Vec& qdot) const { return TermsAt(q, qdot, false).C; }
Vec DescribedPlant::G(const Vec& q) const { return TermsAt(q, Vec::Zero(n()), false).G; }
Vec DescribedPlant::F(const Vec& q, const Vec& qdot) const { return TermsAt(q, qdot, true).F; }
Mat DescribedPlant::Sdot(const Vec& q, const Vec& qdot) const {
  return TermsAt(q, qdot, false).Sdot;
}

Mat DescribedPlant::B(const Vec& q) const {
  std::span<double> w = Workspace<double>(q);
  model_->tape_->Evaluate<double>(model_->group_sb_, w);
  return Values(std::span<const double>(w), model_->slot_B_, n(), r());
}

Mat DescribedPlant::S(const Vec& q) const {
  std::span<double> w = Workspace<double>(q);
  model_->tape_->Evaluate<double>(model_->group_s_, w);
  return WithSizes(n(), r(), [&]<int N, int R>() {
    MatT<N, R> s;
    ReadValues(std::span<const double>(w), model_->slot_S_, &s);
    return Mat(s);
  });
}

Mat DescribedPlant::A(const Vec& q) const {
  std::span<double> w = Workspace<double>(q);
  model_->tape_->Evaluate<double>(model_->group_a_, w);
  return Values(std::span<const double>(w), model_->slot_A_, m(), n());
}

Mat DescribedPlant::Adot(const Vec& q, const Vec& qdot) const {
  return WithDof(n(), [&]<int N>() {
    std::span<AdN<N>> w = Workspace<AdN<N>>(q, qdot);
    model_->tape_->Evaluate<AdN<N>>(model_->group_a_, w);
    Mat out(m(), n());
    Directional<N>(std::span<const AdN<N>>(w), model_->slot_A_, Eigen::Matrix<double, N, 1>(qdot),
                   &out);
    return out;
  });
}

Mat DescribedPlant::ReducedInputMatrix(const Vec& q) const {
  std::span<double> w = Workspace<double>(q);
  model_->tape_->Evaluate<double>(model_->group_sb_, w);
  const std::span<const double> cw = w;
  return Values(cw, model_->slot_S_, n(), r()).transpose() * Values(cw, model_->slot_B_, n(), r());
}

Vec DescribedPlant::InternalVelocity(const Mat& S, const Vec& qdot) const {
  return WithSizes(n(), r(), [&]<int N, int R>() {
    // S is column-major with n rows: column j starts at S.data() + j n.
    const double* s = S.data();
    // R <= 2 solves by Cramer's rule in fixed sizes as in run-time sizes; larger R by the LU of
    // the generic form (a fixed-size LU may order its sums differently).
    using Small = std::conditional_t<(R <= 2), MatT<R, R>, Mat>;
    Small StS(R, R);
    VecT<Small::RowsAtCompileTime> Stqdot(R);
    for (int i = 0; i < R; ++i) {
      // S^T S is symmetric bit for bit: the same products summed in the same order.
      for (int j = 0; j < i; ++j) StS(i, j) = StS(j, i);
      for (int j = i; j < R; ++j) StS(i, j) = PacketOrderDot<N>(s + i * N, s + j * N);
      Stqdot(i) = PacketOrderDot<N>(s + i * N, qdot.data());
    }
    return Vec(SolveSmall(StS, Stqdot));
  });
}

template <int N, int R>
ReducedDynamics DescribedPlant::ReduceAt(const Vec& q, const Vec& qdot) const {
  const DescribedTermsN<N, R> t = TermsAt<N, R>(q, qdot, true);
  ReducedDynamics red;
  const MatT<R, N> St = t.S.transpose();
  red.S = t.S;
  red.Mbar = St * t.M * t.S;
  red.Cbar = St * (t.M * t.Sdot + t.C * t.S);
  red.Gbar = St * t.G;
  red.Fbar = St * t.F;
  red.Bbar = St * t.B;
  return red;
}

ReducedDynamics DescribedPlant::Reduce(const Vec& q, const Vec& qdot) const {
  return WithSizes(n(), r(), [&]<int N, int R>() { return ReduceAt<N, R>(q, qdot); });
}

double DescribedPlant::Potential(const Vec& q) const {
  std::span<double> w = Workspace<double>(q);
  model_->tape_->Evaluate<double>(model_->group_v_, w);
  return w[static_cast<std::size_t>(model_->slot_V_)];
}

double DescribedPlant::KineticEnergy(const Vec& q, const Vec& qdot) const {
  if (model_->out_T_ < 0) return 0.5 * qdot.dot(M(q) * qdot);
  std::span<double> w = Workspace<double>(q, qdot);
  model_->tape_->Evaluate<double>(model_->group_t_, w);
  return w[static_cast<std::size_t>(model_->tape_->output_slot(model_->out_T_))];
}

std::optional<PoseIndices> DescribedPlant::pose() const {
  const PlantDescription& d = model_->d_;
  if (!d.pose) return std::nullopt;
  return PoseIndices{
      VariableIndex(d.coordinates, d.pose->x), VariableIndex(d.coordinates, d.pose->y),
      VariableIndex(d.coordinates, d.pose->heading), VariableIndex(d.velocities, d.pose->speed),
      VariableIndex(d.velocities, d.pose->turn_rate)};
}

std::vector<Joint> DescribedPlant::joints() const {
  const PlantDescription& d = model_->d_;
  std::vector<Joint> out;
  for (const auto& j : d.joints) {
    out.push_back(
        {VariableIndex(d.velocities, j.velocity), VariableIndex(d.coordinates, j.coordinate)});
  }
  return out;
}

std::vector<std::string> DescribedPlant::point_names() const {
  std::vector<std::string> out;
  for (const auto& p : model_->d_.points) out.push_back(p.name);
  return out;
}

void DescribedPlant::PointPositions(const Vec& q, std::span<double> xy) const {
  std::span<double> w = Workspace<double>(q);
  model_->tape_->Evaluate<double>(model_->group_points_, w);
  for (std::size_t i = 0; i < model_->out_points_.size() && i < xy.size(); ++i) {
    xy[i] = w[static_cast<std::size_t>(model_->tape_->output_slot(model_->out_points_[i]))];
  }
}

std::vector<PlantDomain> DescribedPlant::domains() const {
  std::vector<PlantDomain> out;
  for (const auto& d : model_->d_.domain) out.push_back({d.name, d.min, d.max});
  return out;
}

void DescribedPlant::DomainValues(const Vec& q, const Vec& qdot, std::span<double> values) const {
  std::span<double> w = Workspace<double>(q, qdot);
  model_->tape_->Evaluate<double>(model_->group_domain_, w);
  for (std::size_t i = 0; i < model_->out_domain_.size() && i < values.size(); ++i) {
    values[i] = w[static_cast<std::size_t>(model_->tape_->output_slot(model_->out_domain_[i]))];
  }
}

}  // namespace nonholo

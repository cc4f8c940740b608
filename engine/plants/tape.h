#pragma once
/// @file tape.h
/// One tape for a set of expressions (SPEC 9.2): the nodes of an ExpressionGraph that the chosen
/// outputs reach, each once, as a flat list of instructions over slots, evaluated on a double or
/// on a forward-mode AutoDiff scalar with a fixed number of partials.
///
/// API in short:
///   Tape tape(graph, outputs);                       // outputs: NodeIds; at most 50,000 ops
///   const int group = tape.AddGroup({0, 2});         // only what outputs 0 and 2 need
///   std::vector<double> ws(tape.workspace_size());   // once, per thread
///   tape.Evaluate<double>(group, inputs, ws);        // inputs: one per graph variable
///   double y0 = ws[tape.output_slot(0)];
///   using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 4, 1>>;
///   std::vector<Ad> ad_ws(tape.workspace_size());    // inputs seeded Ad(x_i, 4, i)
///   tape.Evaluate<Ad>(Tape::kAll, ad_inputs, ad_ws); // values and 4 partials of every output
///
/// Slots: [0, input_count()) are the inputs (the graph's variables in declaration order), then
/// one slot per instruction result. Evaluation writes only into the caller's workspace: it
/// allocates nothing and several threads may evaluate one tape, each with its own workspace.
/// Instructions with a constant operand carry it inline (x + k, k - x, k * x, x / k, k / x,
/// x^k, x^2); sin and cos of one argument are one instruction (one sincos).

#include <array>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <stdexcept>
#include <vector>

#include "engine/plants/expression.h"
#include "engine/plants/expression_math.h"

namespace nonholo {

/// What evaluating a group costs, by kind of instruction: libm calls (sin, cos, sincos, tan, the
/// inverse and hyperbolic functions, exp, log, pow, atan2) and the rest (arithmetic, sqrt, abs,
/// min, max, select, constant loads). Cost per evaluation is about arithmetic + 10..20 x
/// transcendental additions, times (1 + partials) for AutoDiff.
struct TapeCost {
  int arithmetic = 0;
  int transcendental = 0;
  int total() const { return arithmetic + transcendental; }
};

/// A compiled set of outputs (see the file comment). It keeps no reference to the graph. Groups
/// are added before the tape is shared; then it is immutable and Evaluate is thread-safe.
class Tape {
 public:
  /// The group of every output (always present).
  static constexpr int kAll = 0;

  /// Compiles `outputs` (nodes of `graph`) into one tape: only the nodes they reach, each once.
  /// Inputs are the graph's variables at this time. Throws ExpressionError when the tape would
  /// have more than kMaxTapeOperations instructions, std::invalid_argument for an unknown node.
  Tape(const ExpressionGraph& graph, std::span<const NodeId> outputs);
  Tape(const ExpressionGraph& graph, std::initializer_list<NodeId> outputs)
      : Tape(graph, std::span<const NodeId>(outputs.begin(), outputs.size())) {}

  /// Adds the group of `outputs` (indices into the constructor's outputs): the instructions
  /// they need, minus those of the groups `evaluated_before` (which the caller evaluates first
  /// into the same workspace, with the same inputs and scalar type). Returns its id for
  /// Evaluate.
  int AddGroup(std::span<const int> outputs, std::span<const int> evaluated_before = {});
  int AddGroup(std::initializer_list<int> outputs,
               std::initializer_list<int> evaluated_before = {}) {
    return AddGroup(std::span<const int>(outputs.begin(), outputs.size()),
                    std::span<const int>(evaluated_before.begin(), evaluated_before.size()));
  }

  /// Number of inputs (the graph's variables).
  int input_count() const { return input_count_; }
  /// Number of outputs.
  int output_count() const { return static_cast<int>(output_slots_.size()); }
  /// Number of instructions of the whole tape.
  int size() const { return static_cast<int>(groups_[kAll].code.size()); }
  /// Number of instructions evaluated for `group`.
  int size(int group) const { return static_cast<int>(Group(group).code.size()); }
  /// Scalars a workspace must hold.
  int workspace_size() const { return slot_count_; }
  /// Slot of output `output` in the workspace after evaluation.
  int output_slot(int output) const { return output_slots_.at(static_cast<std::size_t>(output)); }
  /// Whether output `output` depends on input `input`, structurally: the input is reached (no
  /// identity such as sin^2 + cos^2 = 1 is applied, so a reached input may not change the value).
  bool DependsOn(int output, int input) const;
  /// The inputs output `output` depends on, ascending.
  std::vector<int> Dependencies(int output) const;
  /// What one evaluation of `group` costs.
  TapeCost cost(int group = kAll) const { return Group(group).cost; }
  /// The slots an evaluation of `group` writes (its instructions' results), in instruction order.
  const std::vector<int>& written(int group) const { return Group(group).written; }

  /// Evaluates `group` with the inputs already in workspace[0, input_count()). workspace holds
  /// workspace_size() scalars; afterwards workspace[output_slot(i)] is output i of the group.
  /// T is double or Eigen::AutoDiffScalar<Eigen::Matrix<double, K, 1>> with a fixed K.
  template <class T>
  void Evaluate(int group, std::span<T> workspace) const;
  /// Copies `inputs` (input_count() scalars) into the workspace, then Evaluate(group, workspace).
  template <class T>
  void Evaluate(int group, std::span<const T> inputs, std::span<T> workspace) const;

 private:
  struct GroupCode {
    std::vector<TapeInstruction> code;
    TapeCost cost;
    std::vector<int> written;  ///< result slots of `code`
  };
  /// Counts the cost of `group.code` and lists the slots it writes.
  static void Summarize(GroupCode* group);
  const GroupCode& Group(int group) const { return groups_.at(static_cast<std::size_t>(group)); }
  void CheckWorkspace(std::size_t size) const {
    if (size < static_cast<std::size_t>(slot_count_)) ThrowWorkspaceTooSmall();
  }
  [[noreturn]] static void ThrowWorkspaceTooSmall();
  static void Count(const TapeInstruction& in, TapeCost* cost);

  int input_count_ = 0;
  int slot_count_ = 0;
  std::vector<int> output_slots_;
  std::vector<std::vector<int>> dependencies_;  ///< per output, ascending
  std::vector<int> producer_;                   ///< per slot: its instruction, or -1 (inputs)
  std::vector<std::array<int, 3>> operands_;    ///< per instruction: operand slots, -1 unused
  std::vector<GroupCode> groups_;               ///< [kAll] holds every instruction
};

template <class T>
void Tape::Evaluate(int group, std::span<T> workspace) const {
  CheckWorkspace(workspace.size());
  T* w = workspace.data();
  for (const TapeInstruction& in : Group(group).code) expression_math::Execute(in, w);
}

template <class T>
void Tape::Evaluate(int group, std::span<const T> inputs, std::span<T> workspace) const {
  if (inputs.size() != static_cast<std::size_t>(input_count_)) {
    throw std::invalid_argument("Tape::Evaluate: expected one input per variable");
  }
  CheckWorkspace(workspace.size());
  for (std::size_t i = 0; i < inputs.size(); ++i) workspace[i] = inputs[i];
  Evaluate(group, workspace);
}

}  // namespace nonholo

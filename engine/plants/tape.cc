#include "engine/plants/tape.h"

#include <algorithm>
#include <optional>
#include <string>

namespace nonholo {
namespace {

using expression_math::Code;

bool IsTranscendental(std::uint8_t code) {
  switch (code) {
    case Code(Op::kPow):
    case Code(Op::kSin):
    case Code(Op::kCos):
    case Code(Op::kTan):
    case Code(Op::kAsin):
    case Code(Op::kAcos):
    case Code(Op::kAtan):
    case Code(Op::kAtan2):
    case Code(Op::kSinh):
    case Code(Op::kCosh):
    case Code(Op::kTanh):
    case Code(Op::kExp):
    case Code(Op::kLog):
    case Code(TapeCode::kPowK):
    case Code(TapeCode::kSinCos):
      return true;
    default:
      return false;
  }
}

/// An instruction with its constant operand inline: code(operand, k).
struct InlineConstant {
  std::uint8_t code;
  NodeId operand;
  double k;
};

/// The form of node `n` with an inline constant, when it has one: one operand of + - * / is a
/// constant (x - k is x + (-k), exactly), or the exponent of ^ is (x^2 is x * x).
std::optional<InlineConstant> WithInlineConstant(const ExpressionGraph& graph,
                                                 const ExpressionNode& n) {
  if (Arity(n.op) != 2) return std::nullopt;
  const NodeId a = n.args[0], b = n.args[1];
  const std::optional<double> ka = graph.ConstantValue(a), kb = graph.ConstantValue(b);
  if (!ka && !kb) return std::nullopt;
  switch (n.op) {
    case Op::kAdd:
      return ka ? InlineConstant{Code(TapeCode::kAddK), b, *ka}
                : InlineConstant{Code(TapeCode::kAddK), a, *kb};
    case Op::kSub:
      return ka ? InlineConstant{Code(TapeCode::kSubK), b, *ka}
                : InlineConstant{Code(TapeCode::kAddK), a, -*kb};
    case Op::kMul:
      return ka ? InlineConstant{Code(TapeCode::kMulK), b, *ka}
                : InlineConstant{Code(TapeCode::kMulK), a, *kb};
    case Op::kDiv:
      return kb ? InlineConstant{Code(TapeCode::kDivK), a, *kb}
                : InlineConstant{Code(TapeCode::kKDiv), b, *ka};
    case Op::kPow:
      if (!kb) return std::nullopt;
      return InlineConstant{Code(*kb == 2.0 ? TapeCode::kSquare : TapeCode::kPowK), a, *kb};
    default:
      return std::nullopt;
  }
}

}  // namespace

Tape::Tape(const ExpressionGraph& graph, std::span<const NodeId> outputs)
    : input_count_(graph.variable_count()), slot_count_(graph.variable_count()) {
  NodeId last = kNoNode;
  for (NodeId o : outputs) {
    if (o < 0 || o >= graph.size()) throw std::invalid_argument("Tape: unknown output node");
    last = std::max(last, o);
  }
  const auto count = static_cast<std::size_t>(last + 1);
  const auto at = [](auto& v, NodeId id) -> auto& { return v[static_cast<std::size_t>(id)]; };

  // The nodes the outputs reach (operands have smaller ids: one descending sweep).
  std::vector<char> reached(count, 0);
  for (NodeId o : outputs) at(reached, o) = 1;
  std::vector<NodeId> sin_of(count, kNoNode), cos_of(count, kNoNode);  // by argument
  for (NodeId id = last; id >= 0; --id) {
    if (!at(reached, id)) continue;
    const ExpressionNode& n = graph.node(id);
    for (int i = 0; i < Arity(n.op); ++i) at(reached, n.args[static_cast<std::size_t>(i)]) = 1;
    if (n.op == Op::kSin) at(sin_of, n.args[0]) = id;
    if (n.op == Op::kCos) at(cos_of, n.args[0]) = id;
  }

  std::vector<TapeInstruction> code;
  std::vector<std::array<int, 3>> operands;  // per instruction: operand slots, -1 unused
  std::vector<int> slot(count, -1);
  const auto emit = [&](std::uint8_t c, std::array<int, 3> ops, double k, int extra_out = -1) {
    if (code.size() >= static_cast<std::size_t>(kMaxTapeOperations)) {
      throw ExpressionError("compiled expressions exceed " + std::to_string(kMaxTapeOperations) +
                            " operations");
    }
    const int dst = slot_count_++;
    TapeInstruction in{c, dst, std::max(ops[0], 0), std::max(ops[1], 0), std::max(ops[2], 0), k};
    if (extra_out >= 0) in.c = extra_out;
    code.push_back(in);
    operands.push_back(ops);
    producer_.resize(static_cast<std::size_t>(slot_count_), -1);
    producer_.back() = static_cast<int>(code.size()) - 1;
    return dst;
  };
  // The slot of an operand; a constant operand is loaded the first time it is used as one.
  const auto slot_of = [&](NodeId id) {
    int& s = at(slot, id);
    if (s < 0) s = emit(Code(Op::kConstant), {-1, -1, -1}, graph.node(id).value);
    return s;
  };
  producer_.assign(static_cast<std::size_t>(slot_count_), -1);

  for (NodeId id = 0; id <= last; ++id) {
    if (!at(reached, id) || at(slot, id) >= 0) continue;
    const ExpressionNode& n = graph.node(id);
    const NodeId a = n.args[0];
    int& s = at(slot, id);
    if (const std::optional<InlineConstant> form = WithInlineConstant(graph, n)) {
      s = emit(form->code, {slot_of(form->operand), -1, -1}, form->k);
      continue;
    }
    switch (n.op) {
      case Op::kConstant:
        continue;  // loaded where used as an operand or output
      case Op::kVariable:
        s = n.variable;
        continue;
      case Op::kSin:
      case Op::kCos: {
        const NodeId sin = at(sin_of, a), cos = at(cos_of, a);
        if (sin != kNoNode && cos != kNoNode) {
          const int arg = slot_of(a), cos_slot = slot_count_++;
          at(slot, sin) = emit(Code(TapeCode::kSinCos), {arg, -1, -1}, 0.0, cos_slot);
          at(slot, cos) = cos_slot;
          producer_[static_cast<std::size_t>(cos_slot)] = static_cast<int>(code.size()) - 1;
          continue;
        }
        break;
      }
      default:
        break;
    }
    std::array<int, 3> ops = {-1, -1, -1};
    for (int i = 0; i < Arity(n.op); ++i) {
      ops[static_cast<std::size_t>(i)] = slot_of(n.args[static_cast<std::size_t>(i)]);
    }
    s = emit(Code(n.op), ops, 0.0);
  }
  for (NodeId o : outputs)
    output_slots_.push_back(graph.node(o).op == Op::kConstant ? slot_of(o) : at(slot, o));

  // Dependencies: the inputs each slot reaches, as bit sets, in instruction order.
  const std::size_t words = (static_cast<std::size_t>(input_count_) + 63) / 64;
  std::vector<std::uint64_t> bits(static_cast<std::size_t>(slot_count_) * words, 0);
  for (int i = 0; i < input_count_; ++i) {
    bits[static_cast<std::size_t>(i) * words + static_cast<std::size_t>(i / 64)] |= std::uint64_t{1}
                                                                                    << (i % 64);
  }
  for (std::size_t i = 0; i < code.size(); ++i) {
    const auto merge = [&](int to) {
      for (int from : operands[i]) {
        if (from < 0) continue;
        for (std::size_t w = 0; w < words; ++w) {
          bits[static_cast<std::size_t>(to) * words + w] |=
              bits[static_cast<std::size_t>(from) * words + w];
        }
      }
    };
    merge(code[i].dst);
    if (code[i].code == Code(TapeCode::kSinCos)) merge(code[i].c);
  }
  for (int s : output_slots_) {
    std::vector<int>& deps = dependencies_.emplace_back();
    for (int i = 0; i < input_count_; ++i) {
      if (bits[static_cast<std::size_t>(s) * words + static_cast<std::size_t>(i / 64)] >> (i % 64) &
          1) {
        deps.push_back(i);
      }
    }
  }

  operands_ = std::move(operands);
  GroupCode& all = groups_.emplace_back();  // kAll
  all.code = std::move(code);
  Summarize(&all);
}

void Tape::Count(const TapeInstruction& in, TapeCost* cost) {
  ++(IsTranscendental(in.code) ? cost->transcendental : cost->arithmetic);
}

void Tape::Summarize(GroupCode* group) {
  for (const TapeInstruction& in : group->code) {
    Count(in, &group->cost);
    group->written.push_back(in.dst);
    if (in.code == Code(TapeCode::kSinCos)) group->written.push_back(in.c);
  }
}

int Tape::AddGroup(std::span<const int> outputs, std::span<const int> evaluated_before) {
  const std::vector<TapeInstruction>& all = Group(kAll).code;
  std::vector<char> needed(all.size(), 0), done(all.size(), 0);
  for (int g : evaluated_before) {
    for (const TapeInstruction& in : Group(g).code) {
      done[static_cast<std::size_t>(producer_[static_cast<std::size_t>(in.dst)])] = 1;
    }
  }
  const auto need = [&](int slot) {
    const int p = producer_[static_cast<std::size_t>(slot)];
    if (p >= 0 && !done[static_cast<std::size_t>(p)]) needed[static_cast<std::size_t>(p)] = 1;
  };
  for (int o : outputs) need(output_slot(o));
  GroupCode group;
  for (std::size_t i = all.size(); i-- > 0;) {
    if (!needed[i]) continue;
    for (int s : operands_[i]) {
      if (s >= 0) need(s);
    }
  }
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (needed[i]) group.code.push_back(all[i]);
  }
  Summarize(&group);
  groups_.push_back(std::move(group));
  return static_cast<int>(groups_.size()) - 1;
}

bool Tape::DependsOn(int output, int input) const {
  const std::vector<int>& d = dependencies_.at(static_cast<std::size_t>(output));
  return std::binary_search(d.begin(), d.end(), input);
}

std::vector<int> Tape::Dependencies(int output) const {
  return dependencies_.at(static_cast<std::size_t>(output));
}

void Tape::ThrowWorkspaceTooSmall() {
  throw std::invalid_argument(
      "Tape::Evaluate: the workspace holds fewer than workspace_size() scalars");
}

}  // namespace nonholo

#pragma once
/// @file expression.h
/// Expressions of plants described as data (SPEC 9.1, 9.2): a parser, a graph of shared
/// subexpressions, constant folding and symbolic differentiation.
///
/// API in short:
///   ExpressionGraph g;
///   const int x = g.DeclareVariable("x");          // variables are declared by the caller
///   const NodeId f = g.Parse("0.5*m*x^2 + sin(x)"); // throws ExpressionError (message, column)
///   const NodeId df = g.Derivative(f, x);           // d f / d x, folded
///   Tape tape(g, {f, df});                          // engine/plants/tape.h: one flat tape
///
/// Why a parser over doubles and not a computer-algebra system (GiNaC, SymEngine): the engine
/// needs values and derivatives, never exact arithmetic, and exact arithmetic is unbounded by
/// nature (`2^(10^9)` as an exact integer stalls a server and exhausts its memory); over doubles
/// every operation costs O(1) and the size of everything is bounded by the input: an expression
/// has at most kMaxExpressionLength characters and nesting depth kMaxExpressionDepth, a graph at
/// most kMaxGraphNodes nodes, a compiled tape at most kMaxTapeOperations instructions. (GiNaC is
/// also GPL, which the project does not take on.)
///
/// Grammar (whitespace between tokens is ignored):
///   expression := term (('+' | '-') term)*                      left associative
///   term       := unary (('*' | '/') unary)*                     left associative
///   unary      := ('-' | '+') unary | power
///   power      := primary ('^' unary)?                           right associative, so that
///                 `-x^2^3` is -(x^(2^3)) and `2^-1` is 2^(-1)
///   primary    := number | name | function '(' arguments ')' | '(' expression ')'
///   number     := digits ['.' digits] [('e' | 'E') ['+' | '-'] digits], or '.' digits ...
///   name       := a declared variable or `pi`
///   function   := sin cos tan asin acos atan sinh cosh tanh exp log sqrt abs (one argument),
///                 atan2(y, x) min(a, b) max(a, b) (two arguments)
/// Nesting depth counts parentheses, function calls and unary signs; a `^` chain is parsed
/// iteratively. Nothing else is accepted: no assignment, no user functions, no unknown names.

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace nonholo {

/// Longest accepted expression, in characters (bytes).
inline constexpr int kMaxExpressionLength = 2000;
/// Deepest accepted nesting of parentheses, function calls and unary signs.
inline constexpr int kMaxExpressionDepth = 64;
/// Most nodes a graph may hold (parsed expressions and their derivatives together).
inline constexpr int kMaxGraphNodes = 1'000'000;
/// Most instructions of a compiled tape (engine/plants/tape.h).
inline constexpr int kMaxTapeOperations = 50'000;

/// A malformed expression or a broken bound. what() is the whole message, with "at column N"
/// where the error has a position (column() = N, 1-based, in bytes of the expression); column()
/// is 0 for an error of the whole expression (its length, the graph's or tape's size). The caller
/// prefixes the JSON pointer of the field.
class ExpressionError : public std::invalid_argument {
 public:
  /// what() = `message`, then " at column N" when `column` = N > 0, then `detail` (e.g. "; known:
  /// x, y, pi").
  explicit ExpressionError(const std::string& message, int column = 0,
                           const std::string& detail = "");
  /// 1-based column of the offending character, 0 when the error has no position.
  int column() const noexcept { return column_; }

 private:
  int column_;
};

/// The operations of a graph node. kSelect is internal (the parser never produces it): the
/// derivatives of abs, min and max are selections, select(c, x, y) = x if c >= 0, else y.
enum class Op : std::uint8_t {
  kConstant,  ///< a double
  kVariable,  ///< a declared variable
  kNeg,       ///< -a
  kAdd,       ///< a + b
  kSub,       ///< a - b
  kMul,       ///< a * b
  kDiv,       ///< a / b
  kPow,       ///< a ^ b
  kSin,
  kCos,
  kTan,
  kAsin,
  kAcos,
  kAtan,
  kAtan2,  ///< atan2(a, b): the angle of the point (b, a), in (-pi, pi]
  kSinh,
  kCosh,
  kTanh,
  kExp,
  kLog,  ///< natural logarithm
  kSqrt,
  kAbs,     ///< |a|; derivative sign(a), +1 at 0
  kMin,     ///< a if a <= b, else b (the derivative follows the chosen operand)
  kMax,     ///< a if a >= b, else b
  kSelect,  ///< b if a >= 0, else c
};

/// Number of operands of `op` (0 for constants and variables, 3 for kSelect).
int Arity(Op op);
/// The operator or function name of `op` ("+", "sin", "select").
const char* OpName(Op op);

/// Index of a node in its ExpressionGraph.
using NodeId = std::int32_t;
/// No node (an unused operand).
inline constexpr NodeId kNoNode = -1;

/// One node: an operation and its operands. Operands always have smaller ids than the node, so
/// ascending ids are a topological order.
struct ExpressionNode {
  Op op = Op::kConstant;
  double value = 0.0;                                        ///< kConstant: the value
  std::int32_t variable = -1;                                ///< kVariable: its index
  std::array<NodeId, 3> args = {kNoNode, kNoNode, kNoNode};  ///< the Arity(op) operands
};

/// A graph of expressions over declared variables with shared subexpressions: structurally
/// identical nodes are one node (hash-consing; + and * are commutative, their operands ordered),
/// so that `sin(x)*sin(x)` holds one sin. Every node is built folded: operations on constants
/// are evaluated, and the identities x+0 = x, x-0 = x, 0-x = -x, x-x = 0, x*1 = x, x*0 = 0,
/// x*(-1) = -x, 0/x = 0, x/1 = x, x^1 = x, x^0 = 1, --x = x, -(a-b) = b-a, a+(-b) = a-b,
/// a-(-b) = a+b, (-a)*b = -(a*b) hold, and constant factors and terms are gathered
/// (2*(3*x) = 6*x, 2+(3+x) = 5+x). x*0 = 0 and x-x = 0 assume x finite, as the plant's checks
/// require of every term. Not thread-safe to build; a built graph is read-only.
class ExpressionGraph {
 public:
  ExpressionGraph();

  /// Declares a variable `name` (an identifier [A-Za-z_][A-Za-z0-9_]*, not `pi`, not a function
  /// name, not declared before) and returns its index (0, 1, ... in declaration order). Throws
  /// ExpressionError otherwise.
  int DeclareVariable(std::string_view name);
  /// Number of declared variables.
  int variable_count() const { return static_cast<int>(variable_names_.size()); }
  /// Name of variable `index`.
  const std::string& variable_name(int index) const;
  /// Index of the variable `name`, if declared.
  std::optional<int> FindVariable(std::string_view name) const;
  /// The node of variable `index`.
  NodeId Variable(int index) const;

  /// Parses `text` (grammar in the file comment) into nodes of this graph and returns its root.
  /// Throws ExpressionError with the column of the offending character: unknown names and
  /// functions (listing the known ones), wrong arity, unbalanced parentheses, unexpected
  /// characters, numbers out of the range of a double, and the bounds of length and depth.
  NodeId Parse(std::string_view text);

  /// The constant node of `value`.
  NodeId Constant(double value);
  /// The folded, shared node op(a, b, c) with Arity(op) operands (the others kNoNode). Throws
  /// std::invalid_argument for a wrong arity or an unknown operand, ExpressionError when the
  /// graph would exceed kMaxGraphNodes.
  NodeId Apply(Op op, NodeId a, NodeId b = kNoNode, NodeId c = kNoNode);

  /// The folded symbolic derivative d f / d x_variable. Valid wherever f is differentiable;
  /// at the kink of abs, min and max it is the one-sided derivative that the tape's automatic
  /// differentiation also takes (abs: sign with +1 at 0; min, max: the chosen operand's).
  /// d(a^b) = b a^(b-1) da + a^b log(a) db, each term only where da, db are not identically 0.
  /// Derivatives are memoized, so each node of f adds a bounded number of nodes once.
  NodeId Derivative(NodeId f, int variable);

  /// The node `id`.
  const ExpressionNode& node(NodeId id) const { return nodes_[static_cast<std::size_t>(id)]; }
  /// Number of nodes.
  int size() const { return static_cast<int>(nodes_.size()); }
  /// The value of `id` when it is a constant node.
  std::optional<double> ConstantValue(NodeId id) const;

  /// Value of `id` with variable i = values[i] (values has variable_count() entries), computed
  /// node by node (tests and one-off checks; the tape is the fast way).
  double Evaluate(NodeId id, const std::vector<double>& values) const;

 private:
  struct Key {
    Op op;
    std::int32_t variable;
    std::uint64_t value_bits;
    std::array<NodeId, 3> args;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const;
  };

  NodeId Intern(const ExpressionNode& node);
  /// Apply() after the folding of constants: the identities and canonical operand order.
  NodeId Simplify(Op op, NodeId a, NodeId b, NodeId c);
  NodeId DerivativeOfNode(NodeId id, int variable, const std::vector<NodeId>& d);
  bool IsConstant(NodeId id, double value) const;

  std::vector<ExpressionNode> nodes_;
  std::unordered_map<Key, NodeId, KeyHash> index_;
  std::vector<std::string> variable_names_;
  std::vector<NodeId> variable_nodes_;
  std::vector<std::vector<NodeId>> derivative_cache_;  ///< [variable][node]: d node or kNoNode
};

}  // namespace nonholo

#include "engine/plants/expression.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <numbers>
#include <utility>

#include "engine/plants/expression_math.h"

namespace nonholo {
namespace {

struct Function {
  const char* name;
  Op op;
  int arity;
};

constexpr Function kFunctions[] = {
    {"sin", Op::kSin, 1},     {"cos", Op::kCos, 1},   {"tan", Op::kTan, 1},
    {"asin", Op::kAsin, 1},   {"acos", Op::kAcos, 1}, {"atan", Op::kAtan, 1},
    {"atan2", Op::kAtan2, 2}, {"sinh", Op::kSinh, 1}, {"cosh", Op::kCosh, 1},
    {"tanh", Op::kTanh, 1},   {"exp", Op::kExp, 1},   {"log", Op::kLog, 1},
    {"sqrt", Op::kSqrt, 1},   {"abs", Op::kAbs, 1},   {"min", Op::kMin, 2},
    {"max", Op::kMax, 2},
};

const Function* FindFunction(std::string_view name) {
  for (const Function& f : kFunctions) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

bool IsNameStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool IsNameChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }
bool IsDigit(char c) { return c >= '0' && c <= '9'; }

/// How a character is shown in a message: 'c' when printable, else its byte value.
std::string Shown(char c) {
  if (std::isprint(static_cast<unsigned char>(c))) return std::string("'") + c + "'";
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "byte 0x%02X", static_cast<unsigned char>(c));
  return buffer;
}

/// Recursive descent over the grammar of expression.h. Recursion happens only through
/// parentheses, function arguments and unary signs, each of which counts against
/// kMaxExpressionDepth, so the C++ stack stays bounded whatever the input.
class Parser {
 public:
  Parser(ExpressionGraph& graph, std::string_view text) : g_(graph), text_(text) {}

  NodeId Parse() {
    SkipBlanks();
    if (AtEnd()) throw ExpressionError("empty expression");
    const NodeId root = ParseSum();
    SkipBlanks();
    if (!AtEnd()) {
      if (Peek() == ')') throw ExpressionError("unbalanced ')'", Column());
      throw ExpressionError("unexpected " + Shown(Peek()) + " after a complete operand", Column());
    }
    return root;
  }

 private:
  bool AtEnd() const { return pos_ >= text_.size(); }
  char Peek() const { return text_[pos_]; }
  int Column() const { return static_cast<int>(pos_) + 1; }
  void SkipBlanks() {
    while (!AtEnd() && (Peek() == ' ' || Peek() == '\t' || Peek() == '\n' || Peek() == '\r')) {
      ++pos_;
    }
  }
  /// Consumes `c` after blanks if it is next.
  bool Accept(char c) {
    SkipBlanks();
    if (AtEnd() || Peek() != c) return false;
    ++pos_;
    return true;
  }
  /// Enters one level of nesting at the current column.
  void Enter() {
    if (++depth_ > kMaxExpressionDepth) {
      throw ExpressionError("nesting deeper than " + std::to_string(kMaxExpressionDepth), Column());
    }
  }

  NodeId ParseSum() {
    NodeId left = ParseProduct();
    for (;;) {
      if (Accept('+')) {
        left = g_.Apply(Op::kAdd, left, ParseProduct());
      } else if (Accept('-')) {
        left = g_.Apply(Op::kSub, left, ParseProduct());
      } else {
        return left;
      }
    }
  }

  NodeId ParseProduct() {
    NodeId left = ParseUnary();
    for (;;) {
      if (Accept('*')) {
        left = g_.Apply(Op::kMul, left, ParseUnary());
      } else if (Accept('/')) {
        left = g_.Apply(Op::kDiv, left, ParseUnary());
      } else {
        return left;
      }
    }
  }

  /// unary := ('-' | '+') unary | power, where power := primary ('^' unary)?. The signs before
  /// each operand of a `^` chain are counted, the chain is folded from the right, so that only
  /// signs and parentheses recurse.
  NodeId ParseUnary() {
    struct Operand {
      int negations;  ///< signs before the operand ('+' counts for depth, not for the value)
      NodeId primary;
    };
    std::vector<Operand> chain;
    const int depth = depth_;
    for (;;) {
      int negations = 0;
      for (;;) {
        SkipBlanks();
        if (AtEnd() || (Peek() != '-' && Peek() != '+')) break;
        Enter();
        if (Peek() == '-') ++negations;
        ++pos_;
      }
      chain.push_back({negations, ParsePrimary()});
      if (!Accept('^')) break;
    }
    // x0 ^ (s1 x1 ^ (s2 x2 ^ ...)): each operand's signs apply to the power it starts.
    NodeId value = chain.back().primary;
    for (std::size_t i = chain.size() - 1;; --i) {
      if (chain[i].negations % 2 == 1) value = g_.Apply(Op::kNeg, value);
      if (i == 0) break;
      value = g_.Apply(Op::kPow, chain[i - 1].primary, value);
    }
    depth_ = depth;
    return value;
  }

  NodeId ParsePrimary() {
    SkipBlanks();
    if (AtEnd()) {
      throw ExpressionError("unexpected end of expression, expected a number, a name or '('",
                            Column());
    }
    const char c = Peek();
    if (c == '(') {
      Enter();
      ++pos_;
      const NodeId inner = ParseSum();
      Expect(')');
      --depth_;
      return inner;
    }
    if (IsDigit(c) || c == '.') return ParseNumber();
    if (IsNameStart(c)) return ParseName();
    if (c == ')') throw ExpressionError("unexpected ')', expected an operand", Column());
    throw ExpressionError("unexpected " + Shown(c) + ", expected a number, a name or '('",
                          Column());
  }

  void Expect(char c) {
    if (Accept(c)) return;
    SkipBlanks();
    throw ExpressionError(
        std::string("expected '") + c + "'" +
            (AtEnd() ? " before the end of the expression" : ", found " + Shown(Peek())),
        Column());
  }

  NodeId ParseNumber() {
    const std::size_t start = pos_;
    while (!AtEnd() && IsDigit(Peek())) ++pos_;
    if (!AtEnd() && Peek() == '.') {
      ++pos_;
      while (!AtEnd() && IsDigit(Peek())) ++pos_;
    }
    if (pos_ - start == 1 && text_[start] == '.') {
      throw ExpressionError("'.' is not a number, expected digits", static_cast<int>(start) + 1);
    }
    if (!AtEnd() && (Peek() == 'e' || Peek() == 'E')) {
      ++pos_;
      if (!AtEnd() && (Peek() == '+' || Peek() == '-')) ++pos_;
      if (AtEnd() || !IsDigit(Peek())) {
        throw ExpressionError("expected the digits of an exponent", Column());
      }
      while (!AtEnd() && IsDigit(Peek())) ++pos_;
    }
    if (!AtEnd() && IsNameChar(Peek())) {
      throw ExpressionError("unexpected " + Shown(Peek()) + " in a number", Column());
    }
    const std::string_view literal = text_.substr(start, pos_ - start);
    double value = 0.0;
    const auto [end, error] =
        std::from_chars(literal.data(), literal.data() + literal.size(), value);
    if (error != std::errc() || end != literal.data() + literal.size()) {
      throw ExpressionError("number '" + std::string(literal) +
                                "' is out of the range of a double (overflow or underflow)",
                            static_cast<int>(start) + 1);
    }
    return g_.Constant(value);
  }

  NodeId ParseName() {
    const std::size_t start = pos_;
    while (!AtEnd() && IsNameChar(Peek())) ++pos_;
    const std::string_view name = text_.substr(start, pos_ - start);
    const int column = static_cast<int>(start) + 1;
    SkipBlanks();
    const bool call = !AtEnd() && Peek() == '(';
    if (const Function* f = FindFunction(name)) {
      if (!call) {
        throw ExpressionError("function '" + std::string(name) + "' needs its arguments in '('",
                              column);
      }
      return ParseCall(*f, column);
    }
    if (call) {
      std::string known;
      for (const Function& f : kFunctions)
        known += (known.empty() ? "" : ", ") + std::string(f.name);
      throw ExpressionError("unknown function '" + std::string(name) + "'", column,
                            "; known: " + known);
    }
    if (name == "pi") return g_.Constant(std::numbers::pi);
    if (const std::optional<int> v = g_.FindVariable(name)) return g_.Variable(*v);
    std::string known;
    for (int i = 0; i < g_.variable_count(); ++i) known += g_.variable_name(i) + ", ";
    throw ExpressionError("unknown name '" + std::string(name) + "'", column,
                          "; known: " + known + "pi");
  }

  NodeId ParseCall(const Function& f, int column) {
    Enter();
    ++pos_;  // '('
    std::array<NodeId, 2> args = {kNoNode, kNoNode};
    int count = 0;
    if (!Accept(')')) {
      for (;;) {
        const NodeId arg = ParseSum();
        if (count < 2) args[static_cast<std::size_t>(count)] = arg;
        ++count;
        if (Accept(')')) break;
        if (!Accept(',')) {
          SkipBlanks();
          throw ExpressionError(
              std::string("expected ',' or ')' in the arguments of '") + f.name + "'" +
                  (AtEnd() ? " before the end of the expression" : ", found " + Shown(Peek())),
              Column());
        }
      }
    }
    if (count != f.arity) {
      throw ExpressionError(std::string("function '") + f.name + "' takes " +
                                std::to_string(f.arity) + " argument" + (f.arity == 1 ? "" : "s") +
                                ", got " + std::to_string(count),
                            column);
    }
    --depth_;
    return g_.Apply(f.op, args[0], args[1]);
  }

  ExpressionGraph& g_;
  std::string_view text_;
  std::size_t pos_ = 0;
  int depth_ = 0;
};

}  // namespace

ExpressionError::ExpressionError(const std::string& message, int column, const std::string& detail)
    : std::invalid_argument(
          (column > 0 ? message + " at column " + std::to_string(column) : message) + detail),
      column_(column) {}

int Arity(Op op) {
  switch (op) {
    case Op::kConstant:
    case Op::kVariable:
      return 0;
    case Op::kAdd:
    case Op::kSub:
    case Op::kMul:
    case Op::kDiv:
    case Op::kPow:
    case Op::kAtan2:
    case Op::kMin:
    case Op::kMax:
      return 2;
    case Op::kSelect:
      return 3;
    default:
      return 1;
  }
}

const char* OpName(Op op) {
  switch (op) {
    case Op::kConstant:
      return "constant";
    case Op::kVariable:
      return "variable";
    case Op::kNeg:
    case Op::kSub:
      return "-";
    case Op::kAdd:
      return "+";
    case Op::kMul:
      return "*";
    case Op::kDiv:
      return "/";
    case Op::kPow:
      return "^";
    case Op::kSelect:
      return "select";
    default:
      for (const Function& f : kFunctions) {
        if (f.op == op) return f.name;
      }
      return "?";
  }
}

std::size_t ExpressionGraph::KeyHash::operator()(const Key& k) const {
  std::uint64_t h = static_cast<std::uint64_t>(k.op) * 0x9E3779B97F4A7C15ull;
  const auto mix = [&h](std::uint64_t v) { h ^= v + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2); };
  mix(static_cast<std::uint64_t>(k.variable));
  mix(k.value_bits);
  for (NodeId a : k.args) mix(static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)));
  return static_cast<std::size_t>(h);
}

ExpressionGraph::ExpressionGraph() = default;

int ExpressionGraph::DeclareVariable(std::string_view name) {
  const std::string shown(name);
  if (name.empty() || !IsNameStart(name[0]) || !std::all_of(name.begin(), name.end(), IsNameChar)) {
    throw ExpressionError("variable name '" + shown +
                          "' is not an identifier ([A-Za-z_][A-Za-z0-9_]*)");
  }
  if (name == "pi" || FindFunction(name)) {
    throw ExpressionError("variable name '" + shown + "' is reserved (pi and the functions)");
  }
  if (FindVariable(name)) throw ExpressionError("variable '" + shown + "' is declared twice");
  const int index = variable_count();
  ExpressionNode n;
  n.op = Op::kVariable;
  n.variable = index;
  variable_names_.push_back(shown);
  variable_nodes_.push_back(Intern(n));
  derivative_cache_.emplace_back();
  return index;
}

const std::string& ExpressionGraph::variable_name(int index) const {
  return variable_names_.at(static_cast<std::size_t>(index));
}

std::optional<int> ExpressionGraph::FindVariable(std::string_view name) const {
  for (std::size_t i = 0; i < variable_names_.size(); ++i) {
    if (variable_names_[i] == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

NodeId ExpressionGraph::Variable(int index) const {
  return variable_nodes_.at(static_cast<std::size_t>(index));
}

NodeId ExpressionGraph::Parse(std::string_view text) {
  if (text.size() > static_cast<std::size_t>(kMaxExpressionLength)) {
    throw ExpressionError("expression longer than " + std::to_string(kMaxExpressionLength) +
                          " characters");
  }
  return Parser(*this, text).Parse();
}

NodeId ExpressionGraph::Intern(const ExpressionNode& n) {
  const Key key{n.op, n.variable, std::bit_cast<std::uint64_t>(n.value), n.args};
  if (const auto it = index_.find(key); it != index_.end()) return it->second;
  if (size() >= kMaxGraphNodes) {
    throw ExpressionError("expressions larger than " + std::to_string(kMaxGraphNodes) + " nodes");
  }
  const NodeId id = size();
  nodes_.push_back(n);
  index_.emplace(key, id);
  return id;
}

NodeId ExpressionGraph::Constant(double value) {
  ExpressionNode n;
  n.value = value;
  return Intern(n);
}

std::optional<double> ExpressionGraph::ConstantValue(NodeId id) const {
  const ExpressionNode& n = node(id);
  if (n.op != Op::kConstant) return std::nullopt;
  return n.value;
}

bool ExpressionGraph::IsConstant(NodeId id, double value) const {
  const ExpressionNode& n = node(id);
  return n.op == Op::kConstant && n.value == value;
}

NodeId ExpressionGraph::Apply(Op op, NodeId a, NodeId b, NodeId c) {
  const std::array<NodeId, 3> args = {a, b, c};
  const int arity = Arity(op);
  if (arity == 0) throw std::invalid_argument("Apply: constants and variables have no operands");
  bool constant = true;
  for (int i = 0; i < 3; ++i) {
    const NodeId arg = args[static_cast<std::size_t>(i)];
    if ((i < arity) != (arg != kNoNode) || arg >= size() || arg < kNoNode) {
      throw std::invalid_argument(std::string("Apply: wrong operands for '") + OpName(op) + "'");
    }
    if (i < arity) constant = constant && node(arg).op == Op::kConstant;
  }
  if (constant) {
    const auto value = [this](NodeId id) { return id == kNoNode ? 0.0 : node(id).value; };
    return Constant(expression_math::ApplyOp<double>(op, value(a), value(b), value(c)));
  }
  return Simplify(op, a, b, c);
}

NodeId ExpressionGraph::Simplify(Op op, NodeId a, NodeId b, NodeId c) {
  const auto is_const = [this](NodeId id) { return node(id).op == Op::kConstant; };
  const auto is = [this](NodeId id, Op o) { return node(id).op == o; };
  const auto arg = [this](NodeId id, int i) { return node(id).args[static_cast<std::size_t>(i)]; };
  switch (op) {
    case Op::kNeg:
      if (is(a, Op::kNeg)) return arg(a, 0);
      if (is(a, Op::kSub)) return Apply(Op::kSub, arg(a, 1), arg(a, 0));
      if (is(a, Op::kMul) && is_const(arg(a, 0))) {
        return Apply(Op::kMul, Constant(-node(arg(a, 0)).value), arg(a, 1));
      }
      break;
    case Op::kAdd:
      if (is_const(b) || (!is_const(a) && a > b)) std::swap(a, b);  // constant first, else by id
      if (IsConstant(a, 0.0)) return b;
      if (is(b, Op::kNeg)) return Apply(Op::kSub, a, arg(b, 0));
      if (is(a, Op::kNeg)) return Apply(Op::kSub, b, arg(a, 0));
      if (is_const(a) && is(b, Op::kAdd) && is_const(arg(b, 0))) {
        return Apply(Op::kAdd, Constant(node(a).value + node(arg(b, 0)).value), arg(b, 1));
      }
      if (is_const(a) && is(b, Op::kSub) && is_const(arg(b, 0))) {
        return Apply(Op::kSub, Constant(node(a).value + node(arg(b, 0)).value), arg(b, 1));
      }
      break;
    case Op::kSub:
      if (IsConstant(b, 0.0)) return a;
      if (IsConstant(a, 0.0)) return Apply(Op::kNeg, b);
      if (a == b) return Constant(0.0);
      if (is(b, Op::kNeg)) return Apply(Op::kAdd, a, arg(b, 0));
      if (is_const(b)) return Apply(Op::kAdd, Constant(-node(b).value), a);  // exact
      break;
    case Op::kMul:
      if (is_const(b) || (!is_const(a) && a > b)) std::swap(a, b);
      if (IsConstant(a, 1.0)) return b;
      if (IsConstant(a, 0.0)) return a;
      if (IsConstant(a, -1.0)) return Apply(Op::kNeg, b);
      if (is(a, Op::kNeg)) return Apply(Op::kNeg, Apply(Op::kMul, arg(a, 0), b));
      if (is(b, Op::kNeg)) return Apply(Op::kNeg, Apply(Op::kMul, a, arg(b, 0)));
      if (is_const(a) && is(b, Op::kMul) && is_const(arg(b, 0))) {
        return Apply(Op::kMul, Constant(node(a).value * node(arg(b, 0)).value), arg(b, 1));
      }
      break;
    case Op::kDiv:
      if (IsConstant(b, 1.0)) return a;
      if (IsConstant(b, -1.0)) return Apply(Op::kNeg, a);
      if (IsConstant(a, 0.0)) return a;
      break;
    case Op::kPow:
      if (IsConstant(b, 1.0)) return a;
      if (IsConstant(b, 0.0)) return Constant(1.0);
      break;
    case Op::kSelect:
      if (is_const(a)) return node(a).value >= 0.0 ? b : c;
      if (b == c) return b;
      break;
    default:
      break;
  }
  ExpressionNode n;
  n.op = op;
  n.args = {a, b, c};
  return Intern(n);
}

NodeId ExpressionGraph::Derivative(NodeId f, int variable) {
  if (f < 0 || f >= size()) throw std::invalid_argument("Derivative: unknown node");
  if (variable < 0 || variable >= variable_count()) {
    throw std::invalid_argument("Derivative: unknown variable");
  }
  std::vector<NodeId>& d = derivative_cache_[static_cast<std::size_t>(variable)];
  const auto count = static_cast<std::size_t>(f) + 1;
  if (d.size() < count) d.resize(count, kNoNode);
  // The nodes below f whose derivative is not known yet, then their derivatives in topological
  // (ascending) order: no recursion, however deep f is.
  std::vector<char> needed(count, 0);
  needed[count - 1] = 1;
  for (NodeId id = f; id >= 0; --id) {
    const auto i = static_cast<std::size_t>(id);
    if (!needed[i] || d[i] != kNoNode) continue;
    for (NodeId a : nodes_[i].args) {
      if (a != kNoNode) needed[static_cast<std::size_t>(a)] = 1;
    }
  }
  for (NodeId id = 0; id <= f; ++id) {
    const auto i = static_cast<std::size_t>(id);
    if (needed[i] && d[i] == kNoNode) d[i] = DerivativeOfNode(id, variable, d);
  }
  return d[count - 1];
}

NodeId ExpressionGraph::DerivativeOfNode(NodeId id, int variable, const std::vector<NodeId>& d) {
  const ExpressionNode n = node(id);  // a copy: Apply grows nodes_
  const NodeId a = n.args[0], b = n.args[1], c = n.args[2];
  const auto da = [&] { return d[static_cast<std::size_t>(a)]; };
  const auto db = [&] { return d[static_cast<std::size_t>(b)]; };
  const auto k = [this](double v) { return Constant(v); };
  const auto add = [this](NodeId x, NodeId y) { return Apply(Op::kAdd, x, y); };
  const auto sub = [this](NodeId x, NodeId y) { return Apply(Op::kSub, x, y); };
  const auto mul = [this](NodeId x, NodeId y) { return Apply(Op::kMul, x, y); };
  const auto div = [this](NodeId x, NodeId y) { return Apply(Op::kDiv, x, y); };
  const auto neg = [this](NodeId x) { return Apply(Op::kNeg, x); };
  const auto square = [&](NodeId x) { return mul(x, x); };
  switch (n.op) {
    case Op::kConstant:
      return k(0.0);
    case Op::kVariable:
      return k(n.variable == variable ? 1.0 : 0.0);
    case Op::kNeg:
      return neg(da());
    case Op::kAdd:
      return add(da(), db());
    case Op::kSub:
      return sub(da(), db());
    case Op::kMul:
      return add(mul(da(), b), mul(a, db()));
    case Op::kDiv:  // (da - (a/b) db) / b
      return div(sub(da(), mul(id, db())), b);
    case Op::kPow: {
      NodeId r = k(0.0);
      if (!IsConstant(da(), 0.0)) {
        const NodeId exponent = ConstantValue(b) ? k(node(b).value - 1.0) : sub(b, k(1.0));
        r = mul(mul(b, Apply(Op::kPow, a, exponent)), da());
      }
      if (!IsConstant(db(), 0.0)) r = add(r, mul(mul(id, Apply(Op::kLog, a)), db()));
      return r;
    }
    case Op::kSin:
      return mul(Apply(Op::kCos, a), da());
    case Op::kCos:
      return neg(mul(Apply(Op::kSin, a), da()));
    case Op::kTan:
      return mul(add(k(1.0), square(id)), da());
    case Op::kAsin:
      return div(da(), Apply(Op::kSqrt, sub(k(1.0), square(a))));
    case Op::kAcos:
      return neg(div(da(), Apply(Op::kSqrt, sub(k(1.0), square(a)))));
    case Op::kAtan:
      return div(da(), add(k(1.0), square(a)));
    case Op::kAtan2:  // atan2(a, b): (b da - a db) / (a^2 + b^2)
      return div(sub(mul(b, da()), mul(a, db())), add(square(a), square(b)));
    case Op::kSinh:
      return mul(Apply(Op::kCosh, a), da());
    case Op::kCosh:
      return mul(Apply(Op::kSinh, a), da());
    case Op::kTanh:
      return mul(sub(k(1.0), square(id)), da());
    case Op::kExp:
      return mul(id, da());
    case Op::kLog:
      return div(da(), a);
    case Op::kSqrt:
      return div(da(), mul(k(2.0), id));
    case Op::kAbs:
      return Apply(Op::kSelect, a, da(), neg(da()));
    case Op::kMin:  // a chosen when a <= b, i.e. b - a >= 0
      return Apply(Op::kSelect, sub(b, a), da(), db());
    case Op::kMax:
      return Apply(Op::kSelect, sub(a, b), da(), db());
    case Op::kSelect:
      return Apply(Op::kSelect, a, db(), d[static_cast<std::size_t>(c)]);
  }
  return k(0.0);
}

double ExpressionGraph::Evaluate(NodeId id, const std::vector<double>& values) const {
  if (values.size() != variable_names_.size()) {
    throw std::invalid_argument("Evaluate: one value per declared variable");
  }
  std::vector<double> v(static_cast<std::size_t>(id) + 1, 0.0);
  for (NodeId i = 0; i <= id; ++i) {
    const ExpressionNode& n = node(i);
    const auto at = [&v](NodeId a) { return a == kNoNode ? 0.0 : v[static_cast<std::size_t>(a)]; };
    double& out = v[static_cast<std::size_t>(i)];
    if (n.op == Op::kConstant) {
      out = n.value;
    } else if (n.op == Op::kVariable) {
      out = values[static_cast<std::size_t>(n.variable)];
    } else {
      out = expression_math::ApplyOp<double>(n.op, at(n.args[0]), at(n.args[1]), at(n.args[2]));
    }
  }
  return v.back();
}

}  // namespace nonholo

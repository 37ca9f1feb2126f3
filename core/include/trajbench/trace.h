// Traced: a scalar that records the operations of a model, evaluated at one
// point, as a tape (a straight-line program of elementals, Griewank and
// Walther, "Evaluating Derivatives", 2nd ed., ch. 2). The tape is what the
// derivative code generator (codegen.h) differentiates and
// writes out as C++; OcpProblem (problem_model.h) traces its model again at
// construction to check that the generated code is the code of its model
// and to read the constants it needs.
//
// What the tape holds:
//   - one node per input (the point's x, u and t: Input(value, index)),
//   - one node per double that enters an operation (a constant: the model's
//     parameters and literals; its value is the tape's constants[slot], so
//     generated code takes them as an array and stays valid for any
//     parameter values),
//   - one node per arithmetic operation and function,
//   - one guard node per comparison of traced values, with its outcome at
//     the traced point: the branches the model took there. Code generated
//     from the tape is the model's only where every guard has the same
//     outcome (it checks them and reports a point where one differs).
// abs(a) is a guard (a < 0) and a negation or not; pow(a, 1) is a itself
// (as SecondOrder's). Two traces of the same model with the same branches
// give the same nodes, up to the constants' values (Structure()).
//
// A model traced must not turn a traced value into a double (value(), or a
// library call on it): the double would enter the tape as a constant, fixed
// at the traced point, and the generated code would be wrong elsewhere with
// the same structure. A model written once for every scalar type cannot:
// it also compiles with S = double, which has no value().
//
// Not thread-safe: one tape is active per thread (TapeScope), and Traced
// values must not outlive it.
#ifndef TRAJBENCH_TRACE_H_
#define TRAJBENCH_TRACE_H_

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace trajbench::codegen {

enum class Op : std::int32_t {
  kInput,  // slot: the input's index in z = (x, u, t).
  kConst,  // slot: the index in Tape::constants.
  kAdd,
  kSub,
  kMul,
  kDiv,
  kNeg,
  kSin,
  kCos,
  kTan,
  kExp,
  kLog,
  kSqrt,
  kTanh,
  kSinh,
  kCosh,
  kAsin,
  kAcos,
  kPow,        // a ^ b, b a constant node.
  kAtan2,      // atan2(a, b).
  kLess,       // Guard a < b; slot: the outcome (0 or 1).
  kLessEqual,  // Guard a <= b.
  kEqual,      // Guard a == b.
};

struct Node {
  Op op;
  int a = -1, b = -1;  // Argument nodes (earlier in the tape), or -1.
  int slot = -1;       // See Op.
};

struct Tape {
  std::vector<Node> nodes;
  std::vector<double> values;     // Each node's value at the traced point.
  std::vector<double> constants;  // Of the kConst nodes, by slot.
  std::vector<int> outputs;       // Nodes of the traced functions' results.

  int Push(Op op, int a, int b, int slot, double value) {
    nodes.push_back(Node{op, a, b, slot});
    values.push_back(value);
    return static_cast<int>(nodes.size()) - 1;
  }
  // The tape without the constants' values, as integers (op, a, b, slot
  // per node, then the outputs): equal for two traces of the same code
  // with the same branches.
  std::vector<int> Structure() const {
    std::vector<int> s;
    s.reserve(4 * nodes.size() + outputs.size() + 2);
    s.push_back(static_cast<int>(nodes.size()));
    for (const Node& n : nodes) {
      s.push_back(static_cast<int>(n.op));
      s.push_back(n.a);
      s.push_back(n.b);
      s.push_back(n.slot);
    }
    s.push_back(static_cast<int>(outputs.size()));
    s.insert(s.end(), outputs.begin(), outputs.end());
    return s;
  }
};

// The calling thread's active tape, or null.
inline Tape*& ActiveTape() {
  thread_local Tape* tape = nullptr;
  return tape;
}

// Makes `tape` the active one for its lifetime.
class TapeScope {
 public:
  explicit TapeScope(Tape* tape) : previous_(ActiveTape()) {
    ActiveTape() = tape;
  }
  ~TapeScope() { ActiveTape() = previous_; }
  TapeScope(const TapeScope&) = delete;
  TapeScope& operator=(const TapeScope&) = delete;

 private:
  Tape* previous_;
};

class Traced {
 public:
  Traced() : Traced(0.0) {}
  Traced(double value)  // NOLINT: implicit, a constant.
      : v_(value), id_(-1) {}

  static Traced Input(double value, int index) {
    Traced r;
    r.v_ = value;
    r.id_ = Tape_().Push(Op::kInput, -1, -1, index, value);
    return r;
  }

  double value() const { return v_; }
  // This value's node (a constant gets its node when first used).
  int Node() const {
    if (id_ < 0) {
      Tape& t = Tape_();
      t.constants.push_back(v_);
      id_ = t.Push(Op::kConst, -1, -1, static_cast<int>(t.constants.size()) - 1,
                   v_);
    }
    return id_;
  }

  Traced& operator+=(const Traced& b) { return *this = *this + b; }
  Traced& operator-=(const Traced& b) { return *this = *this - b; }
  Traced& operator*=(const Traced& b) { return *this = *this * b; }
  Traced& operator/=(const Traced& b) { return *this = *this / b; }

  friend Traced operator+(const Traced& a) { return a; }
  friend Traced operator-(const Traced& a) {
    return Make(Op::kNeg, a.Node(), -1, -a.v_);
  }
  friend Traced operator+(const Traced& a, const Traced& b) {
    return Make(Op::kAdd, a.Node(), b.Node(), a.v_ + b.v_);
  }
  friend Traced operator-(const Traced& a, const Traced& b) {
    return Make(Op::kSub, a.Node(), b.Node(), a.v_ - b.v_);
  }
  friend Traced operator*(const Traced& a, const Traced& b) {
    return Make(Op::kMul, a.Node(), b.Node(), a.v_ * b.v_);
  }
  friend Traced operator/(const Traced& a, const Traced& b) {
    return Make(Op::kDiv, a.Node(), b.Node(), a.v_ / b.v_);
  }

  friend bool operator<(const Traced& a, const Traced& b) {
    return Guard(Op::kLess, a, b, a.v_ < b.v_);
  }
  friend bool operator>(const Traced& a, const Traced& b) { return b < a; }
  friend bool operator<=(const Traced& a, const Traced& b) {
    return Guard(Op::kLessEqual, a, b, a.v_ <= b.v_);
  }
  friend bool operator>=(const Traced& a, const Traced& b) { return b <= a; }
  friend bool operator==(const Traced& a, const Traced& b) {
    return Guard(Op::kEqual, a, b, a.v_ == b.v_);
  }
  friend bool operator!=(const Traced& a, const Traced& b) { return !(a == b); }

#define TRAJBENCH_TRACED_UNARY(name, op)            \
  friend Traced name(const Traced& a) {             \
    return Make(op, a.Node(), -1, std::name(a.v_)); \
  }
  TRAJBENCH_TRACED_UNARY(sin, Op::kSin)
  TRAJBENCH_TRACED_UNARY(cos, Op::kCos)
  TRAJBENCH_TRACED_UNARY(tan, Op::kTan)
  TRAJBENCH_TRACED_UNARY(exp, Op::kExp)
  TRAJBENCH_TRACED_UNARY(log, Op::kLog)
  TRAJBENCH_TRACED_UNARY(sqrt, Op::kSqrt)
  TRAJBENCH_TRACED_UNARY(tanh, Op::kTanh)
  TRAJBENCH_TRACED_UNARY(sinh, Op::kSinh)
  TRAJBENCH_TRACED_UNARY(cosh, Op::kCosh)
  TRAJBENCH_TRACED_UNARY(asin, Op::kAsin)
  TRAJBENCH_TRACED_UNARY(acos, Op::kAcos)
#undef TRAJBENCH_TRACED_UNARY

  friend Traced atan2(const Traced& y, const Traced& x) {
    return Make(Op::kAtan2, y.Node(), x.Node(), std::atan2(y.v_, x.v_));
  }
  friend Traced pow(const Traced& a, double p) {
    if (p == 1.0) return a;
    return Make(Op::kPow, a.Node(), Traced(p).Node(), std::pow(a.v_, p));
  }
  friend Traced abs(const Traced& a) { return a < Traced(0.0) ? -a : a; }
  friend Traced fabs(const Traced& a) { return abs(a); }

 private:
  static Tape& Tape_() {
    Tape* t = ActiveTape();
    if (t == nullptr) {
      throw std::logic_error("trajbench::codegen::Traced used without a tape");
    }
    return *t;
  }
  static Traced Make(Op op, int a, int b, double value) {
    Traced r;
    r.v_ = value;
    r.id_ = Tape_().Push(op, a, b, -1, value);
    return r;
  }
  static bool Guard(Op op, const Traced& a, const Traced& b, bool outcome) {
    Tape_().Push(op, a.Node(), b.Node(), outcome ? 1 : 0, outcome ? 1 : 0);
    return outcome;
  }

  double v_;
  mutable int id_;  // -1: a constant without its node yet.
};

}  // namespace trajbench::codegen

namespace Eigen {
template <>
struct NumTraits<trajbench::codegen::Traced> : NumTraits<double> {
  using Real = trajbench::codegen::Traced;
  using NonInteger = trajbench::codegen::Traced;
  using Nested = trajbench::codegen::Traced;
  using Literal = double;
  enum { RequireInitialization = 1, ReadCost = 1, AddCost = 1, MulCost = 1 };
};
template <typename BinaryOp>
struct ScalarBinaryOpTraits<trajbench::codegen::Traced, double, BinaryOp> {
  using ReturnType = trajbench::codegen::Traced;
};
template <typename BinaryOp>
struct ScalarBinaryOpTraits<double, trajbench::codegen::Traced, BinaryOp> {
  using ReturnType = trajbench::codegen::Traced;
};
}  // namespace Eigen

#endif  // TRAJBENCH_TRACE_H_

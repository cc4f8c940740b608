#pragma once
/// @file types.h
/// Linear-algebra types of the engine. Every vector and matrix lives on the stack: its size is
/// either fixed at compile time (a plant that declares its n and r, such as the robot) or
/// dynamic with a fixed maximum (the general Plant interface), so that the closed-loop
/// right-hand side never allocates on the heap.

#include <Eigen/Dense>
#include <vector>

namespace nonholo {

/// Largest number of generalized coordinates n (and of inputs r) a plant may have.
inline constexpr int kMaxDof = 6;

/// Marks a size known only at run time (at most kMaxDof).
inline constexpr int kDynamic = Eigen::Dynamic;

/// The storage bound of a compile-time size: the size itself, or kMaxDof when it is dynamic.
constexpr int MaxSize(int size) { return size == kDynamic ? kMaxDof : size; }

/// A column vector of `Rows` entries (kDynamic: at most kMaxDof).
template <int Rows>
using VecT = Eigen::Matrix<double, Rows, 1, Eigen::ColMajor, MaxSize(Rows), 1>;

/// A Rows x Cols matrix (a kDynamic size: at most kMaxDof). Single rows are stored row-major, as
/// Eigen requires.
template <int Rows, int Cols>
using MatT =
    Eigen::Matrix<double, Rows, Cols,
                  MaxSize(Rows) == 1 && MaxSize(Cols) != 1 ? Eigen::RowMajor : Eigen::ColMajor,
                  MaxSize(Rows), MaxSize(Cols)>;

/// A vector of at most kMaxDof entries (generalized coordinates, velocities, inputs).
using Vec = VecT<kDynamic>;
/// A matrix of at most kMaxDof x kMaxDof entries (M, C, B, A, S and the reduced terms).
using Mat = MatT<kDynamic, kDynamic>;

/// Copies a configuration vector (at most kMaxDof entries) into a Vec.
inline Vec ToVec(const std::vector<double>& v) {
  Vec out(static_cast<Eigen::Index>(v.size()));
  for (Eigen::Index i = 0; i < out.size(); ++i) out(i) = v[static_cast<std::size_t>(i)];
  return out;
}

/// A small square, invertible A prepared for solving A x = b, for an A that is solved against
/// many times (a plant's constant Bbar): Cramer's rule for 1 x 1 and 2 x 2 (the robot's r = 2, on
/// the hot path), x = adj(A) b / det(A) with 1 / det(A) taken once, here; LU with partial
/// pivoting otherwise.
template <int R>
class SmallSolver {
 public:
  SmallSolver() = default;
  explicit SmallSolver(const MatT<R, R>& A)
      : A_(A), inv_det_(A.rows() == 2 ? 1.0 / (A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0)) : 0.0) {}

  /// x = A^-1 b.
  template <class VecB>
  VecT<R> Solve(const Eigen::MatrixBase<VecB>& b_in) const {
    const typename VecB::PlainObject& b = b_in.derived();  // evaluates an expression, once
    VecT<R> x = b;
    if (A_.rows() == 1) {
      x(0) = b(0) / A_(0, 0);
    } else if (A_.rows() == 2) {
      x(0) = (A_(1, 1) * b(0) - A_(0, 1) * b(1)) * inv_det_;
      x(1) = (A_(0, 0) * b(1) - A_(1, 0) * b(0)) * inv_det_;
    } else {
      x = A_.partialPivLu().solve(b);
    }
    return x;
  }

 private:
  MatT<R, R> A_;
  double inv_det_ = 0.0;  ///< 1 / det(A) for 2 x 2
};

/// Solves A x = b for a small square, invertible A once, as SmallSolver does.
template <class MatA, class VecB>
VecT<MatA::RowsAtCompileTime> SolveSmall(const Eigen::MatrixBase<MatA>& A,
                                         const Eigen::MatrixBase<VecB>& b) {
  return SmallSolver<MatA::RowsAtCompileTime>(A).Solve(b);
}

}  // namespace nonholo

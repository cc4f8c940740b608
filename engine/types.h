#pragma once
/// @file types.h
/// Linear-algebra types of the engine. Every vector and matrix has a fixed maximum size, so
/// that the closed-loop right-hand side never allocates on the heap.

#include <Eigen/Dense>
#include <vector>

namespace nonholo {

/// Largest number of generalized coordinates n (and of inputs r) a plant may have.
inline constexpr int kMaxDof = 6;

/// A vector of at most kMaxDof entries (generalized coordinates, velocities, inputs).
using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
/// A matrix of at most kMaxDof x kMaxDof entries (M, C, B, A, S and the reduced terms).
using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;

/// Copies a configuration vector (at most kMaxDof entries) into a Vec.
inline Vec ToVec(const std::vector<double>& v) {
  Vec out(static_cast<Eigen::Index>(v.size()));
  for (Eigen::Index i = 0; i < out.size(); ++i) out(i) = v[static_cast<std::size_t>(i)];
  return out;
}

/// Solves A x = b for a small square, invertible A: Cramer's rule for 1 x 1 and 2 x 2 (the
/// robot's r = 2, on the hot path), LU with partial pivoting otherwise.
inline Vec SolveSmall(const Mat& A, const Vec& b) {
  if (A.rows() == 1) return b / A(0, 0);
  if (A.rows() == 2) {
    const double det = A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0);
    Vec x(2);
    x << (A(1, 1) * b(0) - A(0, 1) * b(1)) / det, (A(0, 0) * b(1) - A(1, 0) * b(0)) / det;
    return x;
  }
  return A.partialPivLu().solve(b);
}

}  // namespace nonholo

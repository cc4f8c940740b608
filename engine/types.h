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

}  // namespace nonholo

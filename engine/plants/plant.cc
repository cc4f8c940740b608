#include "engine/plants/plant.h"

namespace nonholo {

ReducedDynamics GenericReduce(const Plant& plant, const Vec& q, const Vec& qdot) {
  ReducedDynamics red;
  red.S = plant.S(q);
  const Mat M = plant.M(q);
  const Mat St = red.S.transpose();
  red.Mbar = St * M * red.S;
  red.Cbar = St * (M * plant.Sdot(q, qdot) + plant.C(q, qdot) * red.S);
  red.Gbar = St * plant.G(q);
  red.Fbar = St * plant.F(q, qdot);
  red.Bbar = St * plant.B(q);
  return red;
}

ReducedDynamics Plant::Reduce(const Vec& q, const Vec& qdot) const {
  return GenericReduce(*this, q, qdot);
}

Mat Plant::ReducedInputMatrix(const Vec& q) const { return S(q).transpose() * B(q); }

Vec Plant::InternalVelocity(const Mat& S, const Vec& qdot) const {
  return GenericInternalVelocity(S, qdot);
}

Vec GenericInternalVelocity(const Mat& S, const Vec& qdot) {
  return SolveSmall(S.transpose() * S, S.transpose() * qdot);
}

}  // namespace nonholo

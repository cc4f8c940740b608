#pragma once
// The yardstick of the engine benchmarks, never product code: the single-stage closed loop of the
// paper's Section V (wheeled mobile robot, circle reference, Section V disturbance, the paper's
// gains and nominal values) hand-fused into one fixed-size function, integrated by a hand-written
// classical RK4 at a fixed step h, with the Table I norms sqrt(sum_k |e(t_k)|^2) accumulated at
// every step point t_k = k h. With h = 1e-4 the step points are the engine's 10 kHz metric grid.
#include <cmath>

namespace nonholo::bench {

/// What the kernel computes: the three Table I norms and the number of right-hand sides.
struct KernelResult {
  double e_q = 0.0, e_u = 0.0, tau = 0.0;
  long rhs_evals = 0;
};

/// The paper closed loop over x = [x, y, phi, nu, omega, th0, th1, gamma]; when `sq` is given,
/// adds |e_q|^2, |e_u|^2 and |tau|^2 at (t, x) to sq[0..2].
inline void PaperRhs(double t, const double* x, double* dx, double* sq) {
  // True plant, nominal model, gains (paper Section V).
  constexpr double m = 3.0, Ic = 5.625, d = 0.2, R = 0.13, L = 0.75;
  constexpr double cx = 0.05, cy = 0.08, cphi = 0.065;
  constexpr double Rh = 0.15, Lh = 0.6;
  constexpr double K0 = 14.5, K1 = 145.0, P0 = 14.5, P1 = 14.5, P2 = 145.0;
  constexpr double a0 = 35.0, a1 = 25.0, eps0 = 0.0625, eps1 = 25.0, eps = 1.0, Tbar = 0.3;
  constexpr double w_d = 0.002, td0 = 0.1, td1 = 0.3, td2 = 0.01;

  const double phi = x[2], nu = x[3], w = x[4];
  const double c = std::cos(phi), s = std::sin(phi);
  const double xd = nu * c, yd = nu * s;
  // Circle of radius 2 at rate 1 about the origin.
  const double st = std::sin(t), ct = std::cos(t);
  const double eq0 = x[0] - 2.0 * st, eq1 = x[1] + 2.0 * ct, eq2 = phi - t;
  const double eqd0 = xd - 2.0 * ct, eqd1 = yd - 2.0 * st, eqd2 = w - 1.0;
  const double eu0 = nu - 2.0, eu1 = w - 1.0;
  const double eu2 = eu0 * eu0 + eu1 * eu1, eu = std::sqrt(eu2);
  const double eq2sum = eq0 * eq0 + eq1 * eq1 + eq2 * eq2;
  const double xi = std::sqrt(eu2 + eq2sum + eqd0 * eqd0 + eqd1 * eqd1 + eqd2 * eqd2);
  // Controller (10)-(15).
  const double del0 = K0 * eu0 + c * P0 * eq0 + s * P1 * eq1, del1 = K1 * eu1 + P2 * eq2;
  const double rho = (x[5] + x[6] * xi + x[7]) / (1.0 - Tbar);
  const double sat = 1.0 / (eu >= eps ? eu : eps);
  const double v0 = -del0 - rho * eu0 * sat, v1 = -del1 - rho * eu1 * sat;
  const double tr = 0.5 * Rh * (v0 + v1 / Lh), tl = 0.5 * Rh * (v0 - v1 / Lh);
  // Plant: Mbar u' = Bbar tau + S^T tau_d - Cbar u - Fbar.
  const double sw = std::sin(w_d * t), cw = std::cos(w_d * t);
  const double f0 = td0 * sw, f1 = td1 * cw, f2 = td2 * cw;
  const double fr0 = cx * (xd + std::sin(x[0])) * c + cy * yd * s, fr1 = cphi * (w - s);
  dx[0] = xd;
  dx[1] = yd;
  dx[2] = w;
  dx[3] = ((tr + tl) / R + c * f0 + s * f1 - m * d * w * w - fr0) / m;
  dx[4] = (L * (tr - tl) / R + f2 + m * d * w * nu - fr1) / Ic;
  dx[5] = -a0 * x[5] + eu;
  dx[6] = -a1 * x[6] + eu * xi;
  dx[7] = -(eps0 + eps1 * xi * xi * xi) * x[7] + eps0 * eu;
  if (sq != nullptr) {
    sq[0] += eq2sum;
    sq[1] += eu2;
    sq[2] += tr * tr + tl * tl;
  }
}

/// RK4 at step h over [0, duration] from the paper's initial state, the norms taken at every
/// step point (at the first stage of each step, and once more at t = duration).
inline KernelResult RunPaperKernel(double duration, double h) {
  double x[8] = {2.5, -1.5, 0.5, 0.0, 0.6, 0.005, 0.005, 0.005};
  double k1[8], k2[8], k3[8], k4[8], y[8], sq[3] = {0.0, 0.0, 0.0};
  const long steps = std::lround(duration / h);
  for (long j = 0; j < steps; ++j) {
    const double t = static_cast<double>(j) * h;
    PaperRhs(t, x, k1, sq);
    for (int i = 0; i < 8; ++i) y[i] = x[i] + 0.5 * h * k1[i];
    PaperRhs(t + 0.5 * h, y, k2, nullptr);
    for (int i = 0; i < 8; ++i) y[i] = x[i] + 0.5 * h * k2[i];
    PaperRhs(t + 0.5 * h, y, k3, nullptr);
    for (int i = 0; i < 8; ++i) y[i] = x[i] + h * k3[i];
    PaperRhs(t + h, y, k4, nullptr);
    for (int i = 0; i < 8; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  PaperRhs(static_cast<double>(steps) * h, x, k1, sq);
  return {std::sqrt(sq[0]), std::sqrt(sq[1]), std::sqrt(sq[2]), 4 * steps + 1};
}

}  // namespace nonholo::bench

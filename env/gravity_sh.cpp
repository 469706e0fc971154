#include "env/gravity_sh.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/errors.h"

// Why not a library: no Debian package offers a spherical-harmonic gravity
// evaluator (GeographicLib's SphericalEngine is Earth-oriented, not packaged in
// a form with normalized arbitrary fields and GMAT/SHADR input), so the
// recursion is written here with the published algorithm.
//
// Method. With t = sin φ = z/r, u = cos φ, ρ = R/r and Q̄nm = P̄nm/u^m (the
// Holmes-Featherstone "modified" functions, polynomials in t):
//   U = GM/r Σm u^m [cos mλ Σn ρ^n Q̄nm C̄nm + sin mλ Σn ρ^n Q̄nm S̄nm].
// Each column m is summed over n by the forward recursion
//   q_nm = a_nm (tρ) q_n-1,m - b_nm ρ² q_n-2,m,   q_nm = s ρ^n Q̄nm,
// seeded with q_mm = s ρ^m Q̄mm (s = column scale), then the orders are summed
// by Horner's rule in u, so u^m is never formed and cannot underflow.
// The gradient (Pines' idea): U is a polynomial f(r, X, Y, Z) of the direction
// cosines X + iY = u e^{iλ}, Z = t, since u^m e^{imλ} = (X + iY)^m. Then
//   ∇U = ∂f/∂r ê + (∇_XYZ f - (ê·∇_XYZ f) ê) / r,
// with ∂/∂X (X+iY)^m = m (X+iY)^{m-1}, ∂/∂Y = i m (X+iY)^{m-1} and
// dQ̄nm/dt = e_nm Q̄n,m+1, e_nm = sqrt((n-m)(n+m+1)) (sqrt(n(n+1)/2) for m = 0).
// Nothing divides by u, so the poles need no special case.
//
// Cost per (n, m) term: the recursion (4 mul, 1 sub) and six accumulations
// (potential C/S, radial (n+1) C/S, t-derivative C/S: 6 mul + 6 add), all
// coefficients precomputed at construction: no sqrt or division in the loops.
// Columns 2p and 2p+1 share one Eigen::Array2d (SSE2) register.

namespace trnsim {

PointMassGravity::PointMassGravity(double gm_m3ps2) : gm_(gm_m3ps2) {}

double PointMassGravity::CalcPotential(const Eigen::Vector3d& p_MQ_M) const {
  return gm_ / p_MQ_M.norm();
}

Eigen::Vector3d PointMassGravity::CalcAcceleration(const Eigen::Vector3d& p_MQ_M) const {
  const double r2 = p_MQ_M.squaredNorm();
  return -gm_ / (r2 * std::sqrt(r2)) * p_MQ_M;
}

void PointMassGravity::CalcPotentialAndAcceleration(const Eigen::Vector3d& p_MQ_M, double* U,
                                                    Eigen::Vector3d* a) const {
  const double r = p_MQ_M.norm();
  *U = gm_ / r;
  *a = -(*U / (r * r)) * p_MQ_M;
}

namespace {

// log10 of max over n, m <= N of |Q̄nm(t)|, reached at t = ±1 (Q̄nm is a
// Gegenbauer polynomial of positive index): Q̄nm(1) = N_nm (n+m)!/(2^m m! (n-m)!).
double Log10MaxModifiedLegendre(int N) {
  double best = 0.0;
  for (int n = 0; n <= N; ++n) {
    for (int m = 0; m <= n; ++m) {
      const double ln = 0.5 * std::log((m == 0 ? 1.0 : 2.0) * (2.0 * n + 1.0)) +
                        0.5 * (std::lgamma(n + m + 1.0) - std::lgamma(n - m + 1.0)) -
                        m * std::log(2.0) - std::lgamma(m + 1.0);
      best = std::max(best, ln / std::log(10.0));
    }
  }
  return best;
}

}  // namespace

SphericalHarmonicGravity::SphericalHarmonicGravity(const SphericalHarmonicCoefficients& field,
                                                   int degree,
                                                   const SphericalHarmonicOptions& options)
    : gm_(field.gm_m3ps2), radius_(field.reference_radius_m) {
  if (degree < 0) degree = field.degree;
  if (degree > field.degree) {
    throw DataError(field.source, fmt::format("degree {} requested but the field {} has degree {}",
                                              degree, field.name, field.degree));
  }
  if (!(gm_ > 0.0) || !(radius_ > 0.0)) {
    throw DataError(field.source, "GM and reference radius must be positive");
  }
  degree_ = degree;
  const int N = degree_;
  if (options.column_scale > 0.0) {
    scale_ = options.column_scale;
  } else {
    // Leave ~1e58 of head-room for ρ^n > 1 below the reference sphere.
    const double log_scale = std::clamp(250.0 - Log10MaxModifiedLegendre(N), -280.0, 0.0);
    scale_ = std::pow(10.0, log_scale);
  }
  description_ = fmt::format("{} {}x{} ({})", field.name, N, N, field.source);

  sectorial_.assign(static_cast<std::size_t>(N) + 1, 1.0);
  if (N >= 1) sectorial_[1] = std::sqrt(3.0);
  for (int m = 2; m <= N; ++m) sectorial_[m] = std::sqrt((2.0 * m + 1.0) / (2.0 * m));

  auto e_factor = [](int n, int m) {
    return m == 0 ? std::sqrt(0.5 * n * (n + 1.0)) : std::sqrt((n - m) * (n + m + 1.0));
  };
  // Lane 0 holds column 2p, lane 1 column 2p+1, for n = 2p .. N (lane 1 is
  // zero at n = 2p, and everywhere when 2p+1 > N).
  auto column_term = [&](int n, int m, double* a, double* b, double* c, double* s, double* ec,
                         double* es) {
    *a = *b = *c = *s = *ec = *es = 0.0;
    if (m > n || m > N) return;
    if (n > m) {
      const double nm = (n - m) * 1.0 * (n + m);
      *a = std::sqrt((2.0 * n - 1.0) * (2.0 * n + 1.0) / nm);
      *b = n > m + 1
               ? std::sqrt((2.0 * n + 1.0) * (n + m - 1.0) * (n - m - 1.0) / (nm * (2.0 * n - 3.0)))
               : 0.0;
    }
    *c = field.Cnm(n, m);
    *s = field.Snm(n, m);
    if (m >= 1) {
      const double e = e_factor(n, m - 1);
      *ec = e * field.Cnm(n, m - 1);
      *es = e * field.Snm(n, m - 1);
    }
  };
  const int pairs = N / 2 + 1;
  pair_begin_.assign(static_cast<std::size_t>(pairs) + 1, 0);
  terms_.clear();
  for (int p = 0; p < pairs; ++p) {
    pair_begin_[p] = terms_.size();
    for (int n = 2 * p; n <= N; ++n) {
      PairTerm t;
      for (int lane = 0; lane < 2; ++lane) {
        column_term(n, 2 * p + lane, &t.a[lane], &t.b[lane], &t.c[lane], &t.s[lane], &t.ec[lane],
                    &t.es[lane]);
      }
      terms_.push_back(t);
    }
  }
  pair_begin_[pairs] = terms_.size();
}

namespace {

// Column sums of a pair of columns (lane 0: order 2p, lane 1: order 2p+1).
struct PairSums {
  Eigen::Array2d sc = Eigen::Array2d::Zero();  // Σ q C̄, Σ q S̄         (potential, X, Y)
  Eigen::Array2d ss = Eigen::Array2d::Zero();
  Eigen::Array2d rc = Eigen::Array2d::Zero();  // Σ (n+1) q C̄, ...     (radial)
  Eigen::Array2d rs = Eigen::Array2d::Zero();
  Eigen::Array2d zc = Eigen::Array2d::Zero();  // Σ q e C̄n,m-1, ...    (t-derivative, order m-1)
  Eigen::Array2d zs = Eigen::Array2d::Zero();
};

template <bool kGradient, typename Term>
EIGEN_STRONG_INLINE void Accumulate(const Term& t, const Eigen::Array2d& q, double n_plus_1,
                                    PairSums* s) {
  const Eigen::Array2d qc = q * t.c;
  const Eigen::Array2d qs = q * t.s;
  s->sc += qc;
  s->ss += qs;
  if constexpr (kGradient) {
    s->rc += n_plus_1 * qc;
    s->rs += n_plus_1 * qs;
    s->zc += q * t.ec;
    s->zs += q * t.es;
  }
}

}  // namespace

template <bool kGradient>
void SphericalHarmonicGravity::Evaluate(const Eigen::Vector3d& p, int n_max, double* U_out,
                                        Eigen::Vector3d* a_out) const {
  const double x = p.x();
  const double y = p.y();
  const double z = p.z();
  const double rxy2 = x * x + y * y;
  const double r2 = rxy2 + z * z;
  if (!(r2 > 0.0)) throw std::domain_error("gravity evaluated at the Moon's centre");
  const double r = std::sqrt(r2);
  const double inv_r = 1.0 / r;
  const double rxy = std::sqrt(rxy2);
  const double t = z * inv_r;
  const double u = rxy * inv_r;
  double cl = 1.0;  // cos λ, sin λ; any value does at the poles (u = 0)
  double sl = 0.0;
  if (rxy > 0.0) {
    cl = x / rxy;
    sl = y / rxy;
  }
  const double rho = radius_ * inv_r;
  const double t_rho = t * rho;
  const double rho2 = rho * rho;

  // Sectorial seeds q_mm = s ρ^m Q̄mm and cos mλ, sin mλ for m = 0 .. n_max
  // (q_mm = 0 one past the end, for an empty last lane).
  thread_local std::vector<double> scratch;
  const std::size_t M = static_cast<std::size_t>(n_max) + 2;
  if (scratch.size() < 3 * M) scratch.resize(3 * M);
  double* q_mm = scratch.data();
  double* cos_m = q_mm + M;
  double* sin_m = cos_m + M;
  q_mm[0] = scale_;
  cos_m[0] = 1.0;
  sin_m[0] = 0.0;
  for (int m = 1; m <= n_max; ++m) {
    q_mm[m] = q_mm[m - 1] * (rho * sectorial_[m]);
    cos_m[m] = cos_m[m - 1] * cl - sin_m[m - 1] * sl;
    sin_m[m] = sin_m[m - 1] * cl + cos_m[m - 1] * sl;
  }
  q_mm[n_max + 1] = 0.0;

  // Horner accumulators over m (descending): potential, radial, X, Y, Z parts.
  double h_u = 0.0, h_r = 0.0, h_x = 0.0, h_y = 0.0, h_z = 0.0;
  auto horner = [&](int m, double sc, double ss, double rc, double rs, double zc, double zs) {
    const double c = cos_m[m];
    const double s = sin_m[m];
    h_u = h_u * u + (sc * c + ss * s);
    if constexpr (kGradient) {
      h_r = h_r * u + (rc * c + rs * s);
      // X, Y parts: Σm u^(m-1) m (Sc_m cos(m-1)λ + Ss_m sin(m-1)λ) and
      // Σm u^(m-1) m (Ss_m cos(m-1)λ - Sc_m sin(m-1)λ); the z sums of column m
      // belong to order m-1 (coefficients n,m-1 times Q̄nm), so the same power.
      if (m >= 1) {
        const double c1 = cos_m[m - 1];
        const double s1 = sin_m[m - 1];
        h_x = h_x * u + m * (sc * c1 + ss * s1);
        h_y = h_y * u + m * (ss * c1 - sc * s1);
        h_z = h_z * u + (zc * c1 + zs * s1);
      }
    }
  };

  // Columns (2p, 2p+1) run side by side in the two lanes of an Eigen::Array2d:
  // the two recursions are independent, so one SIMD instruction does both and
  // the latency of each serial chain along n is hidden.
  for (int pair = n_max / 2; pair >= 0; --pair) {
    const int m = 2 * pair;
    const PairTerm* term = terms_.data() + pair_begin_[pair];
    const int count = n_max - m + 1;  // terms n = m .. n_max
    PairSums sums;
    // n = m: lane 0 seed; lane 1 (order m+1) is zero here.
    Eigen::Array2d q2(q_mm[m], 0.0);
    double nn = m + 1.0;
    Accumulate<kGradient>(term[0], q2, nn, &sums);
    if (count > 1) {
      // n = m+1: lane 0 first recursion step (b = 0), lane 1 seed.
      Eigen::Array2d q1((term[1].a[0] * t_rho) * q_mm[m], q_mm[m + 1]);
      nn += 1.0;
      Accumulate<kGradient>(term[1], q1, nn, &sums);
      // n = m+2 ..: both lanes recur (lane 1 has b = 0 at n = m+2).
      for (int k = 2; k < count; ++k) {
        const PairTerm& tk = term[k];
        const Eigen::Array2d q = (tk.a * t_rho) * q1 - (tk.b * rho2) * q2;
        q2 = q1;
        q1 = q;
        nn += 1.0;
        Accumulate<kGradient>(tk, q, nn, &sums);
      }
    }
    if (m + 1 <= n_max) {
      horner(m + 1, sums.sc[1], sums.ss[1], sums.rc[1], sums.rs[1], sums.zc[1], sums.zs[1]);
    }
    horner(m, sums.sc[0], sums.ss[0], sums.rc[0], sums.rs[0], sums.zc[0], sums.zs[0]);
  }

  // Unscale once at the end: a column sum alone may exceed the double range
  // near the poles at degree > ~1500 (it is multiplied by a tiny u^m), while
  // the scaled Horner sums stay in range.
  const double gm_r = gm_ * inv_r / scale_;
  *U_out = gm_r * h_u;
  if constexpr (kGradient) {
    const Eigen::Vector3d e(x * inv_r, y * inv_r, t);
    const Eigen::Vector3d g(h_x, h_y, h_z);
    const double dU_dr = -gm_r * inv_r * h_r;
    *a_out = dU_dr * e + (gm_r * inv_r) * (g - e.dot(g) * e);
  }
}

double SphericalHarmonicGravity::CalcPotential(const Eigen::Vector3d& p_MQ_M) const {
  double U = 0.0;
  Evaluate<false>(p_MQ_M, degree_, &U, nullptr);
  return U;
}

Eigen::Vector3d SphericalHarmonicGravity::CalcAcceleration(const Eigen::Vector3d& p_MQ_M) const {
  double U = 0.0;
  Eigen::Vector3d a;
  Evaluate<true>(p_MQ_M, degree_, &U, &a);
  return a;
}

void SphericalHarmonicGravity::CalcPotentialAndAcceleration(const Eigen::Vector3d& p_MQ_M,
                                                            double* U, Eigen::Vector3d* a) const {
  Evaluate<true>(p_MQ_M, degree_, U, a);
}

void SphericalHarmonicGravity::CalcPotentialAndAcceleration(const Eigen::Vector3d& p_MQ_M,
                                                            int max_degree, double* U,
                                                            Eigen::Vector3d* a) const {
  if (max_degree < 0 || max_degree > degree_) {
    throw std::invalid_argument(
        fmt::format("degree {} outside 0..{} of {}", max_degree, degree_, description_));
  }
  Evaluate<true>(p_MQ_M, max_degree, U, a);
}

}  // namespace trnsim

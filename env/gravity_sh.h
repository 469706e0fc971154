#pragma once
// The concrete gravity models behind MakeGravityModel: a point mass and a
// spherical-harmonic field of any degree and order.
//
// The spherical-harmonic model uses the Holmes & Featherstone (2002, J.
// Geodesy 76:279) modified forward-column recursion for the fully normalized
// functions divided by cos^m φ, a Horner sum over the order in cos φ, and a
// Pines-style Cartesian gradient: no 1/cos φ appears anywhere, so the poles
// are ordinary points, and the column seed scale (HF's 1e-280 trick) keeps
// degree >= 900 (up to ~2700) free of overflow.

#include <Eigen/Core>

#include <string>
#include <vector>

#include "env/gravity.h"
#include "env/gravity_field.h"

namespace trnsim {

class PointMassGravity final : public GravityModel {
 public:
  explicit PointMassGravity(double gm_m3ps2);
  double CalcPotential(const Eigen::Vector3d& p_MQ_M) const override;
  Eigen::Vector3d CalcAcceleration(const Eigen::Vector3d& p_MQ_M) const override;
  void CalcPotentialAndAcceleration(const Eigen::Vector3d& p_MQ_M, double* U,
                                    Eigen::Vector3d* a) const override;
  double gm() const override { return gm_; }
  int degree() const override { return 0; }
  std::string description() const override { return "point-mass"; }

 private:
  double gm_;
};

struct SphericalHarmonicOptions {
  /// Scale of the column seeds (HF 2002). 0 chooses it from the degree: 1 while
  /// no scaled value can overflow (degree <~ 1300), else down to 1e-280.
  double column_scale = 0.0;
};

class SphericalHarmonicGravity final : public GravityModel {
 public:
  /// Uses degrees (and orders) 0..degree of `field`; degree < 0 means all.
  /// Throws DataError when degree > field.degree.
  SphericalHarmonicGravity(const SphericalHarmonicCoefficients& field, int degree,
                           const SphericalHarmonicOptions& options = {});

  double CalcPotential(const Eigen::Vector3d& p_MQ_M) const override;
  Eigen::Vector3d CalcAcceleration(const Eigen::Vector3d& p_MQ_M) const override;
  void CalcPotentialAndAcceleration(const Eigen::Vector3d& p_MQ_M, double* U,
                                    Eigen::Vector3d* a) const override;
  /// The same field truncated to max_degree <= degree() on the fly (no rebuild).
  void CalcPotentialAndAcceleration(const Eigen::Vector3d& p_MQ_M, int max_degree, double* U,
                                    Eigen::Vector3d* a) const;

  double gm() const override { return gm_; }
  int degree() const override { return degree_; }
  std::string description() const override { return description_; }
  double reference_radius_m() const { return radius_; }
  double column_scale() const { return scale_; }

 private:
  // Terms at degree n of the column pair (2p, 2p+1): lane 0 order 2p, lane 1
  // order 2p+1 (both evaluated together, see gravity_sh.cpp).
  struct PairTerm {
    Eigen::Array2d a;  // recursion: Q̄nm = a t Q̄n-1,m - b Q̄n-2,m
    Eigen::Array2d b;
    Eigen::Array2d c;  // C̄nm, S̄nm
    Eigen::Array2d s;
    Eigen::Array2d ec;  // e(n,m-1) C̄n,m-1 and e(n,m-1) S̄n,m-1, with dQ̄n,m-1/dt = e Q̄nm
    Eigen::Array2d es;
  };
  template <bool kGradient>
  void Evaluate(const Eigen::Vector3d& p, int n_max, double* U, Eigen::Vector3d* a) const;

  double gm_;
  double radius_;
  int degree_;
  double scale_;
  std::string description_;
  std::vector<std::size_t> pair_begin_;  // first PairTerm (n = 2p) of pair p
  std::vector<PairTerm> terms_;          // 16-byte aligned (C++17 aligned new)
  std::vector<double> sectorial_;        // Q̄mm / Q̄m-1,m-1
};

}  // namespace trnsim

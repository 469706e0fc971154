#pragma once
// Spherical-harmonic gravity coefficients and their file readers.
//
// Coefficients are fully normalized (geodesy convention, no Condon-Shortley
// phase): P̄nm = sqrt((2 - δm0)(2n + 1)(n - m)!/(n + m)!) Pnm, so that the
// mean of P̄nm² cos² mλ over the sphere is 1. The potential is
//   U = GM/r Σn Σm (R/r)^n P̄nm(sin φ) (C̄nm cos mλ + S̄nm sin mλ),  C̄00 = 1.
//
// Readers: GMAT `.cof` (COMMENT / POTFIELD / RECOEF / END, fixed columns) and
// PDS SHADR `.tab` / `.sha` text (comma- or space-separated). A malformed line
// throws DataError naming the file and the line number. Unnormalized files
// (normalized flag 0 / SHADR normalization state 0) are converted on reading.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace trnsim {

struct SphericalHarmonicCoefficients {
  std::string name;       ///< e.g. "LP165P" or "builtin LP165P"
  std::string source;     ///< the file it came from, or "builtin"
  double gm_m3ps2 = 0.0;  ///< GM of the field
  double reference_radius_m = 0.0;
  int degree = 0;  ///< highest degree held (order <= degree)
  /// Fully normalized C̄nm, S̄nm at Index(n, m) = n(n+1)/2 + m; C[0] = 1.
  std::vector<double> C;
  std::vector<double> S;

  static constexpr std::size_t Index(int n, int m) {
    return static_cast<std::size_t>(n) * static_cast<std::size_t>(n + 1) / 2 +
           static_cast<std::size_t>(m);
  }
  double Cnm(int n, int m) const { return C[Index(n, m)]; }
  double Snm(int n, int m) const { return S[Index(n, m)]; }
  /// Sizes C and S for `degree`, all zero except C̄00 = 1.
  void Resize(int new_degree);
  /// A copy holding degrees 0..n_max only. Throws DataError when n_max > degree.
  SphericalHarmonicCoefficients Truncated(int n_max) const;
};

/// The highest degree a coefficient file may declare: the evaluator stays free
/// of overflow to about this degree (env/gravity_sh.h), and the field then
/// needs about 240 MiB. A header above it is a DataError.
inline constexpr int kMaxGravityFileDegree = 2700;

/// Parses GMAT `.cof` text; `path` names it in errors.
SphericalHarmonicCoefficients ParseCofText(std::string_view text,
                                           const std::filesystem::path& path);
/// Parses PDS SHADR text (header + `n, m, C, S[, sigmaC, sigmaS]` lines).
SphericalHarmonicCoefficients ParseShadrText(std::string_view text,
                                             const std::filesystem::path& path);
/// Reads a coefficient file: `.cof` as GMAT, `.tab` / `.sha` as SHADR; any
/// other extension is recognised by content (a POTFIELD / COMMENT line means GMAT).
SphericalHarmonicCoefficients ReadGravityCoefficients(const std::filesystem::path& path);

/// The embedded low-degree LP165P terms (see gravity_builtin.cpp): degree
/// kBuiltinGravityDegree, GM = 4.902801056e12 m^3/s^2, R = 1738 km.
inline constexpr int kBuiltinGravityDegree = 8;
const SphericalHarmonicCoefficients& BuiltinLp165pCoefficients();

/// Normalization factor N_nm with P̄nm = N_nm Pnm (for unnormalized files).
double NormalizationFactor(int n, int m);

}  // namespace trnsim

#pragma once
// Helpers shared by the tests.

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

namespace trnsim::testing {

/// Compares two matrices elementwise to an absolute tolerance.
template <typename A, typename B>
[[nodiscard]] ::testing::AssertionResult CompareMatrices(const Eigen::MatrixBase<A>& a,
                                                         const Eigen::MatrixBase<B>& b,
                                                         double tolerance) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << "size mismatch";
  }
  const double err = (a - b).cwiseAbs().maxCoeff();
  if (err <= tolerance) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "max |a-b| = " << err << " > " << tolerance << "\na =\n"
                                       << a << "\nb =\n"
                                       << b;
}

/// Pearson correlation (normalised cross-correlation) of two equally long samples.
double CalcCorrelation(const std::vector<double>& a, const std::vector<double>& b);

/// ../shared/data (absolute).
std::filesystem::path SharedDataDir();
/// The repository root (absolute).
std::filesystem::path SourceDir();
/// A fresh, empty temporary folder for this test (under the system temp dir),
/// removed when the test ends without failing (a suite's or the program's own
/// when the program passes); TRNSIM_KEEP_TEST_OUTPUT=1 keeps them all.
std::filesystem::path MakeTempDir(const std::string& name);
/// A fresh, empty temporary folder shared by the tests of this process (named
/// with its pid, since CTest may run a file's tests in parallel processes),
/// removed when the program passes.
std::filesystem::path MakeProgramTempDir(const std::string& name);

/// Result of running the trnsim CLI.
struct CliResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};
/// Runs `trnsim ARGS` through the shell and captures its output.
CliResult RunCli(const std::string& args);

}  // namespace trnsim::testing

/// Skips the test when ../shared/data/moon/FILE is absent.
#define TRNSIM_REQUIRE_SHARED_DATA(file)                                                       \
  do {                                                                                         \
    if (!std::filesystem::exists(::trnsim::testing::SharedDataDir() / "moon" / (file))) {      \
      GTEST_SKIP() << "shared data " << (::trnsim::testing::SharedDataDir() / "moon" / (file)) \
                   << " is absent; this test needs ../shared/data/moon";                       \
    }                                                                                          \
  } while (0)

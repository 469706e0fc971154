#include "core/output.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/errors.h"

namespace trnsim {
namespace {

TEST(ParseCsvNumber, ReadsNumbersAndNonFiniteValues) {
  EXPECT_EQ(ParseCsvNumber("a.csv", 2, "t_s", "12.5"), 12.5);
  EXPECT_EQ(ParseCsvNumber("a.csv", 2, "t_s", "-3e2"), -300.0);
  EXPECT_TRUE(std::isnan(ParseCsvNumber("a.csv", 2, "t_s", "nan")));
}

TEST(ParseCsvNumber, MalformedTextIsADataErrorNamingPathLineAndColumn) {
  for (const std::string bad : {"", "abc", "1.5x", "1,5"}) {
    try {
      (void)ParseCsvNumber("run/trajectory.csv", 7, "east_m", bad);
      ADD_FAILURE() << "no error for '" << bad << "'";
    } catch (const DataError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("run/trajectory.csv"), std::string::npos) << what;
      EXPECT_NE(what.find("line 7"), std::string::npos) << what;
      EXPECT_NE(what.find("east_m"), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace trnsim

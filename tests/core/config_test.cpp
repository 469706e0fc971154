#include "core/config.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/errors.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

struct Example {
  double rate_hz = 5.0;
  int count = 3;
  std::string name = "alt";
  bool enabled = true;
  double angle_rad = 0.0;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

Example LoadExample(const ConfigNode& root) {
  Example e;
  const ConfigNode n = root.Child("sensor");
  n.Read("rate_hz", &e.rate_hz);
  n.Read("count", &e.count);
  n.Read("name", &e.name);
  n.Read("enabled", &e.enabled);
  n.ReadDegrees("angle_deg", &e.angle_rad);
  n.Read("offset_m", &e.offset);
  n.CheckRange("rate_hz", e.rate_hz, 0.0, 1000.0, true);
  n.Finish();
  root.Finish();
  return e;
}

std::string MessageOf(const std::string& yaml) {
  try {
    LoadExample(ConfigNode::LoadString(yaml, "test.yaml"));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, ReadsValuesAndKeepsDefaults) {
  const Example e = LoadExample(ConfigNode::LoadString(
      "sensor:\n  rate_hz: 10\n  angle_deg: 90\n  offset_m: [1, 2, 3]\n", "test.yaml"));
  EXPECT_DOUBLE_EQ(e.rate_hz, 10.0);
  EXPECT_EQ(e.count, 3);
  EXPECT_EQ(e.name, "alt");
  EXPECT_NEAR(e.angle_rad, 1.5707963267948966, 1e-15);
  EXPECT_DOUBLE_EQ(e.offset.z(), 3.0);
}

TEST(Config, UnknownKeyNamesFileLineAndKey) {
  const std::string msg = MessageOf("sensor:\n  rate_hz: 10\n  rat_hz: 5\n");
  EXPECT_EQ(msg, "test.yaml:3: key 'sensor.rat_hz': unknown key (check its spelling)");
}

TEST(Config, UnknownTopLevelKey) {
  const std::string msg = MessageOf("sensor: {}\nextra: 1\n");
  EXPECT_NE(msg.find("test.yaml:2: key 'extra'"), std::string::npos) << msg;
}

TEST(Config, WrongTypeNamesKeyAndValue) {
  const std::string msg = MessageOf("sensor:\n  count: three\n");
  EXPECT_EQ(msg, "test.yaml:2: key 'sensor.count': expected an integer, got 'three'");
  const std::string msg2 = MessageOf("sensor:\n  offset_m: [1, 2]\n");
  EXPECT_NE(msg2.find("expected a list of 3 numbers"), std::string::npos) << msg2;
}

TEST(Config, OutOfRangeNamesKey) {
  const std::string msg = MessageOf("sensor:\n  rate_hz: -1\n");
  EXPECT_NE(msg.find("test.yaml:2: key 'sensor.rate_hz': value -1 is out of range"),
            std::string::npos)
      << msg;
}

TEST(Config, MissingFileIsConfigError) {
  try {
    ConfigNode::LoadFile("/nonexistent/scenario.yaml");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scenario.yaml"), std::string::npos);
  }
}

TEST(Config, SyntaxErrorHasLine) {
  try {
    ConfigNode::LoadString("a: 1\nb: [1, 2\n", "bad.yaml");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_GT(e.line(), 0);
  }
}

TEST(Config, RequiredKeyMissing) {
  const ConfigNode n = ConfigNode::LoadString("a: 1\n", "r.yaml");
  double x = 0;
  EXPECT_THROW(n.ReadRequired("mass_kg", &x), ConfigError);
}

TEST(Config, PathsResolveRelativeToFile) {
  const auto dir = testing::MakeTempDir("cfg");
  {
    std::ofstream f(dir / "s.yaml");
    f << "dem: ../data/x.tif\n";
  }
  const ConfigNode n = ConfigNode::LoadFile(dir / "s.yaml");
  std::filesystem::path p;
  n.ReadPath("dem", &p);
  EXPECT_EQ(p, (dir / "../data/x.tif").lexically_normal());
}

TEST(Config, RelativeBaseFolderGivesAbsolutePaths) {
  const ConfigNode n = ConfigNode::LoadString("dem: x.tif\n", "s.yaml", "some/folder");
  std::filesystem::path p;
  n.ReadPath("dem", &p);
  EXPECT_TRUE(p.is_absolute()) << p;
  EXPECT_EQ(p, std::filesystem::absolute("some/folder/x.tif").lexically_normal());
}

TEST(Config, FailWithADottedKeyNamesTheNestedKeysLine) {
  const ConfigNode n =
      ConfigNode::LoadString("name: cam\nmesh:\n  tile_quads: 48\n  half_width_m: 9\n", "c.yaml");
  try {
    n.Fail("mesh.half_width_m", "too wide");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.key(), "mesh.half_width_m");
    EXPECT_EQ(e.message(), "too wide");
    EXPECT_EQ(std::string(e.what()), "c.yaml:4: key 'mesh.half_width_m': too wide");
  }
}

TEST(Config, DumpResolvingFilePathsMakesExistingFilesAbsolute) {
  const auto dir = testing::MakeTempDir("config_dump_paths");
  { std::ofstream(dir / "lidar.yaml") << "rate_hz: 1\n"; }
  const ConfigNode n = ConfigNode::LoadString(
      "lidar: {type: flash_lidar, sensor: lidar.yaml, pointing: nadir}\n", "s.yaml", dir);
  const std::string text = n.DumpResolvingFilePaths();
  EXPECT_NE(text.find((dir / "lidar.yaml").lexically_normal().string()), std::string::npos) << text;
  EXPECT_NE(text.find("pointing: nadir"), std::string::npos) << text;
}

}  // namespace
}  // namespace trnsim

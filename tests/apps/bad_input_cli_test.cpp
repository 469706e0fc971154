// Bad input across every reader: each row of docs/robustness.md names a case
// below by its id; the case writes its bad input into a fresh folder and runs
// a trnsim command (or, for readers no command uses yet, the library reader).
// The test checks that the user sees exactly the row's one-line error and
// exit code, and that every row has a case and every case a row.
// TRNSIM_PRINT_ROBUSTNESS=1 prints the rows as they are now (to update the doc).

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/output.h"
#include "env/dem.h"
#include "env/geo_raster.h"
#include "render/image_io.h"
#include "sensors/point_cloud_io.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

struct Case {
  std::string id;
  std::string input;  // what is wrong, for the doc table
  std::function<void(const fs::path& dir)> setup;
  std::string command;  // bash, run in the folder; {trnsim} runs the CLI quietly
  std::function<void(const fs::path& dir)> library;  // instead of a command
};

constexpr const char* kCof =
    "COMMENT   1\n"
    "a tiny field\n"
    "POTFIELD  3  3  0 4.90280105600000e+12 1.73800000000000e+06 1.00000000000000e+00\n"
    "RECOEF    2  0   -9.08901807506000e-05\n"
    "RECOEF    2  2    3.46354993722000e-05 1.67294905383000e-08\n"
    "RECOEF    3  3    1.22860589447000e-05-1.78544808164000e-06\n"
    "END\n";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

fs::path Src() { return testing::SourceDir(); }

// A frame.json of `trnsim lidar` reduced to the sensor pose.
constexpr const char* kFrameJson =
    "{\"X_MS\": {\"R\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], \"p_m\": [1737400, 0, 0]}}\n";

// The nominal scenario with edits, as DIR/s.yaml (vehicle path absolute).
std::function<void(const fs::path&)> Scenario(
    std::vector<std::pair<std::string, std::string>> edits) {
  return [edits](const fs::path& dir) {
    std::string text = ReadTextFile(Src() / "data/scenarios/nominal_lsam.yaml");
    text = Replace(text, "../vehicles/lsam.yaml", (Src() / "data/vehicles/lsam.yaml").string());
    for (const auto& [from, to] : edits) text = Replace(text, from, to);
    WriteFileAtomically(dir / "s.yaml", text);
  };
}

// A vehicle copy with one edit, as DIR/v.yaml, and the scenario using it.
std::function<void(const fs::path&)> Vehicle(const std::string& from, const std::string& to) {
  return [from, to](const fs::path& dir) {
    WriteFileAtomically(dir / "v.yaml",
                        Replace(ReadTextFile(Src() / "data/vehicles/lsam.yaml"), from, to));
    Scenario({{(Src() / "data/vehicles/lsam.yaml").string(), (dir / "v.yaml").string()}})(dir);
  };
}

// A VRT raster (GDAL's XML description, no pixel data: every post reads 0).
std::string Vrt(int cols, int rows, const std::string& srs, const std::string& geotransform,
                const std::string& band_extra = "") {
  std::ostringstream s;
  s << "<VRTDataset rasterXSize=\"" << cols << "\" rasterYSize=\"" << rows << "\">\n"
    << "  <SRS>" << srs << "</SRS>\n  <GeoTransform>" << geotransform << "</GeoTransform>\n"
    << "  <VRTRasterBand dataType=\"Float32\" band=\"1\">" << band_extra << "</VRTRasterBand>\n"
    << "</VRTDataset>\n";
  return s.str();
}
constexpr const char* kMoonGeog =
    "GEOGCS[&quot;Moon&quot;,DATUM[&quot;Moon&quot;,SPHEROID[&quot;Moon&quot;,1737400,0]],"
    "PRIMEM[&quot;Reference_Meridian&quot;,0],UNIT[&quot;degree&quot;,0.0174532925199433]]";
constexpr const char* kMoonPolar =
    "PROJCS[&quot;Moon polar&quot;,GEOGCS[&quot;Moon&quot;,DATUM[&quot;Moon&quot;,SPHEROID[&quot;"
    "Moon&quot;,1737400,0]],PRIMEM[&quot;Reference_Meridian&quot;,0],UNIT[&quot;degree&quot;,"
    "0.0174532925199433]],PROJECTION[&quot;Polar_Stereographic&quot;],PARAMETER[&quot;"
    "latitude_of_origin&quot;,-90],PARAMETER[&quot;central_meridian&quot;,0],PARAMETER[&quot;"
    "scale_factor&quot;,1],PARAMETER[&quot;false_easting&quot;,0],PARAMETER[&quot;"
    "false_northing&quot;,0],UNIT[&quot;metre&quot;,1]]";

// A small flat DEM at lon 100..101 deg (off the nominal site), as DIR/small.vrt.
void SmallDem(const fs::path& dir) {
  WriteFileAtomically(dir / "small.vrt", Vrt(8, 8, kMoonGeog, "100, 0.125, 0, 1, 0, -0.125"));
}

std::function<void(const fs::path&)> File(const std::string& name, const std::string& text) {
  return [name, text](const fs::path& dir) { WriteFileAtomically(dir / name, text); };
}

std::string Points(int n) {
  std::string s = "name,x_m,y_m,z_m,N\n";
  for (int i = 0; i < n; ++i) s += "p" + std::to_string(i) + ",1800000,1000,2000,8\n";
  return s;
}

// An 8-bit RGB PNG of 2 x 1 pixels (what a photo editor writes), by hand.
void RgbPng(const fs::path& path) {
  const std::string cmd =
      "/usr/bin/python3 -c \"import zlib,struct,sys\n"
      "def c(t,d): return struct.pack('>I',len(d))+t+d+struct.pack('>I',zlib.crc32(t+d))\n"
      "raw=b'\\\\x00'+bytes([255,0,0,0,255,0])\n"
      "sys.stdout.buffer.write(b'\\\\x89PNG\\\\r\\\\n\\\\x1a\\\\n'+c(b'IHDR',struct.pack('>IIBBBBB'"
      ",2,1,8,2,0,0,0))"
      "+c(b'IDAT',zlib.compress(raw))+c(b'IEND',b''))\" > '" +
      path.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

std::vector<Case> Cases() {
  const std::string cof = kCof;
  const std::string run = "{trnsim} run s.yaml --out out --no-plots";
  const std::string query = "{trnsim} terrain query ";
  std::vector<Case> c = {
      // --- gravity files and trnsim gravity ---
      {"gravity-truncated",
       "gravity .cof cut short (no END line)",
       File("g.cof", cof.substr(0, cof.find("RECOEF    3"))),
       "{trnsim} gravity --model g.cof --lat 0 --lon 0 --alt 1000",
       {}},
      {"gravity-nan",
       "a NaN coefficient in a .cof",
       File("g.cof", Replace(cof, "-9.08901807506000e-05", "nan                  ")),
       "{trnsim} gravity --model g.cof --lat 0 --lon 0 --alt 1000",
       {}},
      {"gravity-degree-above",
       "--degree above the file's degree",
       File("g.cof", cof),
       "{trnsim} gravity --model g.cof --degree 10 --lat 0 --lon 0 --alt 1000",
       {}},
      {"gravity-tab-huge-degree",
       "SHADR header declaring degree 100000",
       File("g.tab", "1738.0, 4902.8, 0.0, 100000, 100000, 1, 0.0, 0.0\n"),
       "{trnsim} gravity --model g.tab --lat 0 --lon 0 --alt 1000",
       {}},
      {"gravity-tab-normalization",
       "SHADR normalization state 2",
       File("g.tab", "1738.0, 4902.8, 0.0, 2, 2, 2, 0.0, 0.0\n"),
       "{trnsim} gravity --model g.tab --lat 0 --lon 0 --alt 1000",
       {}},
      {"gravity-missing",
       "gravity file that does not exist",
       {},
       "{trnsim} gravity --model none.cof --lat 0 --lon 0 --alt 1000",
       {}},
      {"gravity-lat",
       "latitude outside [-90, 90]",
       {},
       "{trnsim} gravity --lat 100 --lon 0 --alt 0",
       {}},
      {"points-bad-number",
       "points CSV with a word for a coordinate",
       File("p.csv", "name,x_m,y_m,z_m,N\np,abc,0,0,2\n"),
       "{trnsim} gravity --points p.csv",
       {}},
      {"points-missing-column",
       "points CSV without the N column",
       File("p.csv", "name,x_m,y_m,z_m\np,1800000,0,0\n"),
       "{trnsim} gravity --points p.csv",
       {}},
      {"points-degree-above",
       "points CSV asking degree 20 of the 8x8 builtin field",
       File("p.csv", "name,x_m,y_m,z_m,N\np,1800000,0,0,20\n"),
       "{trnsim} gravity --points p.csv",
       {}},
      {"points-short-row",
       "points CSV row with a missing field",
       File("p.csv", "name,x_m,y_m,z_m,N\np,1800000,0,0\n"),
       "{trnsim} gravity --points p.csv",
       {}},
      {"full-disk",
       "output file system full (a write limit of 1 KiB: writes fail)",
       File("p.csv", Points(40)),
       "trap '' XFSZ; ulimit -f 1; {trnsim} gravity --points p.csv --out big.csv",
       {}},
      // --- DEMs and trnsim terrain ---
      {"dem-missing", "DEM that does not exist", {}, query + "none.tif --lat 0 --lon 0", {}},
      {"dem-not-raster",
       "DEM that is a text file",
       File("d.tif", "not a raster\n"),
       query + "d.tif --lat 0 --lon 0",
       {}},
      {"dem-all-nodata",
       "DEM whose every post is no-data",
       File("d.vrt", Vrt(4, 4, kMoonGeog, "0, 1, 0, 2, 0, -1", "<NoDataValue>0</NoDataValue>")),
       query + "d.vrt --lat 0 --lon 1",
       {}},
      {"dem-projected",
       "DEM in a polar stereographic (projected) CRS",
       File("d.vrt", Vrt(4, 4, kMoonPolar, "-2000, 1000, 0, 2000, 0, -1000")),
       query + "d.vrt --lat -89.9 --lon 0",
       {}},
      {"dem-rotated",
       "DEM with a rotated geotransform",
       File("d.vrt", Vrt(4, 4, kMoonGeog, "0, 1, 0.1, 2, 0, -1")),
       query + "d.vrt --lat 0 --lon 1",
       {}},
      {"dem-huge",
       "DEM header of 10^6 x 10^6 posts",
       File("d.vrt", Vrt(1000000, 1000000, kMoonGeog, "0, 0.00036, 0, 90, 0, -0.00018")),
       query + "d.vrt --lat 0 --lon 1",
       {}},
      {"dem-beyond-pole",
       "DEM whose rows run past the north pole",
       File("d.vrt", Vrt(4, 4, kMoonGeog, "0, 1, 0, 92, 0, -1")),
       query + "d.vrt --lat 89 --lon 1",
       {}},
      {"dem-truncated",
       "DEM GeoTIFF cut short, as a broken download is",
       [](const fs::path& dir) {
         GeoRaster r(MakeLocalGrid(0.0, 0.0, 3200.0, 3200.0, 100.0));
         r.Update();
         WriteDem(r, dir / "d.tif");
         const std::string b = ReadTextFile(dir / "d.tif");
         WriteFileAtomically(dir / "d.tif", b.substr(0, b.size() - 1000));
       },
       query + "d.tif --lat 0 --lon 0",
       {}},
      {"dem-off-point", "query outside the DEM", SmallDem, query + "small.vrt --lat 0 --lon 0", {}},
      // --- scenarios and trnsim run ---
      {"scenario-missing", "scenario file that does not exist", {}, run, {}},
      {"yaml-syntax",
       "YAML syntax error (unclosed brace)",
       Scenario({{"lon_deg: 23.5}", "lon_deg: 23.5"}}),
       run,
       {}},
      {"yaml-typo",
       "YAML typo in a key (sed for seed)",
       Scenario({{"seed: 1", "sed: 1"}}),
       run,
       {}},
      {"yaml-type",
       "a word where a number belongs",
       Scenario({{"lat_deg: 0.0", "lat_deg: zero"}}),
       run,
       {}},
      {"negative-seed", "negative seed", Scenario({{"seed: 1", "seed: -1"}}), run, {}},
      {"negative-rate",
       "negative sensor rate",
       Scenario({{"altimeter: {rate_hz: 5}", "altimeter: {rate_hz: -5}"}}),
       run,
       {}},
      {"output-rate",
       "output rate 0",
       Scenario({{"output: {rate_hz: 1", "output: {rate_hz: 0"}}),
       run,
       {}},
      {"zero-mass", "vehicle of zero mass", Vehicle("mass_kg: 42284", "mass_kg: 0"), run, {}},
      {"throttle-above-1",
       "vehicle throttle_max above 1",
       Vehicle("throttle_max: 1.0", "throttle_max: 1.5"),
       run,
       {}},
      {"targeting-throttle",
       "targeting peak throttle above 1",
       Scenario({{"peak_throttle: 0.99", "peak_throttle: 1.2"}}),
       run,
       {}},
      {"empty-sensors",
       "empty sensor list",
       Scenario({{"  altimeter: {rate_hz: 5}\n  velocimeter: {rate_hz: 5}\n", ""},
                 {"sensors:\n", "sensors: {}\n"}}),
       run,
       {}},
      {"unknown-sensor",
       "sensor of an unknown type",
       Scenario({{"velocimeter: {rate_hz: 5}", "radar: {rate_hz: 5}"}}),
       run,
       {}},
      {"sensor-at-sky",
       "laser altimeter mounted looking up (+z_B)",
       [](const fs::path& dir) {
         WriteFileAtomically(dir / "la.yaml",
                             Replace(ReadTextFile(Src() / "data/sensors/laser_altimeter.yaml"),
                                     "rpy_deg: [180, 0, 0]", "rpy_deg: [0, 0, 0]"));
         Scenario({{"velocimeter: {rate_hz: 5}",
                    "velocimeter: {rate_hz: 5}\n  la: {type: laser_altimeter, sensor: " +
                        (dir / "la.yaml").string() + "}"}})(dir);
       },
       run,
       {}},
      {"vehicle-missing",
       "vehicle file that does not exist",
       Scenario({{(Src() / "data/vehicles/lsam.yaml").string(), "none.yaml"}}),
       run,
       {}},
      {"scenario-gravity-missing",
       "scenario's gravity file does not exist",
       Scenario({{"gravity: {model: builtin}", "gravity: {model: none.cof}"}}),
       run,
       {}},
      {"site-latitude",
       "site latitude 95 deg",
       Scenario({{"lat_deg: 0.0", "lat_deg: 95.0"}}),
       run,
       {}},
      {"orbit-too-low",
       "orbit altitude below PDI's",
       Scenario({{"altitude_m: 100000", "altitude_m: 19000"}}),
       run,
       {}},
      {"dem-off-site",
       "terrain DEM that does not cover the site",
       [](const fs::path& dir) {
         SmallDem(dir);
         Scenario({{"base: ellipsoid", "base: {dem: " + (dir / "small.vrt").string() + "}"}})(dir);
       },
       run,
       {}},
      {"unreachable-site",
       "divert to a site 200 km away, off the terrain DEM",
       [](const fs::path& dir) {
         SmallDem(dir);
         Scenario({{"base: ellipsoid", "base: {dem: " + (dir / "small.vrt").string() + "}"},
                   {"lat_deg: 0.0", "lat_deg: 0.5"},
                   {"lon_deg: 23.5", "lon_deg: 100.5"},
                   {"output: {", "divert: {at_height_m: 500, site_en_m: [0, 200000]}\noutput: {"}})(
             dir);
       },
       run,
       {}},
      {"huge-terrain-layer",
       "procedural layer of 200 km at 1 cm",
       Scenario(
           {{"resolution_m: 30", "resolution_m: 0.01"}, {"[24000, 24000]", "[200000, 200000]"}}),
       run,
       {}},
      {"output-unwritable",
       "output folder under a regular file",
       [](const fs::path& dir) {
         Scenario({})(dir);
         WriteFileAtomically(dir / "file", "x");
       },
       "{trnsim} run s.yaml --out file/out --no-plots",
       {}},
      // --- sensors: camera and LIDAR sizes ---
      {"camera-huge",
       "camera of 100000 x 100000 pixels",
       [](const fs::path& dir) {
         SmallDem(dir);
         WriteFileAtomically(dir / "cam.yaml", "width: 100000\nheight: 100000\nfov_deg: 30\n");
       },
       "{trnsim} render --dem small.vrt --pose '0 0 1000 0 0 0' --camera cam.yaml --out r",
       {}},
      {"lidar-huge",
       "flash LIDAR of 100000 x 100000 beams",
       [](const fs::path& dir) {
         SmallDem(dir);
         WriteFileAtomically(dir / "l.yaml",
                             Replace(ReadTextFile(Src() / "data/sensors/flash_lidar.yaml"),
                                     "resolution: [128, 128]", "resolution: [100000, 100000]"));
       },
       "{trnsim} lidar --dem small.vrt --pose '0 0 100 0 0 0' --sensor l.yaml --out r",
       {}},
      // --- trnsim hda: frame folders ---
      {"hda-no-frame-json",
       "HDA frame folder without frame.json",
       [](const fs::path& dir) { fs::create_directories(dir / "f"); },
       "{trnsim} hda --frames f --vehicle lsam --out o",
       {}},
      {"hda-no-cloud",
       "HDA frame folder without its point cloud",
       File("frame.json", kFrameJson),
       "{trnsim} hda --frames . --vehicle lsam --out o",
       {}},
      {"hda-bad-frame-json",
       "HDA frame.json without the sensor pose",
       [](const fs::path& dir) {
         File("frame.json", "{}")(dir);
         WritePcd(dir / "cloud_M.pcd", {Eigen::Vector3d(1, 2, 3)}, {}, false);
       },
       "{trnsim} hda --frames . --vehicle lsam --out o",
       {}},
      {"hda-frame-not-rotation",
       "HDA frame.json whose sensor attitude is not a rotation (scaled by 2)",
       [](const fs::path& dir) {
         File("frame.json",
              "{\"X_MS\": {\"R\": [[2, 0, 0], [0, 2, 0], [0, 0, 2]], \"p_m\": [1737400, 0, "
              "0]}}\n")(dir);
         WritePcd(dir / "cloud_M.pcd", {Eigen::Vector3d(1, 2, 3)}, {}, false);
       },
       "{trnsim} hda --frames . --vehicle lsam --out o",
       {}},
      {"hda-corrupt-pcd",
       "HDA frame whose PCD declares SIZE 2 for a float",
       [](const fs::path& dir) {
         File("frame.json", kFrameJson)(dir);
         File("cloud_M.pcd", "FIELDS x\nSIZE 2\nTYPE F\nCOUNT 1\nPOINTS 1\nDATA binary\nab")(dir);
       },
       "{trnsim} hda --frames . --vehicle lsam --out o",
       {}},
      {"hda-unknown-vehicle",
       "HDA for a vehicle that is neither shipped nor a file",
       {},
       "{trnsim} hda --frames . --vehicle rover --out o",
       {}},
      // --- trnsim trn ---
      {"trn-image-tiny",
       "TRN image smaller than a template",
       [](const fs::path& dir) { RgbPng(dir / "i.png"); },
       "{trnsim} trn register --map i.png --image i.png",
       {}},
      {"trn-image-garbage",
       "TRN map that is not an image",
       File("m.png", "garbage\n"),
       "{trnsim} trn register --map m.png --image m.png",
       {}},
      {"trn-image-truncated",
       "TRN image cut short after the PNG signature",
       File("i.png", std::string("\x89PNG\r\n\x1a\n", 8)),
       "{trnsim} trn register --map i.png --image i.png",
       {}},
      {"trn-image-huge",
       "TRN image whose header declares 100000 x 100000 pixels",
       File("i.pgm", "P5\n100000 100000\n255\n" + std::string(64, '\0')),
       "{trnsim} trn register --map i.pgm --image i.pgm",
       {}},
      {"trn-map-bad-gsd",
       "TRN map folder whose map.json has a negative pixel size",
       File("map.json",
            "{\"frame\": {\"center_lat_deg\": 0, \"center_lon_deg\": 0}, \"size_m\": [1200, "
            "1200], \"gsd_m\": -12, \"sun\": {\"azimuth_deg\": 90, \"elevation_deg\": 20, "
            "\"shadows\": true}, \"photometry\": {\"model\": \"lunar_lambert\", \"albedo\": "
            "0.12, \"ambient\": 0}}\n"),
       "{trnsim} trn fix --map . --image map.json --frame map.json",
       {}},
      {"trn-frame-not-rotation",
       "TRN frame sidecar whose camera attitude is a reflection",
       [](const fs::path& dir) {
         SmallDem(dir);
         File("f.json",
              "{\"X_MC\": {\"R\": [[1, 0, 0], [0, 1, 0], [0, 0, -1]], \"p_m\": [0, 0, 1738000]}, "
              "\"intrinsics\": {\"width\": 64, \"height\": 64, \"fx\": 64, \"fy\": 64, "
              "\"cx\": 32, \"cy\": 32}, \"landing_frame\": {\"lat_deg\": 0.5, "
              "\"lon_deg\": 100.5}}\n")(dir);
       },
       "{trnsim} trn map --terrain small.vrt --center 0.5,100.5 --size-m 2000,2000 --gsd-m 100 "
       "--out m > /dev/null && {trnsim} trn fix --map m --image f.json --frame f.json",
       {}},
      // --- readers no command uses yet (library: the DataError's text) ---
      {"pcd-truncated", "PCD whose data is cut short",
       [](const fs::path& dir) {
         WritePcd(dir / "c.pcd", {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(4, 5, 6)}, {}, false);
         const std::string b = ReadTextFile(dir / "c.pcd");
         WriteFileAtomically(dir / "c.pcd", b.substr(0, b.size() - 5));
       },
       "", [](const fs::path& dir) { (void)ReadPcd(dir / "c.pcd"); }},
      {"pcd-bad-size", "PCD declaring SIZE 2 for a float",
       File("c.pcd", "FIELDS x\nSIZE 2\nTYPE F\nCOUNT 1\nPOINTS 1\nDATA binary\nab"), "",
       [](const fs::path& dir) { (void)ReadPcd(dir / "c.pcd"); }},
      {"ply-ascii", "PLY in ASCII", File("c.ply", "ply\nformat ascii 1.0\nelement vertex 0\n"), "",
       [](const fs::path& dir) { (void)ReadPly(dir / "c.ply"); }},
      {"png-rgb", "PNG of the wrong depth (8-bit RGB for a grey image)",
       [](const fs::path& dir) { RgbPng(dir / "i.png"); }, "",
       [](const fs::path& dir) { (void)ReadGrayImage(dir / "i.png"); }},
  };
  return c;
}

struct Outcome {
  int exit_code = -1;
  std::string line;  // the output's last line, $DIR for the folder, $SRC for the source
};

std::string Anonymize(std::string s, const fs::path& dir) {
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{dir.string(), "$DIR"}, {Src().string(), "$SRC"}}) {
    for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p)) {
      s.replace(p, from.size(), to);
    }
  }
  return s;
}

Outcome RunCase(const Case& c) {
  const fs::path dir = testing::MakeTempDir("bad_" + c.id);
  if (c.setup) c.setup(dir);
  Outcome o;
  if (c.library) {
    try {
      c.library(dir);
      o.exit_code = 0;
    } catch (const DataError& e) {
      o.exit_code = 2;
      o.line = Anonymize(e.what(), dir);
    } catch (const std::exception& e) {
      o.exit_code = 1;
      o.line = Anonymize(e.what(), dir);
    }
    return o;
  }
  std::string cmd = c.command;
  const std::string cli = std::string("'") + TRNSIM_CLI_PATH + "' --log-level off";
  for (size_t p = cmd.find("{trnsim}"); p != std::string::npos; p = cmd.find("{trnsim}")) {
    cmd.replace(p, 8, cli);
  }
  const std::string script = dir / "case.sh";
  WriteFileAtomically(
      script, "cd '" + dir.string() + "'\nexport TRNSIM_MEMORY_LIMIT_MB=4096\n" + cmd + "\n");
  FILE* pipe = popen(("bash '" + script + "' 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  for (size_t n; pipe && (n = fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  const int status = pipe ? pclose(pipe) : -1;
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  while (!out.empty() && out.back() == '\n') out.pop_back();
  o.line =
      Anonymize(out.substr(out.rfind('\n') == std::string::npos ? 0 : out.rfind('\n') + 1), dir);
  EXPECT_EQ(out.find('\n'), std::string::npos) << c.id << ": more than one line:\n" << out;
  return o;
}

struct DocRow {
  std::string input;
  int exit_code = -1;
  std::string message;
};

// Rows "| `id` | input | exit | `message` |" of docs/robustness.md.
std::map<std::string, DocRow> ReadDocRows() {
  std::map<std::string, DocRow> rows;
  std::istringstream in(ReadTextFile(Src() / "docs/robustness.md"));
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    size_t start = 1;
    for (size_t bar; (bar = line.find(" | ", start)) != std::string::npos; start = bar + 3) {
      cells.push_back(line.substr(start, bar - start));
    }
    cells.push_back(line.substr(start, line.size() - start - 2));  // before the closing " |"
    if (cells.size() != 4) continue;
    auto unquote = [](std::string s) {
      while (!s.empty() && s.front() == ' ') s.erase(0, 1);
      if (s.size() >= 2 && s.front() == '`' && s.back() == '`') s = s.substr(1, s.size() - 2);
      return s;
    };
    rows[unquote(cells[0])] = {cells[1], std::atoi(cells[2].c_str()), unquote(cells[3])};
  }
  return rows;
}

TEST(BadInput, EveryDocumentedRowGivesItsErrorAndExitCode) {
  const std::vector<Case> cases = Cases();
  const std::map<std::string, DocRow> doc = ReadDocRows();
  const bool print = std::getenv("TRNSIM_PRINT_ROBUSTNESS") != nullptr;
  EXPECT_GE(doc.size(), 30u);
  for (const Case& c : cases) {
    const Outcome o = RunCase(c);
    if (print) {
      std::printf("| `%s` | %s | %d | `%s` |\n", c.id.c_str(), c.input.c_str(), o.exit_code,
                  o.line.c_str());
    }
    EXPECT_EQ(o.exit_code, 2) << c.id << ": " << o.line;  // bad input, never a crash
    const auto it = doc.find(c.id);
    if (it == doc.end()) {
      ADD_FAILURE() << "docs/robustness.md has no row `" << c.id << "`";
      continue;
    }
    EXPECT_EQ(o.exit_code, it->second.exit_code) << c.id;
    EXPECT_EQ(o.line, it->second.message) << c.id;
  }
  for (const auto& [id, row] : doc) {
    bool found = false;
    for (const Case& c : cases) found = found || c.id == id;
    EXPECT_TRUE(found) << "docs/robustness.md row `" << id << "` has no case in this test";
  }
}

}  // namespace
}  // namespace trnsim

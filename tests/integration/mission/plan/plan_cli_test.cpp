// `forager plan` as a user runs it: the built executable on a real map_server map, a real
// grey-level scan image and generated GeoJSON / WKT polygons; the three output files, the
// checked coverage in the metrics, and the exit codes of usage errors and unreadable maps.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "tests/integration/mission/forager_process.hpp"

namespace {

namespace fs = std::filesystem;

using Result = forager::testing::ForagerResult;

Result RunPlan(const std::string& arguments) {
    return forager::testing::RunForager("plan " + arguments);
}

fs::path FreshDir(const std::string& name) {
    return forager::testing::FreshTempDir("plan-cli", name);
}

std::string ReadFile(const fs::path& path) { return forager::testing::ReadWholeFile(path); }

void WriteFile(const fs::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

// A number member of the flat metrics JSON; NaN when absent.
double Metric(const std::string& json, const std::string& key) {
    const std::regex re("\"" + key + "\":\\s*(-?[0-9.eE+-]+)");
    std::smatch m;
    if (!std::regex_search(json, m, re)) return std::nan("");
    return std::stod(m[1].str());
}

std::string Quoted(const fs::path& p) { return "'" + p.string() + "'"; }

// The outputs of a successful run: all three files, a FeatureCollection with a path, and the
// checked coverage. Returns the metrics text.
std::string ExpectPlanned(const Result& r, const fs::path& out) {
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_TRUE(fs::exists(out / "plan.png"));
    EXPECT_GT(fs::exists(out / "plan.png") ? fs::file_size(out / "plan.png") : 0u, 100u);
    const std::string geojson = ReadFile(out / "plan.geojson");
    EXPECT_NE(geojson.find("\"FeatureCollection\""), std::string::npos);
    EXPECT_NE(geojson.find("\"LineString\""), std::string::npos);
    const std::string metrics = ReadFile(out / "plan-metrics.json");
    EXPECT_GE(Metric(metrics, "coverage_pct"), 99.5) << metrics;
    EXPECT_GT(Metric(metrics, "path_m"), Metric(metrics, "lower_bound_m") * 0.99) << metrics;
    EXPECT_GE(Metric(metrics, "sectors"), 1.0);
    return metrics;
}

// A 60 m x 40 m field with a 10 m x 6 m obstacle, in metres.
const char* kFieldGeoJson = R"({"type":"FeatureCollection","units":"m","features":[
  {"type":"Feature","properties":{"name":"test field"},"geometry":{"type":"Polygon",
   "coordinates":[[[0,0],[60,0],[60,40],[0,40],[0,0]],
                  [[20,15],[20,21],[30,21],[30,15],[20,15]]]}}]})";

TEST(PlanCli, GivenAGeneratedGeoJsonFieldWhenPlannedThenFilesAndFullCoverage) {
    const fs::path dir = FreshDir("geojson");
    WriteFile(dir / "field.geojson", kFieldGeoJson);
    const Result r =
        RunPlan(Quoted(dir / "field.geojson") + " --pitch-m 4 -o " + Quoted(dir / "out"));
    const std::string metrics = ExpectPlanned(r, dir / "out");
    // Free area 2400 - 60 m^2, planned as given.
    EXPECT_NEAR(Metric(metrics, "free_area_m2"), 2340.0, 1.0) << metrics;
    EXPECT_NEAR(Metric(metrics, "lower_bound_m"), 2340.0 / 4.0, 1.0);
}

TEST(PlanCli, GivenALonLatGeoJsonFieldWhenPlannedThenProjectedToMetres) {
    // About 69 m x 56 m near 51.79 N (RFC 7946 longitude/latitude).
    const fs::path dir = FreshDir("lonlat");
    WriteFile(dir / "field.geojson",
              R"({"type":"Polygon","coordinates":[[[4.2600,51.7900],[4.2610,51.7900],)"
              R"([4.2610,51.7905],[4.2600,51.7905],[4.2600,51.7900]]]})");
    const Result r =
        RunPlan(Quoted(dir / "field.geojson") + " --pitch-m 6 -o " + Quoted(dir / "out"));
    const std::string metrics = ExpectPlanned(r, dir / "out");
    const double area = 0.001 * 111195.0 * std::cos(51.79025 * 3.14159265 / 180.0) * 0.0005 *
                        111195.0;
    EXPECT_NEAR(Metric(metrics, "free_area_m2"), area, 0.01 * area) << metrics;
}

TEST(PlanCli, GivenAWktPolygonWithABoundaryWhenPlannedThenTheBoundaryClipsIt) {
    const fs::path dir = FreshDir("wkt");
    WriteFile(dir / "field.wkt",
              "POLYGON ((0 0, 50 0, 50 30, 0 30, 0 0), (10 10, 14 10, 14 14, 10 14, 10 10))");
    WriteFile(dir / "boundary.wkt", "POLYGON ((-5 -5, 30 -5, 30 35, -5 35, -5 -5))");
    const Result r = RunPlan(Quoted(dir / "field.wkt") + " --boundary " +
                             Quoted(dir / "boundary.wkt") + " --pitch-m 3 --resolution-m 0.1 -o " +
                             Quoted(dir / "out"));
    const std::string metrics = ExpectPlanned(r, dir / "out");
    // 30 x 30 minus the 4 x 4 obstacle, all shrunk by the 0.5 m robot radius: well below the
    // unclipped field's 1484 m^2.
    EXPECT_LT(Metric(metrics, "free_area_m2"), 900.0) << metrics;
    EXPECT_GT(Metric(metrics, "free_area_m2"), 700.0) << metrics;
}

TEST(PlanCli, GivenTheWillowGarageMapServerMapWhenPlannedThenFullCoverage) {
    const fs::path yaml = fs::path(FORAGER_DATA_DIR) / "maps" / "willow-2010-02-18-0.10.yaml";
    if (!fs::exists(yaml)) GTEST_SKIP() << yaml << " is absent (real test data)";
    const fs::path dir = FreshDir("willow");
    const Result r = RunPlan(Quoted(yaml) + " --pitch-m 2 --robot-radius-m 0.3 --simplify-m 0.1 -o " +
                             Quoted(dir / "out"));
    const std::string metrics = ExpectPlanned(r, dir / "out");
    // The start's free region is planned; the building's other free regions are reported.
    EXPECT_GT(Metric(metrics, "free_area_m2"), 200.0) << metrics;
    EXPECT_GT(Metric(metrics, "free_area_m2") + Metric(metrics, "unreachable_area_m2"), 500.0)
        << metrics;
    EXPECT_NE(r.output.find("coverage:"), std::string::npos) << r.output;
}

TEST(PlanCli, GivenTheFreiburgScanImageWithAResolutionWhenPlannedThenFullCoverage) {
    const fs::path png = fs::path(FORAGER_DATA_DIR) / "maps" / "Freiburg79_scan.png";
    if (!fs::exists(png)) GTEST_SKIP() << png << " is absent (real test data)";
    const fs::path dir = FreshDir("freiburg");
    const Result r = RunPlan(Quoted(png) +
                             " --resolution-m 0.05 --pitch-m 2 --robot-radius-m 0.3 "
                             "--simplify-m 0.1 -o " +
                             Quoted(dir / "out"));
    ExpectPlanned(r, dir / "out");
}

TEST(PlanCli, GivenBadArgumentsWhenRunThenUsageExitCode2) {
    const fs::path dir = FreshDir("usage");
    WriteFile(dir / "field.geojson", kFieldGeoJson);
    const std::string field = Quoted(dir / "field.geojson");
    EXPECT_EQ(RunPlan("").exit_code, 2);
    EXPECT_EQ(RunPlan(field + " --pitch-m 4").exit_code, 2);                      // no -o
    EXPECT_EQ(RunPlan(field + " --pitch-m zero -o " + Quoted(dir)).exit_code, 2);  // not a number
    EXPECT_EQ(RunPlan(field + " --pitch-m -3 -o " + Quoted(dir)).exit_code, 2);
    EXPECT_EQ(RunPlan(field + " --frobnicate -o " + Quoted(dir)).exit_code, 2);
    EXPECT_EQ(RunPlan(field + " --coords furlongs -o " + Quoted(dir)).exit_code, 2);
    EXPECT_EQ(RunPlan(field + " " + field + " -o " + Quoted(dir)).exit_code, 2);
    // An image says nothing of its scale.
    WriteFile(dir / "map.pgm", "P5\n4 4\n255\n0123456789abcdef");
    const Result image = RunPlan(Quoted(dir / "map.pgm") + " -o " + Quoted(dir / "out"));
    EXPECT_EQ(image.exit_code, 2);
    EXPECT_NE(image.output.find("--resolution-m"), std::string::npos) << image.output;
    EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(PlanCli, GivenAnUnreadableMapWhenRunThenAClearMessageAndFailure) {
    const fs::path dir = FreshDir("unreadable");
    const Result missing =
        RunPlan(Quoted(dir / "no-such-map.yaml") + " --pitch-m 3 -o " + Quoted(dir / "out"));
    EXPECT_NE(missing.exit_code, 0);
    EXPECT_NE(missing.exit_code, 2);
    EXPECT_NE(missing.output.find("no-such-map.yaml"), std::string::npos) << missing.output;
    EXPECT_NE(missing.output.find("cannot read"), std::string::npos) << missing.output;

    WriteFile(dir / "broken.geojson", "{\"type\": \"Polygon\", \"coordinates\": [[[0, 0], [1,");
    const Result broken =
        RunPlan(Quoted(dir / "broken.geojson") + " --pitch-m 3 -o " + Quoted(dir / "out"));
    EXPECT_EQ(broken.exit_code, 1) << broken.output;
    EXPECT_NE(broken.output.find("broken.geojson"), std::string::npos) << broken.output;

    WriteFile(dir / "noise.png", std::string(300, '\x5a'));
    const Result noise = RunPlan(Quoted(dir / "noise.png") +
                                 " --resolution-m 0.1 --pitch-m 3 -o " + Quoted(dir / "out"));
    EXPECT_EQ(noise.exit_code, 1) << noise.output;
    EXPECT_NE(noise.output.find("not a readable image"), std::string::npos) << noise.output;

    // A map_server YAML whose image is missing.
    WriteFile(dir / "map.yaml", "image: gone.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n");
    const Result gone = RunPlan(Quoted(dir / "map.yaml") + " -o " + Quoted(dir / "out"));
    EXPECT_EQ(gone.exit_code, 1) << gone.output;
    EXPECT_NE(gone.output.find("gone.pgm"), std::string::npos) << gone.output;

    // A self-crossing boundary.
    WriteFile(dir / "bowtie.wkt", "POLYGON ((0 0, 10 10, 10 0, 0 10, 0 0))");
    const Result bowtie = RunPlan(Quoted(dir / "bowtie.wkt") + " -o " + Quoted(dir / "out"));
    EXPECT_EQ(bowtie.exit_code, 1) << bowtie.output;
    EXPECT_NE(bowtie.output.find("not valid"), std::string::npos) << bowtie.output;
    EXPECT_FALSE(fs::exists(dir / "out" / "plan.geojson"));
}

}  // namespace

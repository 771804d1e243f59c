// Coverage planning benchmark (issue 7): for each map and pitch the planner's path length, the
// lower bound (free area / pitch), Arkin's single-direction zig-zag, the sector and NCV counts,
// the checked coverage of both paths and the planning time; plus planning time over field size
// and obstacle count. Writes bench-planning.json.
//
// Maps: `rectangle` and `nsrrc` are the simulated worlds of config/worlds (boundary and blocking
// obstacle footprints rasterised into a drivability grid); `figure24` is a synthetic map shaped
// like the paper's Figure 24 (about 17,000 m^2, like Table 9's lower bound at 1 m: a governing
// boundary, a long hedge of shrubs and tree clumps); `willow` and `freiburg79` are the real
// indoor maps and `f2c_field` the real field boundary of ../shared/data/maps.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <regex>
#include <sstream>

#include "hal/sim/world/world.hpp"
#include "planning/coverage/arkin_baseline.hpp"
#include "planning/coverage/coverage_check.hpp"
#include "planning/coverage/coverage_planner.hpp"
#include "planning/coverage/plan_export.hpp"
#include "planning/coverage/plan_metrics.hpp"
#include "tests/bench/bench_json.hpp"

namespace forager::planning {
namespace {

using Clock = std::chrono::steady_clock;

bench::BenchJson& Json() {
    static bench::BenchJson json("planning");
    return json;
}

struct BenchMap {
    std::string name;
    OccupancyGrid grid;                       // grid maps
    std::optional<PolygonWithHoles> polygon;  // polygon maps (planned as given)
    Point start{0.0, 0.0};
    double robot_radius_m = 0.5;
    double simplify_m = 0.25;
};

double Seconds(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}

CoveragePlan PlanMap(const BenchMap& map, const CoveragePlannerConfig& config) {
    const CoveragePlanner planner(config);
    if (map.polygon) return planner.Plan(*map.polygon, map.start);
    return planner.Plan(map.grid, std::nullopt, map.start);
}

std::string PitchKey(double pitch) {
    std::ostringstream s;
    s << "p" << pitch;
    return s.str();
}

void Measure(const BenchMap& map, double pitch, int repetitions = 3) {
    SCOPED_TRACE(map.name + " pitch " + std::to_string(pitch));
    CoveragePlannerConfig config;
    config.pitch_m = pitch;
    config.map.robot_radius_m = map.robot_radius_m;
    config.map.simplify_tolerance_m = map.simplify_m;
    std::vector<double> times;
    CoveragePlan plan;
    for (int k = 0; k < repetitions; ++k) {
        const auto t0 = Clock::now();
        plan = PlanMap(map, config);
        times.push_back(Seconds(t0, Clock::now()));
    }
    ASSERT_TRUE(plan.ok);
    // The same metrics `forager plan` writes (plan_metrics.hpp): coverage against the free
    // configuration space as rasterised for grid maps, against the polygon for polygon maps.
    const PlanMetrics m =
        EvaluatePlan(plan, config, map.polygon ? nullptr : &map.grid, std::nullopt, map.start);
    const std::string key = map.name + "." + PitchKey(pitch) + ".";
    auto& json = Json();
    json.Set(key + "path_m", m.path_m);
    json.Set(key + "lower_bound_m", m.lower_bound_m);
    json.Set(key + "arkin_m", m.arkin_m);
    json.Set(key + "arkin_minimal_m", m.arkin_minimal_m);
    json.Set(key + "improvement_vs_arkin_pct", m.improvement_vs_arkin_pct);
    json.Set(key + "sectors", m.sectors);
    json.Set(key + "ncv", m.ncv);
    json.Set(key + "coverage_pct", m.coverage_pct);
    json.Set(key + "arkin_coverage_pct", m.arkin_coverage_pct);
    json.Set(key + "plan_s", bench::Median(times));
    std::printf(
        "%-10s %-4s free %7.0f m2 (unplanned %5.0f) sectors %4.0f ncv %4.0f path %7.0f "
        "lb %7.0f (x%.2f) arkin %7.0f (min %7.0f) impr %5.1f %% cov %6.2f / %6.2f %% %.3f s\n",
        map.name.c_str(), PitchKey(pitch).c_str(), m.free_area_m2, m.unreachable_area_m2,
        m.sectors, m.ncv, m.path_m, m.lower_bound_m, m.path_m / m.lower_bound_m, m.arkin_m,
        m.arkin_minimal_m, m.improvement_vs_arkin_pct, m.coverage_pct, m.arkin_coverage_pct,
        bench::Median(times));
    EXPECT_GE(m.coverage_pct, 99.5);
    // Pictures on request, for looking at the plans.
    if (const char* dir = std::getenv("FORAGER_BENCH_IMAGES"); dir && *dir) {
        std::filesystem::create_directories(dir);
        cv::imwrite(std::string(dir) + "/" + map.name + "." + PitchKey(pitch) + ".png",
                    DrawPlan(plan, 10.0, 2500));
    }
}

// A simulated world's drivability: inside the boundary and clear of blocking footprints,
// sampled at cell centres.
BenchMap SimWorldMap(const std::string& name, double resolution_m) {
    const std::string file = std::string(FORAGER_SOURCE_DIR) + "/config/worlds/" + name + ".yaml";
    const hal::sim::World world = hal::sim::GenerateWorld(hal::sim::LoadWorldConfig(file));
    BenchMap map;
    map.name = name;
    const Eigen::Vector2d lo = world.boundary().Min() - Eigen::Vector2d(5, 5);
    const Eigen::Vector2d hi = world.boundary().Max() + Eigen::Vector2d(5, 5);
    map.grid.resolution_m = resolution_m;
    map.grid.origin_m = lo;
    const int cols = static_cast<int>(std::ceil((hi.x() - lo.x()) / resolution_m));
    const int rows = static_cast<int>(std::ceil((hi.y() - lo.y()) / resolution_m));
    map.grid.free = cv::Mat::zeros(rows, cols, CV_8UC1);
    for (int r = 0; r < rows; ++r) {
        auto* row = map.grid.free.ptr<std::uint8_t>(r);
        for (int c = 0; c < cols; ++c) {
            const Point p = map.grid.CellCentre(r, c);
            if (world.InsideBoundary(p.x(), p.y()) && !world.Collides(p.x(), p.y(), 0.0))
                row[c] = 255;
        }
    }
    map.start = {world.start_pose().x_m, world.start_pose().y_m};
    return map;
}

// Figure 24 in spirit: a governing boundary of about 17,000 m^2, a long curved hedge of shrubs
// (the occluded hedge of 24(b)), tree clumps and single shrubs.
BenchMap Figure24Map() {
    BenchMap map;
    map.name = "figure24";
    map.grid.resolution_m = 0.2;
    map.grid.origin_m = {-10, -10};
    map.grid.free = cv::Mat::zeros(800, 900, CV_8UC1);
    auto px = [&](double x, double y) {
        return cv::Point(static_cast<int>((x + 10) / 0.2), static_cast<int>((y + 10) / 0.2));
    };
    const std::vector<cv::Point> boundary{px(0, 0),     px(95, -2),  px(150, 20), px(158, 95),
                                          px(120, 140), px(60, 135), px(10, 118), px(-4, 60)};
    cv::fillPoly(map.grid.free, std::vector<std::vector<cv::Point>>{boundary}, cv::Scalar(255));
    std::mt19937 rng(24);
    std::uniform_real_distribution<double> jitter(-0.8, 0.8), radius(1.2, 2.2);
    for (int k = 0; k < 26; ++k) {  // the hedge: overlapping shrubs along an arc
        const double t = k / 25.0;
        const double x = 35 + 70 * t + jitter(rng);
        const double y = 55 + 25 * std::sin(3.0 * t) + jitter(rng);
        cv::circle(map.grid.free, px(x, y), static_cast<int>(radius(rng) / 0.2), cv::Scalar(0),
                   cv::FILLED);
    }
    for (const auto& [cx, cy, n] : std::vector<std::tuple<double, double, int>>{
             {30, 25, 5}, {120, 40, 4}, {110, 110, 6}, {45, 105, 3}}) {
        for (int k = 0; k < n; ++k) {  // tree clumps
            cv::circle(map.grid.free, px(cx + 4 * jitter(rng), cy + 4 * jitter(rng)),
                       static_cast<int>(2.0 * radius(rng) / 0.2), cv::Scalar(0), cv::FILLED);
        }
    }
    for (const auto& [x, y] :
         std::vector<std::pair<double, double>>{{75, 20}, {140, 70}, {20, 80}}) {
        cv::circle(map.grid.free, px(x, y), static_cast<int>(1.0 / 0.2), cv::Scalar(0), cv::FILLED);
    }
    map.start = {5, 5};
    return map;
}

// A real ROS map: the largest free region is planned, from its first boundary vertex.
std::optional<BenchMap> RealGridMap(const std::string& name, const std::string& file,
                                    double resolution_m) {
    const auto path = std::filesystem::path(FORAGER_DATA_DIR) / "maps" / file;
    if (!std::filesystem::exists(path)) return std::nullopt;
    BenchMap map;
    map.name = name;
    map.robot_radius_m = 0.3;
    map.simplify_m = 0.1;
    map.grid = GridFromMapServerImage(cv::imread(path.string(), cv::IMREAD_GRAYSCALE), resolution_m,
                                      {0.0, 0.0});
    MapPolygonsConfig config;
    config.robot_radius_m = map.robot_radius_m;
    config.simplify_tolerance_m = map.simplify_m;
    const auto regions = FreeSpacePolygons(map.grid, config);
    if (regions.empty()) return std::nullopt;
    map.start = regions[0].outer[0];
    return map;
}

// The Fields2Cover field: the GML boundary ring (EPSG:4258 lon,lat) projected to local metres
// (equirectangular about its first vertex; the field is 0.5 km across, so the error is far
// below a centimetre).
std::optional<BenchMap> FieldMap() {
    const auto path = std::filesystem::path(FORAGER_DATA_DIR) / "maps" / "f2c_test1.xml";
    std::ifstream in(path);
    if (!in) return std::nullopt;
    std::stringstream text;
    text << in.rdbuf();
    const std::string xml = text.str();
    const std::regex ring_re(
        "<gml:outerBoundaryIs>\\s*<gml:LinearRing>\\s*<gml:coordinates>([^<]*)</gml:coordinates>");
    std::smatch m;
    if (!std::regex_search(xml, m, ring_re)) return std::nullopt;
    std::istringstream coords(m[1].str());
    std::vector<std::pair<double, double>> lonlat;
    for (std::string pair; coords >> pair;) {
        const auto comma = pair.find(',');
        if (comma == std::string::npos) continue;
        lonlat.emplace_back(std::stod(pair.substr(0, comma)), std::stod(pair.substr(comma + 1)));
    }
    if (lonlat.size() < 4) return std::nullopt;
    constexpr double kEarthRadius_m = 6371008.8;
    const double lon0 = lonlat[0].first, lat0 = lonlat[0].second;
    const double deg = 3.14159265358979323846 / 180.0;
    Ring ring;
    for (std::size_t i = 0; i + 1 < lonlat.size(); ++i) {  // the ring repeats its first vertex
        ring.emplace_back(kEarthRadius_m * std::cos(lat0 * deg) * (lonlat[i].first - lon0) * deg,
                          kEarthRadius_m * (lonlat[i].second - lat0) * deg);
    }
    BenchMap map;
    map.name = "f2c_field";
    map.polygon = Oriented(PolygonWithHoles{CleanRing(ring, 1e-6), {}});
    Point centroid = Point::Zero();
    for (const Point& p : map.polygon->outer) centroid += p;
    map.start = 0.9 * map.polygon->outer[0] +
                0.1 * centroid / static_cast<double>(map.polygon->outer.size());
    return map;
}

// Square field of `area_m2` with `obstacles` random shrubs and hedges.
BenchMap ScalingMap(double area_m2, int obstacles) {
    BenchMap map;
    const double side = std::sqrt(area_m2);
    const double res = 0.25;
    map.grid.resolution_m = res;
    const int n = static_cast<int>(std::ceil(side / res)) + 8;
    map.grid.free = cv::Mat::zeros(n, n, CV_8UC1);
    map.grid.free(cv::Rect(4, 4, n - 8, n - 8)).setTo(255);
    std::mt19937 rng(static_cast<unsigned>(area_m2) + static_cast<unsigned>(obstacles));
    std::uniform_real_distribution<double> pos(8.0, side - 8.0), size(1.0, 4.0),
        angle(0.0, 3.14159);
    for (int k = 0; k < obstacles; ++k) {
        const cv::Point2f c(static_cast<float>(pos(rng) / res), static_cast<float>(pos(rng) / res));
        if (k % 3 == 0) {
            const cv::RotatedRect hedge(
                c,
                cv::Size2f(static_cast<float>(3 * size(rng) / res), static_cast<float>(1.2 / res)),
                static_cast<float>(angle(rng) * 57.3));
            cv::Point2f corners[4];
            hedge.points(corners);
            std::vector<cv::Point> poly(corners, corners + 4);
            cv::fillConvexPoly(map.grid.free, poly, cv::Scalar(0));
        } else {
            cv::circle(map.grid.free, c, static_cast<int>(size(rng) / res), cv::Scalar(0),
                       cv::FILLED);
        }
    }
    map.start = {3.0, 3.0};
    return map;
}

void RectangleWorld() {
    const BenchMap map = SimWorldMap("rectangle", 0.1);
    for (double pitch : {3.0, 6.0, 12.0}) Measure(map, pitch);
}

void Figure24() {
    const BenchMap map = Figure24Map();
    for (double pitch : {1.0, 2.0, 3.0, 4.0, 5.0}) Measure(map, pitch);
}

void NsrrcWorld() {
    const BenchMap map = SimWorldMap("nsrrc", 0.2);
    for (double pitch : {3.0, 6.0}) Measure(map, pitch);
}

void RealMaps() {
    if (auto willow = RealGridMap("willow", "willow-2010-02-18-0.10.pgm", 0.1)) {
        for (double pitch : {1.0, 2.0}) Measure(*willow, pitch);
    } else {
        std::printf("willow map not found under %s/maps: skipped\n", FORAGER_DATA_DIR);
    }
    if (auto freiburg = RealGridMap("freiburg79", "Freiburg79_scan.png", 0.05)) {
        for (double pitch : {1.0, 2.0}) Measure(*freiburg, pitch);
    } else {
        std::printf("Freiburg79 map not found under %s/maps: skipped\n", FORAGER_DATA_DIR);
    }
    if (auto field = FieldMap()) {
        for (double pitch : {3.0, 6.0}) Measure(*field, pitch, 1);
    } else {
        std::printf("f2c_test1.xml not found under %s/maps: skipped\n", FORAGER_DATA_DIR);
    }
}

void Scaling() {
    for (double area : {10000.0, 40000.0, 80000.0, 160000.0, 320000.0}) {
        for (int obstacles : {0, 50, 100, 200}) {
            const BenchMap map = ScalingMap(area, obstacles);
            CoveragePlannerConfig config;
            config.pitch_m = 6.0;
            config.map.robot_radius_m = 0.5;
            const auto t0 = Clock::now();
            const CoveragePlan plan = PlanMap(map, config);
            const double s = Seconds(t0, Clock::now());
            ASSERT_TRUE(plan.ok);
            std::ostringstream key;
            key << "scaling." << static_cast<int>(area) << "_" << obstacles << ".plan_s";
            Json().Set(key.str(), s);
            std::printf("scaling %7.0f m2 %3d obstacles: %4zu sectors, %.3f s\n", area, obstacles,
                        plan.decomposition.sectors.size(), s);
        }
    }
}

// FORAGER_BENCH_PLANNING_ONLY=rectangle,nsrrc,... runs only those parts (rectangle, figure24,
// nsrrc, real, scaling) and then writes no file, for looking at one map while changing the
// planner.
bool Selected(const std::string& part) {
    const char* only = std::getenv("FORAGER_BENCH_PLANNING_ONLY");
    if (!only || !*only) return true;
    return ("," + std::string(only) + ",").find("," + part + ",") != std::string::npos;
}

// One test, so that ctest (one process per test) writes one complete file.
TEST(PlanningBench, AllMaps) {
    if (Selected("rectangle")) RectangleWorld();
    if (Selected("figure24")) Figure24();
    if (Selected("nsrrc")) NsrrcWorld();
    if (Selected("real")) RealMaps();
    if (Selected("scaling")) Scaling();
    const char* only = std::getenv("FORAGER_BENCH_PLANNING_ONLY");
    if (!only || !*only) Json().Write();
}

}  // namespace
}  // namespace forager::planning

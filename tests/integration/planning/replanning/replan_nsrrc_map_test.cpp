// The replanner on a whole challenge-sized map, replanning after every sector as the rover does
// while its map keeps changing. nsrrc_drivable.png is the drivability map of a `forager run
// --world nsrrc` (0.5 m cells, white drivable, row 0 at the origin's y, extended to the
// boundary as drivable-unknown); kBoundary is that world's governing boundary.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "planning/replanning/coverage_replanner.hpp"

namespace forager::planning {
namespace {

const Point kOrigin(-174.5, -198.5);
const Ring kBoundary{{-4.500, 0.000},    {57.300, -48.924},  {117.758, -99.578},
                     {185.896, -146.460}, {249.495, -196.242}, {288.247, -149.807},
                     {322.502, -100.081}, {362.195, -50.286},  {399.020, 8.900},
                     {336.266, 48.256},   {275.113, 101.662},  {205.836, 147.671},
                     {145.984, 192.597},  {103.880, 151.934},  {68.096, 96.857},
                     {35.090, 51.065}};

OccupancyGrid NsrrcMap() {
    OccupancyGrid map;
    map.resolution_m = 0.5;
    map.origin_m = kOrigin;
    map.free = cv::imread(FORAGER_SOURCE_DIR "/tests/integration/planning/replanning/nsrrc_drivable.png",
                          cv::IMREAD_GRAYSCALE);
    return map;
}

// The first 40 sectors from (100, 0), replanned after each: before the swept band round each
// sweep was blocked out, sector 23 (0.6 m2, a one-point sweep at (49.6, 2.7)) came back after
// every replan, and the plan never moved on.
TEST(ReplanNsrrcMap, ReplanningAfterEverySectorNeverPlansASweptPlaceAgain) {
    const OccupancyGrid map = NsrrcMap();
    ASSERT_FALSE(map.free.empty()) << "nsrrc_drivable.png missing";
    ReplannerConfig config;
    config.planner.pitch_m = 5.92;  // the rover's cameras at perception.footprint_overlap 0.8
    config.planner.map.robot_radius_m = 0.6;
    CoverageReplanner r(config);
    Point at(100.0, 0.0);
    r.Update(map, kBoundary, at);
    std::vector<Point> swept_ends;
    double swept_area_m2 = 0.0;
    for (int k = 0; k < 40 && !r.Done(); ++k) {
        const PlannedSector& s = r.plan()[r.current()];
        if (!s.sweep.empty()) at = s.sweep.back();
        for (const Point& before : swept_ends) {
            ASSERT_GT((before - at).norm(), 1e-6)
                << "sector " << k << " ends at (" << at.x() << "," << at.y()
                << ") like an earlier one: a swept place is swept again";
        }
        swept_ends.push_back(at);
        swept_area_m2 += std::abs(SignedArea(s.sector));
        r.CompleteCurrentSector();
        r.Update(map, kBoundary, at);
    }
    EXPECT_FALSE(r.Done()) << "40 sectors are a fraction of the field";
    EXPECT_GT(swept_area_m2, 2500.0);
}

}  // namespace
}  // namespace forager::planning

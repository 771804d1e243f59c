// SPC-SLAM building blocks on hand-made inputs: ground adjacency (eq. 1-3),
// scores (eq. 4-7), height gating, the global map's occupancy threshold, the
// drivability map and its map_server export.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "estimation/slam/cc_icp.hpp"
#include "estimation/slam/drivability_map.hpp"
#include "estimation/slam/global_map.hpp"
#include "estimation/slam/local_map.hpp"
#include "estimation/slam/scores.hpp"

namespace forager::estimation::slam {
namespace {

// Centre of local cell (ix, iy) of 0.5 m cells.
Eigen::Vector2f CellCentre(int ix, int iy) {
    return {0.5f * static_cast<float>(ix) + 0.25f, 0.5f * static_cast<float>(iy) + 0.25f};
}

TEST(GroundAdjacency, NeighbourhoodIsTheInfinityNormSquare) {
    EXPECT_EQ(NeighbourReach(0.75, 0.5), 1);  // 3 x 3
    EXPECT_EQ(NeighbourReach(1.0, 0.5), 1);   // d = 1.0 is not < 1.0 (strict, eq. 3)
    EXPECT_EQ(NeighbourReach(1.01, 0.5), 2);  // 5 x 5
}

TEST(GroundAdjacency, LocalMapClassifiesAHandMadeGrid) {
    // Given a 3 x 3 block of obstacle cells around (10, 10) and a lone cell at (20, 4)
    std::vector<Eigen::Vector2f> points;
    for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) points.push_back(CellCentre(10 + dx, 10 + dy));
    }
    points.push_back(CellCentre(20, 4));
    points.push_back(CellCentre(20, 4) + Eigen::Vector2f(0.1f, 0.1f));  // two points, one cell
    // When classified with beta_Lambda = 3 of the 8 neighbours
    LocalMap map(LocalMapParams{});
    const std::vector<Adjacency> c = map.Classify(points);
    ASSERT_EQ(c.size(), points.size());
    // Then the block's centre (no ground neighbour) is non-ground-adjacent,
    EXPECT_EQ(c[4], Adjacency::kNonGroundAdjacent);
    // its corners (5 ground neighbours) and edges (3) are ground-adjacent,
    EXPECT_EQ(c[0], Adjacency::kGroundAdjacent);
    EXPECT_EQ(c[1], Adjacency::kGroundAdjacent);
    // and so is the lone cell, both of its points.
    EXPECT_EQ(c[9], Adjacency::kGroundAdjacent);
    EXPECT_EQ(c[10], Adjacency::kGroundAdjacent);

    // With beta_Lambda = 4 the edge cells (3 ground neighbours) are not.
    LocalMapParams strict;
    strict.beta_lambda = 4;
    const std::vector<Adjacency> s = LocalMap(strict).Classify(points);
    EXPECT_EQ(s[1], Adjacency::kNonGroundAdjacent);  // (10, 9): edge
    EXPECT_EQ(s[0], Adjacency::kGroundAdjacent);     // (9, 9): corner, 5 ground cells
}

TEST(GroundAdjacency, GlobalMapClassifiesItsCells) {
    // Given a scan with a solid 3 x 3 block of obstacle cells, two points each
    ScanCloud scan;
    for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
            ScanVoxel v;
            v.x_m = 5.25f + 0.5f * static_cast<float>(dx);
            v.y_m = 5.25f + 0.5f * static_cast<float>(dy);
            v.height_m = 1.0f;
            v.count = 2;
            v.label = PointLabel::kNonDrivableObstacle;
            scan.obstacles.push_back(v);
        }
    }
    GlobalMap map;
    map.Integrate(scan, {});
    // When the model clouds are built
    const IcpModel& model = map.Model();
    // Then only the centre cell is non-ground-adjacent (beta_Theta = 3)
    ASSERT_EQ(model.size(), 9u);
    ASSERT_EQ(model.points(Adjacency::kNonGroundAdjacent).size(), 1u);
    EXPECT_NEAR(model.points(Adjacency::kNonGroundAdjacent)[0].x_m, 5.25f, 1e-5f);
    EXPECT_FALSE(map.FindAt(5.25, 5.25)->ground_adjacent);
    EXPECT_TRUE(map.FindAt(4.75, 4.75)->ground_adjacent);
}

TEST(Scores, HeightDivergenceEq4) {
    EXPECT_NEAR(HeightDivergence(1.0, 0.3, 1.2, 0.4), std::exp(-0.5 * 0.04 / 0.25), 1e-12);
    EXPECT_DOUBLE_EQ(HeightDivergence(2.0, 0.5, 2.0, 0.1), 1.0);
    // The sigma floor makes single-point cells finite: 0.1^2 + 0.1^2.
    EXPECT_NEAR(HeightDivergence(1.0, 0.0, 1.1, 0.0, 0.1), std::exp(-0.5 * 0.01 / 0.02), 1e-12);
}

TEST(Scores, ResidualEq5) {
    CellStats cell{true, 0.25, 0.25, 1.0, 0.2};
    EXPECT_NEAR(ResidualKappa(cell, {{0.35, 0.25}, {0.25, 0.05}}), 0.1 + 0.2, 1e-12);
    cell.obstacle = false;  // ground cell: kappa = 0
    EXPECT_EQ(ResidualKappa(cell, {{0.35, 0.25}}), 0.0);
}

TEST(Scores, MapUncertaintyEq6) {
    EXPECT_FALSE(MapUncertaintyCondition(3, 7, 0.3));  // 0.3 is not > 0.3
    EXPECT_TRUE(MapUncertaintyCondition(4, 6, 0.3));
    EXPECT_FALSE(MapUncertaintyCondition(0, 0, 0.3));
}

TEST(Scores, RegistrationUncertaintyEq7) {
    // Two cells: mean point residuals 0.05 m and 0.1 m, zeta 0.9 and 1.0, delta_d = 0.5 sqrt 2.
    const double dd = 0.5 * std::sqrt(2.0);
    const double expected = (0.05 / dd + 0.1 / dd) / 2.0 + (1.0 - 0.95);
    EXPECT_NEAR(RegistrationUncertainty({0.05, 0.1}, {0.9, 1.0}, dd), expected, 1e-12);
    EXPECT_TRUE(std::isinf(RegistrationUncertainty({}, {}, dd)));
}

TEST(Scores, ScoreScanCountsCellsAndCombinesTerms) {
    // Given a map with one obstacle cell (0, 0): mu_xy (0.25, 0.25), mu_z 1.0, sigma 0.2
    const CellLookup map = [](int ix, int iy, CellStats* out) {
        if (ix == 0 && iy == 0) {
            *out = {true, 0.25, 0.25, 1.0, 0.2};
            return true;
        }
        *out = {};
        return ix >= -5 && ix <= 5 && iy >= -5 && iy <= 5;  // ground cells around it
    };
    // and a scan with two points in that cell (heights 0.9, 1.1) and one in ground cell (3, 0)
    std::vector<MapVoxel> scan = {
        {0.35, 0.25, 0.9, 0.0, 1}, {0.25, 0.05, 1.1, 0.0, 1}, {1.75, 0.25, 0.5, 0.0, 1}};
    ScoreParams params;
    const ScanScores s = ScoreScan(map, scan, 0.5, params);
    EXPECT_EQ(s.n_o, 1);
    EXPECT_EQ(s.n_n, 1);
    EXPECT_DOUBLE_EQ(s.map_uncertainty, 0.5);
    EXPECT_TRUE(s.map_uncertain);  // 0.5 > 0.3
    // kappa = 0.1 + 0.2 over 2 points; scan heights mean 1.0, sigma 0.1 -> zeta = 1.
    const double dd = 0.5 * std::sqrt(2.0);
    EXPECT_NEAR(s.residual_term, 0.15 / dd, 1e-9);
    EXPECT_NEAR(s.height_term, 0.0, 1e-9);
    EXPECT_NEAR(s.registration_uncertainty, 0.15 / dd, 1e-9);
    EXPECT_TRUE(s.registration_good);  // 0.21 < epsilon_o = 0.6
    params.epsilon_o = 0.1;             // the paper's value
    EXPECT_FALSE(ScoreScan(map, scan, 0.5, params).registration_good);
}

TEST(CcIcp, HeightGatingRejectsAWrongHeightCorrespondence) {
    // Given a model cell at (0, 0) whose heights are N(2.0, 0.2^2)
    IcpModel model;
    model.Build({{0.0f, 0.0f, 2.0f, 0.2f}}, {});
    CcIcpParams params;
    params.min_correspondences = 1;
    params.max_iterations = 1;
    const CcIcp icp(params);
    // When a scene point 10 cm away has height 0.5 m (outside one sigma)
    const CcIcpResult wrong =
        icp.Register(model, {{0.1f, 0.0f, 0.5f, Adjacency::kGroundAdjacent}}, {});
    // Then its correspondence is rejected
    EXPECT_EQ(wrong.correspondences, 0);
    EXPECT_EQ(wrong.rejected_by_height, 1);
    EXPECT_FALSE(wrong.valid);
    // while one at 1.85 m (within one sigma) is kept,
    const CcIcpResult right =
        icp.Register(model, {{0.1f, 0.0f, 1.85f, Adjacency::kGroundAdjacent}}, {});
    EXPECT_EQ(right.correspondences, 1);
    // and so is the wrong one with gating off.
    params.height_gating = false;
    EXPECT_EQ(CcIcp(params)
                  .Register(model, {{0.1f, 0.0f, 0.5f, Adjacency::kGroundAdjacent}}, {})
                  .correspondences,
              1);
}

TEST(CcIcp, ZeroSigmaCellsGateWithTheFloorAndClassesNeverMix) {
    // A flat slab cell (sigma 0, mean 0.3 m): the 0.1 m floor applies.
    IcpModel model;
    model.Build({{0.0f, 0.0f, 0.3f, 0.0f}}, {{5.0f, 0.0f, 0.3f, 0.0f}});
    CcIcpParams params;
    params.min_correspondences = 1;
    params.max_iterations = 1;
    const CcIcp icp(params);
    EXPECT_EQ(
        icp.Register(model, {{0.1f, 0.0f, 0.35f, Adjacency::kGroundAdjacent}}, {}).correspondences,
        1);
    EXPECT_EQ(icp.Register(model, {{0.1f, 0.0f, 0.6f, Adjacency::kGroundAdjacent}}, {})
                  .rejected_by_height,
              1);
    // A non-ground-adjacent scene point next to a ground-adjacent model point finds
    // nothing within the distance (its class's only model point is 4.9 m away).
    const CcIcpResult r =
        icp.Register(model, {{0.1f, 0.0f, 0.3f, Adjacency::kNonGroundAdjacent}}, {});
    EXPECT_EQ(r.correspondences, 0);
    EXPECT_EQ(r.rejected_by_distance, 1);
}

TEST(GlobalMap, StatisticsOnlyAfterTheOccupancyThreshold) {
    GlobalMap map;
    ScanVoxel v;
    v.x_m = 1.1f;
    v.y_m = 2.2f;
    v.height_m = 0.8f;
    v.count = 1;
    v.label = PointLabel::kNonDrivableObstacle;
    ScanCloud one;
    one.obstacles = {v};
    // Given one hit (log-odds 0.85 < 1.5): the cell is still a ground cell
    map.Integrate(one, {});
    ASSERT_NE(map.FindAt(1.1, 2.2), nullptr);
    EXPECT_FALSE(map.FindAt(1.1, 2.2)->obstacle());
    EXPECT_TRUE(map.Model().empty());
    // When a second scan hits it at height 1.2
    v.height_m = 1.2f;
    v.x_m = 1.3f;
    one.obstacles = {v};
    map.Integrate(one, {});
    // Then it holds that scan's statistics only (the first hit was below the threshold)
    const GlobalCell* cell = map.FindAt(1.1, 2.2);
    EXPECT_TRUE(cell->obstacle());
    EXPECT_EQ(cell->count, 1u);
    EXPECT_NEAR(cell->mean_x_m, 1.3, 1e-6);
    EXPECT_NEAR(cell->height_mean_m, 1.2, 1e-6);
    // A third at 0.8 gives mean 1.0 and sigma 0.2 (Welford/Chan).
    v.height_m = 0.8f;
    one.obstacles = {v};
    map.Integrate(one, {});
    EXPECT_NEAR(cell->height_mean_m, 1.0, 1e-6);
    EXPECT_NEAR(cell->height_sigma_m(), 0.2, 1e-6);
    EXPECT_EQ(map.Model().size(), 1u);
    // Scans that see only ground there lower the log-odds until the cell is ground again.
    ScanVoxel g;
    g.x_m = 1.2f;
    g.y_m = 2.3f;
    g.label = PointLabel::kGround;
    g.count = 5;
    ScanCloud ground;
    ground.ground = {g};
    for (int i = 0; i < 10; ++i) map.Integrate(ground, {});
    EXPECT_FALSE(map.FindAt(1.1, 2.2)->obstacle());
}

TEST(GlobalMap, IntegratesAtThePoseAndGrowsOnlyUpToItsCap) {
    GlobalMapParams params;
    params.max_cells_per_side = 100;  // 50 m
    params.growth_margin_cells = 10;
    GlobalMap map(params);
    ScanVoxel v;
    v.x_m = 2.0f;
    v.count = 3;
    v.height_m = 1.0f;
    v.label = PointLabel::kNonDrivableObstacle;
    ScanCloud scan;
    scan.obstacles = {v};
    // A scan at (10, 5) facing +y puts the point at (10, 7).
    map.Integrate(scan, {10.0, 5.0, M_PI / 2});
    ASSERT_NE(map.FindAt(10.0, 7.0), nullptr);
    EXPECT_TRUE(map.FindAt(10.0, 7.0)->obstacle());
    EXPECT_NEAR(map.FindAt(10.0, 7.0)->mean_y_m, 7.0, 1e-5);
    // A point 200 m away cannot be held: it is counted and nothing else changes.
    map.Integrate(scan, {200.0, 5.0, 0.0});
    EXPECT_GT(map.points_out_of_bounds(), 0u);
    EXPECT_LE(map.grid().width(), 100);
    EXPECT_TRUE(map.FindAt(10.0, 7.0)->obstacle());
}

ScanCloud DrivabilityScan() {
    ScanCloud scan;
    const auto voxel = [](float x, float y, PointLabel label, float h) {
        ScanVoxel v;
        v.x_m = x;
        v.y_m = y;
        v.label = label;
        v.height_m = h;
        v.count = 3;
        return v;
    };
    scan.obstacles.push_back(voxel(0.25f, 0.25f, PointLabel::kNonDrivableObstacle, 0.6f));
    scan.obstacles.push_back(voxel(1.25f, 0.25f, PointLabel::kDrivableObstacle, 3.0f));
    scan.ground.push_back(voxel(0.75f, 0.25f, PointLabel::kGround, 0.0f));
    scan.ground.push_back(voxel(1.25f, 0.25f, PointLabel::kGround, 0.0f));  // under the canopy
    return scan;
}

TEST(DrivabilityMap, NonDrivableOverhangFreeUnknown) {
    DrivabilityMap map;
    map.Integrate(DrivabilityScan(), {});
    EXPECT_EQ(map.StateAt(0.25, 0.25), Drivability::kOccupied);
    EXPECT_EQ(map.StateAt(0.75, 0.25), Drivability::kFree);
    EXPECT_EQ(map.StateAt(1.25, 0.25), Drivability::kOverhang);
    EXPECT_EQ(map.StateAt(0.25, 1.25), Drivability::kUnknown);
    EXPECT_EQ(map.StateAt(500.0, 500.0), Drivability::kUnknown);
}

TEST(DrivabilityMap, FarObstaclesMarkNothingWhileFarGroundStillClears) {
    // Given a rover at (10, 0) facing +y, and a scan with an obstacle 20 m ahead and one
    // 30 m ahead (beyond max_obstacle_range_m), and ground 40 m ahead
    DrivabilityMap map;
    ASSERT_DOUBLE_EQ(map.params().max_obstacle_range_m, 25.0);
    ScanCloud scan;
    ScanVoxel v;
    v.count = 3;
    v.label = PointLabel::kNonDrivableObstacle;
    v.x_m = 20.0f;
    scan.obstacles.push_back(v);
    v.x_m = 30.0f;
    scan.obstacles.push_back(v);
    v.label = PointLabel::kGround;
    v.x_m = 40.0f;
    scan.ground.push_back(v);
    const Pose2 pose{10.0, 0.0, 0.5 * std::numbers::pi};
    map.Integrate(scan, pose);
    // Then the near obstacle is marked, the far one is not, and the far ground is free
    EXPECT_EQ(map.StateAt(10.25, 20.25), Drivability::kOccupied);
    EXPECT_EQ(map.StateAt(10.25, 30.25), Drivability::kUnknown);
    EXPECT_EQ(map.StateAt(10.25, 40.25), Drivability::kFree);
    // and a false obstacle the rover once marked is cleared by ground seen from afar
    ScanCloud near;
    v.label = PointLabel::kNonDrivableObstacle;
    v.x_m = 5.0f;
    near.obstacles.push_back(v);
    map.Integrate(near, {10.0, 25.0, 0.5 * std::numbers::pi});  // marks (10, 30)
    ASSERT_EQ(map.StateAt(10.25, 30.25), Drivability::kOccupied);
    ScanCloud far_ground;
    v.label = PointLabel::kGround;
    v.x_m = 30.0f;
    far_ground.ground.push_back(v);
    for (int k = 0; k < 4; ++k) map.Integrate(far_ground, pose);
    EXPECT_EQ(map.StateAt(10.25, 30.25), Drivability::kFree);
}

TEST(DrivabilityMap, PgmAndYamlFollowTheMapServerConvention) {
    GlobalMapParams grid;
    grid.growth_margin_cells = 1;
    DrivabilityMap map(grid);
    map.Integrate(DrivabilityScan(), {});
    const DrivabilityImage img = map.ToImage();
    // Cells x in [-0.5, 2.0), y in [-0.5, 1.0): 5 x 3 with the one-cell margin.
    ASSERT_EQ(img.image.cols, 5);
    ASSERT_EQ(img.image.rows, 3);
    EXPECT_DOUBLE_EQ(img.origin_x_m, -0.5);
    EXPECT_DOUBLE_EQ(img.origin_y_m, -0.5);
    // Raster row 1 (y in [0, 0.5)): occupied, free, overhang at columns 1, 2, 3.
    EXPECT_EQ(img.image.at<std::uint8_t>(1, 1), 0);
    EXPECT_EQ(img.image.at<std::uint8_t>(1, 2), 254);
    EXPECT_EQ(img.image.at<std::uint8_t>(1, 3), 230);
    EXPECT_EQ(img.image.at<std::uint8_t>(0, 0), 205);

    const std::string pgm = DrivabilityPgm(img);
    std::istringstream in(pgm);
    std::string magic, comment;
    int w = 0, h = 0, maxval = 0;
    in >> magic;
    in.get();
    if (in.peek() == '#') std::getline(in, comment);
    in >> w >> h >> maxval;
    in.get();
    EXPECT_EQ(magic, "P5");
    EXPECT_EQ(w, 5);
    EXPECT_EQ(h, 3);
    EXPECT_EQ(maxval, 255);
    const std::size_t data = static_cast<std::size_t>(in.tellg());
    ASSERT_EQ(pgm.size(), data + 15);
    // File row 0 is the top (highest y, raster row 2); raster row 1 is file row 1.
    EXPECT_EQ(static_cast<std::uint8_t>(pgm[data + 5 + 1]), 0);
    EXPECT_EQ(static_cast<std::uint8_t>(pgm[data + 5 + 3]), 230);
    for (int c = 0; c < 5; ++c) EXPECT_EQ(static_cast<std::uint8_t>(pgm[data + c]), 205);

    const std::string yaml = DrivabilityYaml(img, "map.pgm");
    EXPECT_NE(yaml.find("image: \"map.pgm\"\n"), std::string::npos);
    EXPECT_NE(yaml.find("resolution: 0.5\n"), std::string::npos);
    EXPECT_NE(yaml.find("origin: [-0.5, -0.5, 0.0]\n"), std::string::npos);
    EXPECT_NE(yaml.find("negate: 0\n"), std::string::npos);
    EXPECT_NE(yaml.find("occupied_thresh: 0.65\n"), std::string::npos);
    EXPECT_NE(yaml.find("free_thresh: 0.196\n"), std::string::npos);
    // map_server reads the overhang value as free: (255 - 230) / 255 < free_thresh.
    EXPECT_LT((255.0 - 230.0) / 255.0, 0.196);
}

}  // namespace
}  // namespace forager::estimation::slam

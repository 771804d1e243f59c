// World files and world generation: every shipped world loads, and any seed
// gives a valid world (samples and start inside the boundary, on drivable
// ground, clear of obstacles); bad files are rejected naming file and key.

#include "hal/sim/world/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>
#include <string>

#include "hal/sim/world/ray_caster.hpp"
#include "hal/sim/world/world_config.hpp"
#include "tests/unit/hal/sim_world/sim_world_test_support.hpp"

namespace forager::hal::sim {
namespace {

using testing::WorldFile;

int CountInterior(const World& world, ObjectKind kind) {
    int n = 0;
    for (const WorldObject& o : world.objects()) {
        if (o.kind == kind && world.boundary().SignedDistance(o.position.head<2>()) > 3.0) ++n;
    }
    return n;
}

class WorldFiles : public ::testing::TestWithParam<std::string> {};

TEST_P(WorldFiles, LoadAndGenerateValidWorldsForSeveralSeeds) {
    // Given the shipped world file
    const WorldConfig file = LoadWorldConfig(WorldFile(GetParam()));
    EXPECT_EQ(file.name, GetParam());
    for (std::uint64_t seed : {file.seed, std::uint64_t{1}, std::uint64_t{2}, std::uint64_t{99},
                               std::uint64_t{123456789}}) {
        SCOPED_TRACE("seed " + std::to_string(seed));
        WorldConfig config = file;
        config.seed = seed;
        // When a world is generated from it
        const World world = GenerateWorld(config);
        // Then it is valid and has the samples the file asks for
        const Status status = ValidateWorld(world);
        EXPECT_TRUE(status.ok()) << status.message();
        EXPECT_EQ(static_cast<int>(world.samples().size()), config.samples.count);
        for (std::uint32_t id : world.samples()) {
            const WorldObject& s = world.objects()[id];
            EXPECT_TRUE(world.InsideBoundary(s.position.x(), s.position.y()));
            EXPECT_GE(world.ObstacleClearance(s.position.x(), s.position.y()),
                      config.samples.obstacle_clearance_m - 1e-9);
            EXPECT_NEAR(s.position.z(), world.HeightAt(s.position.x(), s.position.y()), 1e-9);
        }
        const Pose2 start = world.start_pose();
        EXPECT_TRUE(world.InsideBoundary(start.x_m, start.y_m));
        EXPECT_FALSE(world.Collides(start.x_m, start.y_m, 0.6));
    }
}

INSTANTIATE_TEST_SUITE_P(AllWorlds, WorldFiles,
                         ::testing::Values("demo", "waterloo-park", "rectangle", "nsrrc"));

TEST(WorldFiles, SizesMatchThePaper) {
    const World demo = GenerateWorld(LoadWorldConfig(WorldFile("demo")));
    EXPECT_NEAR(demo.boundary().Area(), 26.0 * 26.0, 1.0);  // small: a mission in minutes
    EXPECT_EQ(demo.samples().size(), 3u);

    const World park = GenerateWorld(LoadWorldConfig(WorldFile("waterloo-park")));
    EXPECT_NEAR(park.boundary().Area(), 3600.0, 300.0);
    int perimeter_trees = 0;
    for (const WorldObject& o : park.objects()) {
        if (o.kind == ObjectKind::kTree &&
            park.boundary().SignedDistance(o.position.head<2>()) < 1.5) {
            ++perimeter_trees;
        }
    }
    EXPECT_GE(perimeter_trees, 20);                        // trees along the perimeter
    EXPECT_LE(CountInterior(park, ObjectKind::kTree), 3);  // mostly open

    const World rect = GenerateWorld(LoadWorldConfig(WorldFile("rectangle")));
    EXPECT_NEAR(rect.boundary().Area(), 11000.0, 500.0);
    int inside = 0;
    for (const WorldObject& o : rect.objects()) {
        if (o.kind != ObjectKind::kSample && o.kind != ObjectKind::kConfuser &&
            rect.boundary().SignedDistance(o.position.head<2>()) > 0.0) {
            ++inside;
        }
    }
    EXPECT_EQ(inside, 4);  // the four obstacles of the paper's region

    const World nsrrc = GenerateWorld(LoadWorldConfig(WorldFile("nsrrc")));
    EXPECT_NEAR(nsrrc.boundary().Area(), 80000.0, 2500.0);
    EXPECT_EQ(nsrrc.samples().size(), 10u);
    std::set<SampleClass> classes;
    for (std::uint32_t id : nsrrc.samples()) classes.insert(nsrrc.objects()[id].sample_class);
    EXPECT_EQ(classes.size(), 5u);  // all of Table 1
}

TEST(WorldGeneration, SameSeedSameWorldOtherSeedOtherWorld) {
    WorldConfig config = LoadWorldConfig(WorldFile("demo"));
    const World a = GenerateWorld(config);
    const World b = GenerateWorld(config);
    config.seed += 1;
    const World c = GenerateWorld(config);
    ASSERT_EQ(a.objects().size(), b.objects().size());
    for (std::size_t k = 0; k < a.objects().size(); ++k) {
        EXPECT_EQ(a.objects()[k].position, b.objects()[k].position);
    }
    EXPECT_EQ(a.HeightAt(7.3, 11.1), b.HeightAt(7.3, 11.1));
    EXPECT_NE(a.HeightAt(7.3, 11.1), c.HeightAt(7.3, 11.1));
    EXPECT_NE(a.objects()[a.samples()[0]].position, c.objects()[c.samples()[0]].position);
}

TEST(WorldGeneration, GroundTypesFollowTheEnvironment) {
    for (Environment env :
         {Environment::kGreenGrass, Environment::kSand, Environment::kPatchyBrownGrass}) {
        WorldConfig config = LoadWorldConfig(WorldFile("demo"));
        config.environment = env;
        const World world = GenerateWorld(config);
        int counts[3] = {0, 0, 0};
        for (double x = 0.25; x < 40.0; x += 0.5) {
            for (double y = 0.25; y < 40.0; y += 0.5) {
                ++counts[static_cast<int>(world.GroundTypeAt(x, y))];
            }
        }
        const int total = counts[0] + counts[1] + counts[2];
        SCOPED_TRACE(ToString(env));
        switch (env) {
            case Environment::kGreenGrass:
                EXPECT_GT(counts[static_cast<int>(GroundType::kGreenGrass)], 0.7 * total);
                break;
            case Environment::kSand:
                EXPECT_GT(counts[static_cast<int>(GroundType::kSand)], 0.7 * total);
                break;
            case Environment::kPatchyBrownGrass:
                EXPECT_GT(counts[static_cast<int>(GroundType::kBrownGrass)], 0.3 * total);
                EXPECT_GT(counts[static_cast<int>(GroundType::kGreenGrass)], 0.2 * total);
                break;
        }
    }
}

TEST(WorldGeneration, TreesCanBeDrivenUnder) {
    const World world = GenerateWorld(LoadWorldConfig(WorldFile("waterloo-park")));
    int trees = 0;
    for (const WorldObject& o : world.objects()) {
        if (o.kind != ObjectKind::kTree) continue;
        ++trees;
        EXPECT_GE(o.clearance_height_m, 2.0);
        ASSERT_EQ(o.primitive_count, 2u);
        const Primitive& canopy = world.primitives()[o.first_primitive + 1];
        EXPECT_GE(canopy.center.z() - canopy.half_size.z() - o.position.z(), 2.0 - 1e-9);
        // Only the trunk blocks the rover.
        EXPECT_NEAR(o.footprint.radius_m, world.primitives()[o.first_primitive].half_size.x(),
                    1e-12);
    }
    EXPECT_GT(trees, 0);
}

TEST(WorldConfig, ErrorsNameFileLineAndKey) {
    try {
        ParseWorldConfig("name: x\nobstacles:\n  trees: {count: -2}\n", "bad.yaml");
        FAIL() << "no error";
    } catch (const WorldConfigError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("bad.yaml:3"), std::string::npos) << m;
        EXPECT_NE(m.find("obstacles.trees.count"), std::string::npos) << m;
    }
    try {
        ParseWorldConfig("name: x\nterrain:\n  cell_sise_m: 0.5\n", "typo.yaml");
        FAIL() << "no error";
    } catch (const WorldConfigError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("typo.yaml"), std::string::npos) << m;
        EXPECT_NE(m.find("terrain.cell_sise_m"), std::string::npos) << m;
        EXPECT_NE(m.find("unknown key"), std::string::npos) << m;
    }
    try {
        ParseWorldConfig("environment: moon\n", "env.yaml");
        FAIL() << "no error";
    } catch (const WorldConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("environment"), std::string::npos) << e.what();
    }
    EXPECT_THROW(LoadWorldConfig("/no/such/world.yaml"), WorldConfigError);
}

TEST(WorldConfig, ImpossibleWorldIsReportedWithTheKey) {
    WorldConfig config = testing::EmptyConfig(10.0);
    config.source = "crowded.yaml";
    config.obstacles.trees.push_back({});
    config.obstacles.trees[0].count = 500;
    config.obstacles.trees[0].min_gap_m = 3.0;
    try {
        GenerateWorld(config);
        FAIL() << "no error";
    } catch (const WorldConfigError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("crowded.yaml"), std::string::npos) << m;
        EXPECT_NE(m.find("obstacles.trees[0].count"), std::string::npos) << m;
    }
}

TEST(WorldQuery, PlanarTerrainIsExact) {
    const World world = GenerateWorld(testing::EmptyConfig(40.0, 5.0, -3.0));
    const double gx = std::tan(5.0 * std::numbers::pi / 180.0),
                 gy = std::tan(-3.0 * std::numbers::pi / 180.0);
    for (double x : {1.3, 17.77, 33.1}) {
        for (double y : {0.4, 20.0, 39.9}) {
            EXPECT_NEAR(world.HeightAt(x, y), gx * x + gy * y, 1e-5);
            const Eigen::Vector3d n = world.NormalAt(x, y);
            EXPECT_NEAR(n.x(), -gx / std::sqrt(1 + gx * gx + gy * gy), 1e-5);
        }
    }
}

}  // namespace
}  // namespace forager::hal::sim

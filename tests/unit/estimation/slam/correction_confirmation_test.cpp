// SPC-SLAM's confirmation of large corrections (SpcSlamParams::confirm_revolutions):
// a correction the odometry's ordinary error cannot explain is taken only when the
// following registrations imply the same one; a single registration that jumps is not.

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "estimation/slam/spc_slam.hpp"
#include "tests/unit/estimation/slam/slam_test_support.hpp"

namespace forager::estimation::slam {
namespace {

using testing::MakeForestWorld;
using testing::SimulateScan;

class CorrectionConfirmation : public ::testing::Test {
  protected:
    CorrectionConfirmation()
        : world_(MakeForestWorld(31, 80.0, {{40.0, 40.0}, {45.0, 40.0}}, 3.0, 60)),
          caster_(world_) {}

    // Registers one scan per entry of `scan_poses` while the odometry stays at kStart,
    // with the odometry bound off so that only the confirmation decides.
    std::vector<SlamStepResult> Run(const std::vector<Pose2>& scan_poses, int confirmations) {
        std::mt19937 rng(9);
        SpcSlamParams params;
        params.odometry_slip_fraction = 0.0;
        params.odometry_turn_fraction = 0.0;
        params.confirm_revolutions = confirmations;
        SpcSlam slam(params);
        slam.Process(SimulateScan(caster_, kStart, 0, rng), kStart);
        slam.Process(SimulateScan(caster_, kStart, 1, rng), kStart);
        std::vector<SlamStepResult> results;
        for (std::size_t i = 0; i < scan_poses.size(); ++i) {
            results.push_back(slam.Process(
                SimulateScan(caster_, scan_poses[i], static_cast<std::uint64_t>(i + 2), rng),
                kStart));
        }
        return results;
    }

    static constexpr Pose2 kStart{40.0, 40.0, 0.0};
    hal::sim::World world_;
    hal::sim::RayCaster caster_;
};

TEST_F(CorrectionConfirmation, PersistentLargeCorrectionIsTakenOnceConfirmed) {
    // Given scans that all come from 0.8 m to the left of where the odometry says the rover is
    const Pose2 moved{40.0, 40.8, 0.0};
    const std::vector<SlamStepResult> r = Run({moved, moved, moved, moved}, 2);
    // Then the first two registrations are held and the prior stands,
    ASSERT_EQ(r.size(), 4u);
    for (int i = 0; i < 2; ++i) {
        EXPECT_EQ(r[i].verdict, RegistrationVerdict::kAwaitingConfirmation) << i;
        EXPECT_FALSE(r[i].registration_accepted) << i;
        EXPECT_LT(Se2Distance(r[i].pose, kStart), 0.05) << i;
        EXPECT_LT(Se2Distance(r[i].registered, moved), 0.05) << i;
    }
    // the third agrees with both and the pose moves to where the scans were taken,
    EXPECT_EQ(r[2].verdict, RegistrationVerdict::kAccepted);
    EXPECT_LT(Se2Distance(r[2].pose, moved), 0.05);
    // and from then on the correction is ordinary.
    EXPECT_EQ(r[3].verdict, RegistrationVerdict::kAccepted);
    EXPECT_LT(Se2Distance(r[3].pose, moved), 0.05);
}

TEST_F(CorrectionConfirmation, SingleJumpIsNotTaken) {
    // Given one scan from 0.8 m to the left among scans from where the odometry says
    const Pose2 moved{40.0, 40.8, 0.0};
    const std::vector<SlamStepResult> r = Run({kStart, moved, kStart, kStart, kStart}, 2);
    // Then the jump is held, never taken, and the pose stays on the truth throughout.
    ASSERT_EQ(r.size(), 5u);
    EXPECT_EQ(r[1].verdict, RegistrationVerdict::kAwaitingConfirmation);
    for (std::size_t i = 0; i < r.size(); ++i) {
        EXPECT_LT(Se2Distance(r[i].pose, kStart), 0.05) << i;
        if (i != 1) {
            EXPECT_EQ(r[i].verdict, RegistrationVerdict::kAccepted) << i;
        }
    }
}

TEST_F(CorrectionConfirmation, JumpsThatDisagreeConfirmNothing) {
    // Given scans from 0.8 m left, 0.8 m right and 0.8 m ahead in turn
    const Pose2 left{40.0, 40.8, 0.0}, right{40.0, 39.2, 0.0}, ahead{40.8, 40.0, 0.0};
    const std::vector<SlamStepResult> r = Run({left, right, ahead, left, right, ahead}, 2);
    // Then each is held in place of the last and none moves the pose.
    for (std::size_t i = 0; i < r.size(); ++i) {
        EXPECT_EQ(r[i].verdict, RegistrationVerdict::kAwaitingConfirmation) << i;
        EXPECT_LT(Se2Distance(r[i].pose, kStart), 0.05) << i;
    }
}

TEST_F(CorrectionConfirmation, WithoutConfirmationTheJumpIsTakenAtOnce) {
    // Given the rule off, the same single jump is taken at its revolution (the old behaviour).
    const Pose2 moved{40.0, 40.8, 0.0};
    const std::vector<SlamStepResult> r = Run({kStart, moved, kStart}, 0);
    ASSERT_EQ(r.size(), 3u);
    EXPECT_EQ(r[1].verdict, RegistrationVerdict::kAccepted);
    EXPECT_LT(Se2Distance(r[1].pose, moved), 0.05);
}

}  // namespace
}  // namespace forager::estimation::slam

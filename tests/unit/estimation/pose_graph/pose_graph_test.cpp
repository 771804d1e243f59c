// The pose-graph optimiser as the SLAM back end uses it: a loop closure pulls
// drifted odometry back together, the fixed vertex anchors the frame, a bad
// graph is refused without touching the estimates, and the robust loss keeps
// one wrong loop closure from bending the whole loop.
#include "estimation/slam/pose_graph.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

namespace est = forager::estimation;

namespace {

Eigen::Matrix3d Information(double sigma_xy_m, double sigma_theta_rad) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    m(0, 0) = m(1, 1) = 1.0 / (sigma_xy_m * sigma_xy_m);
    m(2, 2) = 1.0 / (sigma_theta_rad * sigma_theta_rad);
    return m;
}

// A square loop driven anticlockwise: `side` steps of 1 m per side, a 90 degree
// turn at each corner, back to the start. Ground truth in `truth`.
struct SquareLoop {
    est::PoseGraph graph;
    std::vector<est::Pose2> truth;
    std::int64_t last = 0;
};

SquareLoop MakeSquareLoop(int side, double noise_xy_m, double noise_theta_rad, bool with_closure) {
    SquareLoop loop;
    est::Pose2 pose;
    for (int k = 0; k < 4 * side; ++k) {
        loop.truth.push_back(pose);
        const bool corner = (k + 1) % side == 0;
        pose = est::Compose(pose, {1.0, 0.0, corner ? M_PI / 2 : 0.0});
    }
    std::mt19937 rng(7);
    std::normal_distribution<double> n_xy(0.0, noise_xy_m);
    std::normal_distribution<double> n_th(0.0, noise_theta_rad);
    const Eigen::Matrix3d info = Information(0.05, 0.01);
    est::Pose2 dead_reckoning;
    const auto count = static_cast<std::int64_t>(loop.truth.size());
    loop.graph.AddVertex(0, dead_reckoning);
    for (std::int64_t k = 1; k < count; ++k) {
        est::Pose2 z = est::Compose(est::Inverse(loop.truth[k - 1]), loop.truth[k]);
        z.x_m += n_xy(rng);
        z.y_m += n_xy(rng);
        z.theta_rad += n_th(rng);
        dead_reckoning = est::Compose(dead_reckoning, z);
        loop.graph.AddVertex(k, dead_reckoning);
        loop.graph.AddEdge({k - 1, k, z, info});
    }
    loop.last = count - 1;
    if (with_closure) {
        // The last pose seen from the first: exact, as a good registration gives.
        loop.graph.AddEdge(
            {0, loop.last, est::Compose(est::Inverse(loop.truth[0]), loop.truth[loop.last]), info});
    }
    return loop;
}

double LoopError(const SquareLoop& loop) {
    const est::Pose2& end = loop.graph.vertices().at(loop.last);
    const est::Pose2& want = loop.truth[static_cast<std::size_t>(loop.last)];
    return std::hypot(end.x_m - want.x_m, end.y_m - want.y_m);
}

// A clean loop (tiny odometry noise, a correct closure) plus one wrong
// closure claiming vertex 10 is 3 m beside vertex 30.
SquareLoop LoopWithOneWrongClosure() {
    SquareLoop loop = MakeSquareLoop(10, 0.002, 0.001, true);
    loop.graph.AddEdge({10, 30, {0.0, 3.0, 0.0}, Information(0.05, 0.01)});
    return loop;
}

double WorstPositionError(const SquareLoop& loop) {
    double worst = 0.0;
    for (const auto& [id, p] : loop.graph.vertices()) {
        const auto& t = loop.truth[static_cast<std::size_t>(id)];
        worst = std::max(worst, std::hypot(p.x_m - t.x_m, p.y_m - t.y_m));
    }
    return worst;
}

}  // namespace

TEST(PoseGraph, LoopClosureRemovesOdometryDrift) {
    // Given a 40-pose square loop with noisy odometry and one loop closure
    SquareLoop loop = MakeSquareLoop(10, 0.02, 0.02, true);
    const double error_before = LoopError(loop);
    const double chi2_before = loop.graph.Chi2();
    ASSERT_GT(error_before, 0.1);

    // When it is optimised
    const est::PoseGraphSummary s = loop.graph.Optimize();

    // Then the end of the loop is back near the truth and the chi-square dropped
    ASSERT_TRUE(s.solved) << s.message;
    EXPECT_TRUE(s.converged) << s.message;
    EXPECT_GT(s.iterations, 0);
    EXPECT_DOUBLE_EQ(s.chi2_initial, chi2_before);
    EXPECT_LT(s.chi2_final, 0.2 * s.chi2_initial);
    EXPECT_NEAR(s.chi2_final, loop.graph.Chi2(), 1e-9);
    EXPECT_LT(LoopError(loop), 0.3 * error_before);
    EXPECT_LT(LoopError(loop), 0.1);
}

TEST(PoseGraph, Chi2IsTheInformationWeightedSquaredError) {
    // Given two vertices 1 m apart and an edge measuring 1.1 m with a rotated frame
    est::PoseGraph g;
    g.AddVertex(0, {0.0, 0.0, 0.0});
    g.AddVertex(1, {1.0, 0.0, 0.1});
    Eigen::Matrix3d info;
    info << 4.0, 1.0, 0.0, 1.0, 9.0, 0.0, 0.0, 0.0, 100.0;
    g.AddEdge({0, 1, {1.1, 0.0, 0.0}, info});

    // Then chi2 = e' Omega e with e = Z^-1 * (Xi^-1 Xj) as g2o computes it
    const Eigen::Vector3d e = est::EdgeError(g.vertices().at(0), g.vertices().at(1), {1.1, 0, 0});
    EXPECT_NEAR(e[0], -0.1, 1e-12);
    EXPECT_NEAR(e[2], 0.1, 1e-12);
    EXPECT_NEAR(g.Chi2(), e.dot(info * e), 1e-12);
    EXPECT_NEAR(g.Chi2(), 4.0 * 0.01 + 100.0 * 0.01, 1e-12);
}

TEST(PoseGraph, AngleErrorIsNormalised) {
    // Given poses at +179 and -179 degrees and an edge measuring no rotation
    est::PoseGraph g;
    g.AddVertex(0, {0.0, 0.0, M_PI - 0.01});
    g.AddVertex(1, {0.0, 0.0, -M_PI + 0.01});
    g.AddEdge({0, 1, {0.0, 0.0, 0.0}, Eigen::Matrix3d::Identity()});
    // Then the angle error is 0.02 rad, not 2 pi - 0.02
    EXPECT_NEAR(g.Chi2(), 0.02 * 0.02, 1e-12);
}

TEST(PoseGraph, FixedVertexStaysWhereItIs) {
    // Given a loop whose middle vertex is fixed
    SquareLoop loop = MakeSquareLoop(5, 0.02, 0.02, true);
    const est::Pose2 anchor = loop.graph.vertices().at(7);
    loop.graph.SetFixed(7);
    const est::Pose2 first = loop.graph.vertices().at(0);

    // When it is optimised
    ASSERT_TRUE(loop.graph.Optimize().solved);

    // Then the fixed vertex has not moved, and the first (not fixed) has
    const est::Pose2& after = loop.graph.vertices().at(7);
    EXPECT_DOUBLE_EQ(after.x_m, anchor.x_m);
    EXPECT_DOUBLE_EQ(after.y_m, anchor.y_m);
    EXPECT_DOUBLE_EQ(after.theta_rad, anchor.theta_rad);
    const est::Pose2& moved = loop.graph.vertices().at(0);
    EXPECT_GT(std::hypot(moved.x_m - first.x_m, moved.y_m - first.y_m), 1e-4);
}

TEST(PoseGraph, FirstVertexIsFixedWhenNoneIs) {
    // Given a loop with no fixed vertex, whose first vertex is off the origin
    SquareLoop loop = MakeSquareLoop(5, 0.02, 0.02, true);
    loop.graph.AddVertex(0, {0.5, -0.25, 0.1});
    ASSERT_TRUE(loop.graph.Optimize().solved);
    // Then the first vertex keeps its estimate: it defines the frame
    const est::Pose2& v0 = loop.graph.vertices().at(0);
    EXPECT_DOUBLE_EQ(v0.x_m, 0.5);
    EXPECT_DOUBLE_EQ(v0.y_m, -0.25);
    EXPECT_DOUBLE_EQ(v0.theta_rad, 0.1);
}

TEST(PoseGraph, EdgeToMissingVertexFailsAndChangesNothing) {
    // Given a drifted loop plus an edge to a vertex that was never added
    SquareLoop loop = MakeSquareLoop(5, 0.02, 0.02, true);
    loop.graph.AddEdge({3, 99, {1.0, 0.0, 0.0}, Eigen::Matrix3d::Identity()});
    const auto before = loop.graph.vertices();

    // When it is optimised
    const est::PoseGraphSummary s = loop.graph.Optimize();

    // Then it refuses, says which vertex, and leaves every estimate alone
    EXPECT_FALSE(s.solved);
    EXPECT_FALSE(s.converged);
    EXPECT_NE(s.message.find("99"), std::string::npos) << s.message;
    for (const auto& [id, p] : loop.graph.vertices()) {
        EXPECT_EQ(p.x_m, before.at(id).x_m);
        EXPECT_EQ(p.theta_rad, before.at(id).theta_rad);
    }
}

TEST(PoseGraph, SelfLoopAndNonFiniteInputsAreRefused) {
    est::PoseGraph g;
    g.AddVertex(0, {});
    g.AddVertex(1, {1.0, 0.0, 0.0});
    g.AddEdge({0, 0, {0.0, 0.0, 0.0}, Eigen::Matrix3d::Identity()});
    EXPECT_FALSE(g.Optimize().solved);
    EXPECT_NE(g.Validate().find("itself"), std::string::npos);

    est::PoseGraph h;
    h.AddVertex(0, {});
    h.AddVertex(1, {std::nan(""), 0.0, 0.0});
    h.AddEdge({0, 1, {1.0, 0.0, 0.0}, Eigen::Matrix3d::Identity()});
    EXPECT_FALSE(h.Optimize().solved);
}

TEST(PoseGraph, RobustLossDownweightsOneWrongLoopClosure) {
    // Given a clean loop (tiny odometry noise, a correct closure) plus one wrong
    // closure claiming vertex 10 is 3 m beside vertex 30
    SquareLoop plain = LoopWithOneWrongClosure();
    SquareLoop robust = LoopWithOneWrongClosure();

    // When one copy is optimised by least squares and the other under a Huber loss
    est::PoseGraphOptions huber;
    huber.robust_loss_width = 1.0;
    ASSERT_TRUE(plain.graph.Optimize().solved);
    const est::PoseGraphSummary s = robust.graph.Optimize(huber);
    ASSERT_TRUE(s.solved) << s.message;

    // Then least squares bends the loop towards the wrong edge and the robust
    // solution stays much closer to the truth
    EXPECT_GT(WorstPositionError(plain), 0.3);
    EXPECT_LT(WorstPositionError(robust), 0.5 * WorstPositionError(plain));
}

TEST(PoseGraph, CauchyLossRejectsAWrongLoopClosureMoreThanHuber) {
    // Given two copies of the loop with one wrong closure
    SquareLoop huber_loop = LoopWithOneWrongClosure();
    SquareLoop cauchy_loop = LoopWithOneWrongClosure();

    // When one is optimised under Huber and the other under Cauchy, both of width 1
    est::PoseGraphOptions huber;
    huber.robust_loss_width = 1.0;
    est::PoseGraphOptions cauchy = huber;
    cauchy.robust_loss = est::RobustLoss::kCauchy;
    ASSERT_TRUE(huber_loop.graph.Optimize(huber).solved);
    const est::PoseGraphSummary s = cauchy_loop.graph.Optimize(cauchy);
    ASSERT_TRUE(s.solved) << s.message;

    // Then Cauchy's falling influence leaves the loop closer to the truth than
    // Huber's constant pull does
    std::printf("worst position error: huber %.3f m, cauchy %.3f m\n",
                WorstPositionError(huber_loop), WorstPositionError(cauchy_loop));
    EXPECT_LT(WorstPositionError(cauchy_loop), 0.05);
    EXPECT_LT(WorstPositionError(cauchy_loop), 0.5 * WorstPositionError(huber_loop));
    EXPECT_STREQ(est::ToString(est::RobustLoss::kCauchy), "cauchy");
}

TEST(PoseGraph, EmptyGraphAndAddVertexReplaces) {
    est::PoseGraph g;
    EXPECT_TRUE(g.Optimize().solved);
    g.AddVertex(4, {1.0, 2.0, 7.0});
    EXPECT_NEAR(g.vertices().at(4).theta_rad, 7.0 - 2.0 * M_PI, 1e-12);
    g.AddVertex(4, {3.0, 2.0, 0.0});
    EXPECT_EQ(g.vertices().size(), 1u);
    EXPECT_EQ(g.vertices().at(4).x_m, 3.0);
    EXPECT_TRUE(g.HasVertex(4));
    EXPECT_FALSE(g.HasVertex(5));
}

TEST(Se2, ComposeInverseAndNormalise) {
    const est::Pose2 a{1.0, 2.0, 0.7};
    const est::Pose2 i = est::Compose(a, est::Inverse(a));
    EXPECT_NEAR(i.x_m, 0.0, 1e-12);
    EXPECT_NEAR(i.y_m, 0.0, 1e-12);
    EXPECT_NEAR(i.theta_rad, 0.0, 1e-12);
    EXPECT_NEAR(est::NormalizeAngle(-M_PI), M_PI, 1e-12);
    EXPECT_NEAR(est::NormalizeAngle(3.0 * M_PI / 2), -M_PI / 2, 1e-12);
    // An indefinite information matrix still gives a real square root
    Eigen::Matrix3d bad = Eigen::Matrix3d::Identity();
    bad(2, 2) = -1.0;
    EXPECT_TRUE(est::SqrtInformation(bad).allFinite());
}

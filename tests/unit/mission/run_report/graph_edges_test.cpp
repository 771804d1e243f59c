// The run report's check of the final pose graph against the truth (report.json's
// graph_*_edges): each edge's measured relative pose against the truth's between the two
// keyframes' times, counted per kind.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "mission/run_report.hpp"

namespace forager::mission {
namespace {

// The truth: 40 s at 1 m/s along x, then 40 s at 1 m/s along y after a quarter turn at
// (40, 0); sampled every 0.5 s like the mission's trace.
RunRecord RecordWithTruth() {
    RunRecord r;
    for (int i = 0; i <= 160; ++i) {
        const double t = 0.5 * i;
        if (t <= 40.0) {
            r.truth.push_back({t, t, 0.0, 0.0});
        } else {
            r.truth.push_back({t, 40.0, t - 40.0, M_PI / 2});
        }
    }
    return r;
}

GraphEdgeRecord Edge(double from_t_s, double to_t_s, double x_m, double y_m, double theta_rad,
                     GraphEdgeKind kind) {
    GraphEdgeRecord e;
    e.from_t_s = from_t_s;
    e.to_t_s = to_t_s;
    e.x_m = x_m;
    e.y_m = y_m;
    e.theta_rad = theta_rad;
    e.kind = kind;
    return e;
}

TEST(RunReportGraphEdges, EdgesThatDisagreeWithTheTruthAreCountedPerKind) {
    RunRecord r = RecordWithTruth();
    // Given a right sequential edge (10 m ahead), a sequential edge 0.8 m short, a right loop
    // edge across the turn (from (10, 0) heading x to (40, 20) heading y: 30 m ahead, 20 m
    // left, a quarter turn), the same loop edge turned by 0.05 rad, and a chain edge 0.3 m
    // off (within the 0.5 m rule)
    r.graph_edges = {
        Edge(0.0, 10.0, 10.0, 0.0, 0.0, GraphEdgeKind::kSequential),
        Edge(10.0, 20.0, 9.2, 0.0, 0.0, GraphEdgeKind::kSequential),
        Edge(10.0, 60.0, 30.0, 20.0, M_PI / 2, GraphEdgeKind::kLoop),
        Edge(10.0, 60.0, 30.0, 20.0, M_PI / 2 + 0.05, GraphEdgeKind::kLoop),
        Edge(20.0, 30.0, 10.3, 0.0, 0.0, GraphEdgeKind::kChain),
    };
    const RunSummary s = Summarise(r);
    // Then each kind has its count and the wrong ones are named,
    EXPECT_EQ(s.sequential_edges.edges, 2);
    EXPECT_EQ(s.sequential_edges.off_truth, 1);
    EXPECT_EQ(s.loop_edges.edges, 2);
    EXPECT_EQ(s.loop_edges.off_truth, 1);
    EXPECT_EQ(s.chain_edges.edges, 1);
    EXPECT_EQ(s.chain_edges.off_truth, 0);
    // and report.json says so.
    const std::string json = ReportJson(r, s);
    EXPECT_NE(json.find("\"graph_loop_edges\": {\"edges\": 2, \"off_truth\": 1}"),
              std::string::npos)
        << json;
    EXPECT_NE(json.find("\"graph_chain_edges\": {\"edges\": 1, \"off_truth\": 0}"),
              std::string::npos);
}

TEST(RunReportGraphEdges, HeadingsAcrossPlusMinusPiAreCompared) {
    // Given a rover heading -x (yaw pi, sampled as -pi and +pi alternately) and an edge 5 m
    // straight ahead with no turn
    RunRecord r;
    for (int i = 0; i <= 20; ++i) {
        r.truth.push_back({0.5 * i, -0.5 * i, 0.0, (i % 2 ? -1.0 : 1.0) * (M_PI - 1e-4)});
    }
    r.graph_edges = {Edge(1.0, 6.0, 5.0, 0.0, 0.0, GraphEdgeKind::kSequential)};
    // Then it agrees with the truth.
    EXPECT_EQ(Summarise(r).sequential_edges.off_truth, 0);
}

TEST(RunReportGraphEdges, WithoutTruthTheEdgesAreCountedAndNoneJudged) {
    RunRecord r;
    r.graph_edges = {Edge(0.0, 10.0, 10.0, 0.0, 0.0, GraphEdgeKind::kLoop)};
    const RunSummary s = Summarise(r);
    EXPECT_EQ(s.loop_edges.edges, 1);
    EXPECT_EQ(s.loop_edges.off_truth, -1);
    EXPECT_EQ(s.chain_edges.off_truth, -1);
}

}  // namespace
}  // namespace forager::mission

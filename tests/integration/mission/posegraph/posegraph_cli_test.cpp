// `forager posegraph` as a user runs it: a small edge-only file is chained
// from odometry, optimised, its chi-square printed and the result written as
// g2o; bad lines are reported by number; bad arguments give exit code 2.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/integration/mission/forager_process.hpp"

namespace {

using Result = forager::testing::ForagerResult;
using forager::testing::RunForager;

std::filesystem::path TempDir(const std::string& name) {
    return forager::testing::FreshTempDir("posegraph", name);
}

// The number after "label: " on its own line of the output.
double Field(const std::string& output, const std::string& label) {
    const auto at = output.find("\n" + label + ": ");
    if (at == std::string::npos) return -1.0;
    return std::stod(output.substr(at + label.size() + 3));
}

}  // namespace

TEST(ForagerPosegraph, OptimisesAnEdgeOnlyFileAndWritesG2o) {
    // Given a square of odometry edges that does not close, a loop closure, and one bad line
    const auto dir = TempDir("square");
    const auto in = dir / "square.g2o";
    {
        std::ofstream f(in);
        f << "EDGE_SE2 0 1 1.05 0 1.60 100 0 0 100 0 1000\n"
             "EDGE_SE2 1 2 0.98 0.02 1.55 100 0 0 100 0 1000\n"
             "EDGE_SE2 2 3 1.02 0 1.58 100 0 0 100 0 1000\n"
             "EDGE_SE2 3 4 this is not a number\n"
             "EDGE_SE2 3 0 1 0 1.5707963 100 0 0 100 0 1000\n";
    }
    const auto out = dir / "out.g2o";

    // When optimised with the command
    const Result r = RunForager("posegraph " + in.string() + " -o " + out.string() +
                                " --iterations 50");

    // Then it reports the work, the skipped line, a lower chi-square, and writes the graph
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("square.g2o:4: skipped"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("initialisation: odometry"), std::string::npos) << r.output;
    EXPECT_EQ(Field(r.output, "vertices"), 4.0) << r.output;
    EXPECT_EQ(Field(r.output, "edges"), 4.0) << r.output;
    const double chi2_initial = Field(r.output, "chi2 initial");
    const double chi2_final = Field(r.output, "chi2 final");
    EXPECT_GT(chi2_initial, 0.0) << r.output;
    EXPECT_LT(chi2_final, chi2_initial) << r.output;
    EXPECT_GE(Field(r.output, "iterations"), 1.0) << r.output;
    EXPECT_GE(Field(r.output, "seconds"), 0.0) << r.output;
    std::ifstream written(out);
    std::stringstream text;
    text << written.rdbuf();
    EXPECT_NE(text.str().find("VERTEX_SE2 3 "), std::string::npos) << text.str();
    EXPECT_NE(text.str().find("EDGE_SE2 3 0 "), std::string::npos) << text.str();
}

TEST(ForagerPosegraph, ReadsTheRealToroFile) {
    const auto path = std::filesystem::path(FORAGER_DATA_DIR) / "posegraph" / "FR079_P_toro.graph";
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "data set missing: " << path;
    const auto dir = TempDir("fr079");
    const Result r = RunForager("posegraph " + path.string() + " --init odometry --tum " +
                                (dir / "fr079.tum").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(Field(r.output, "vertices"), 989.0) << r.output;
    EXPECT_LT(Field(r.output, "chi2 final"), 42.0) << r.output;
    EXPECT_TRUE(std::filesystem::exists(dir / "fr079.tum"));
}

TEST(ForagerPosegraph, BadArgumentsAndMissingFiles) {
    // Each run starts the whole executable: a few cases only.
    Result r = RunForager("posegraph");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("usage: forager posegraph"), std::string::npos) << r.output;
    r = RunForager("posegraph a.g2o --init magic");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("--init"), std::string::npos) << r.output;
    r = RunForager("posegraph a.g2o --robust-loss tukey");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("not huber or cauchy"), std::string::npos) << r.output;
    r = RunForager("posegraph /nonexistent/graph.g2o");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("cannot open"), std::string::npos) << r.output;
}

TEST(ForagerPosegraph, GraphWithAnUnreachableVertexFails) {
    // Given two edges that share no vertex: 10 and 11 cannot be placed
    const auto dir = TempDir("split");
    const auto in = dir / "split.g2o";
    {
        std::ofstream f(in);
        f << "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE_SE2 10 11 1 0 0 1 0 0 1 0 1\n";
    }
    const Result r = RunForager("posegraph " + in.string());
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("missing vertex"), std::string::npos) << r.output;
}

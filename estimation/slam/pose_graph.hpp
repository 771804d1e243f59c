#pragma once
// 2-D pose graph (the paper's section 2.6): vertices in SE(2), relative-pose
// edges with 3x3 information matrices, optimised with Ceres under a robust
// loss. Pure values: file formats are read and written by
// estimation/slam/pose_graph_io.hpp from and to strings.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace forager::estimation {

// x, y in metres, theta in radians (normalised to (-pi, pi]).
struct Pose2 {
    double x_m = 0.0;
    double y_m = 0.0;
    double theta_rad = 0.0;
};

// measurement = pose(from)^-1 * pose(to), as g2o's EDGE_SE2.
struct PoseGraphEdge {
    std::int64_t from = 0;
    std::int64_t to = 0;
    Pose2 measurement;
    Eigen::Matrix3d information = Eigen::Matrix3d::Identity();  // order x, y, theta
};

// The robust kernel on each edge's whitened residual. Huber's influence
// stays linear beyond its width, so an edge metres off still pulls the graph
// with constant force; Cauchy's falls off (redescends), so such an edge
// counts for little once the others disagree with it.
enum class RobustLoss : std::uint8_t { kHuber, kCauchy };
const char* ToString(RobustLoss loss);

struct PoseGraphOptions {
    int max_iterations = 100;
    // Robust loss width on the whitened residual (sqrt of chi-square units);
    // 0 disables the robust loss.
    double robust_loss_width = 0.0;
    double function_tolerance = 1e-9;
    // Levenberg-Marquardt starts with damping 1 / radius (relative to the
    // normal equations' diagonal): a large radius starts like Gauss-Newton, as
    // g2o does; failed steps raise the damping. From odometry on MIT this
    // takes 28 iterations instead of 400+ at Ceres' default of 1e4.
    double initial_trust_region_radius = 1e8;
    int threads = 1;
    RobustLoss robust_loss = RobustLoss::kHuber;  // the kernel robust_loss_width sets
};

struct PoseGraphSummary {
    double chi2_initial = 0.0;  // sum over edges of e' * Omega * e, as g2o reports
    double chi2_final = 0.0;
    int iterations = 0;
    double seconds = 0.0;
    bool converged = false;  // the solver met a tolerance (not just the iteration limit)
    // The estimates were updated: false when the graph is invalid (see
    // PoseGraph::Validate) or the solver failed; the vertices are then unchanged.
    bool solved = false;
    std::string message;  // the solver's report line, for logs
};

// Angle in (-pi, pi].
double NormalizeAngle(double angle_rad);
// a * b in SE(2), and a^-1.
Pose2 Compose(const Pose2& a, const Pose2& b);
Pose2 Inverse(const Pose2& a);
// The edge error g2o's EDGE_SE2 uses: toVector(measurement^-1 * (from^-1 * to)),
// angle normalised; chi2 of the edge = e' * information * e.
Eigen::Vector3d EdgeError(const Pose2& from, const Pose2& to, const Pose2& measurement);
// S with S' * S = information (Cholesky; the non-negative eigen part when the
// matrix is not positive definite), so |S * e|^2 is the edge's chi-square.
Eigen::Matrix3d SqrtInformation(const Eigen::Matrix3d& information);

class PoseGraph {
  public:
    // Adding an existing id replaces its estimate.
    void AddVertex(std::int64_t id, const Pose2& estimate);
    bool HasVertex(std::int64_t id) const;
    // Edges may name vertices added later; Optimize() checks.
    void AddEdge(const PoseGraphEdge& edge);
    // Fixed vertices are held constant (the first vertex is fixed when none is).
    void SetFixed(std::int64_t id, bool fixed = true);
    bool IsFixed(std::int64_t id) const;
    std::vector<std::int64_t> FixedIds() const;  // ascending
    void Clear();

    const std::map<std::int64_t, Pose2>& vertices() const { return vertices_; }
    const std::vector<PoseGraphEdge>& edges() const { return edges_; }

    // Chi-square of the current estimates (edges naming missing vertices are
    // left out), without any robust kernel.
    double Chi2() const;
    // Empty when Optimize() can run; otherwise why not (the first problem
    // found: an edge naming a missing vertex, a self-loop edge, a non-finite
    // number).
    std::string Validate() const;
    // Optimises the vertex estimates in place. Edges naming missing vertices
    // make it fail with a message and change nothing.
    PoseGraphSummary Optimize(const PoseGraphOptions& options = {});

  private:
    std::map<std::int64_t, Pose2> vertices_;
    std::vector<PoseGraphEdge> edges_;
    std::map<std::int64_t, bool> fixed_;
};

}  // namespace forager::estimation

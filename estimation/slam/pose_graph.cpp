#include "estimation/slam/pose_graph.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <ceres/ceres.h>

namespace forager::estimation {

const char* ToString(RobustLoss loss) {
    switch (loss) {
        case RobustLoss::kHuber:
            return "huber";
        case RobustLoss::kCauchy:
            return "cauchy";
    }
    return "huber";
}

double NormalizeAngle(double angle_rad) {
    if (!std::isfinite(angle_rad)) return angle_rad;
    double a = std::remainder(angle_rad, 2.0 * M_PI);  // [-pi, pi]
    if (a <= -M_PI) a += 2.0 * M_PI;
    return a;
}

Pose2 Compose(const Pose2& a, const Pose2& b) {
    const double c = std::cos(a.theta_rad);
    const double s = std::sin(a.theta_rad);
    return {a.x_m + c * b.x_m - s * b.y_m, a.y_m + s * b.x_m + c * b.y_m,
            NormalizeAngle(a.theta_rad + b.theta_rad)};
}

Pose2 Inverse(const Pose2& a) {
    const double c = std::cos(a.theta_rad);
    const double s = std::sin(a.theta_rad);
    return {-c * a.x_m - s * a.y_m, s * a.x_m - c * a.y_m, NormalizeAngle(-a.theta_rad)};
}

Eigen::Vector3d EdgeError(const Pose2& from, const Pose2& to, const Pose2& measurement) {
    // g2o's EDGE_SE2: e = toVector(Z^-1 * (Xi^-1 * Xj)).
    const Pose2 e = Compose(Inverse(measurement), Compose(Inverse(from), to));
    return {e.x_m, e.y_m, e.theta_rad};
}

Eigen::Matrix3d SqrtInformation(const Eigen::Matrix3d& information) {
    const Eigen::Matrix3d symmetric = 0.5 * (information + information.transpose());
    const Eigen::LLT<Eigen::Matrix3d> llt(symmetric);
    if (llt.info() == Eigen::Success) return llt.matrixU();  // U' U = Omega
    // Semi-definite (or indefinite) information: keep the non-negative part,
    // so the whitened residual is still an honest square root of a chi-square.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(symmetric);
    const Eigen::Vector3d root = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    return root.asDiagonal() * eig.eigenvectors().transpose();
}

namespace {

// Whitened SE(2) relative-pose residual r = S * e with S' S = Omega, e as
// EdgeError. Parameters: [x, y, theta] of the from and to vertices. Analytic
// Jacobians: the problem is small per edge and this is the inner loop.
class RelativePoseCost final : public ceres::SizedCostFunction<3, 3, 3> {
  public:
    RelativePoseCost(const Pose2& measurement, const Eigen::Matrix3d& sqrt_information)
        : measurement_(measurement), sqrt_information_(sqrt_information) {
        const double c = std::cos(measurement.theta_rad);
        const double s = std::sin(measurement.theta_rad);
        rz_t_ << c, s, -s, c;
    }

    bool Evaluate(double const* const* parameters, double* residuals,
                  double** jacobians) const override {
        const double* pi = parameters[0];
        const double* pj = parameters[1];
        const double ci = std::cos(pi[2]);
        const double si = std::sin(pi[2]);
        Eigen::Matrix2d ri_t;
        ri_t << ci, si, -si, ci;
        const Eigen::Vector2d d(pj[0] - pi[0], pj[1] - pi[1]);
        const Eigen::Vector2d t_meas(measurement_.x_m, measurement_.y_m);
        Eigen::Vector3d e;
        e.head<2>() = rz_t_ * (ri_t * d - t_meas);
        e[2] = NormalizeAngle(pj[2] - pi[2] - measurement_.theta_rad);
        Eigen::Map<Eigen::Vector3d> r(residuals);
        r = sqrt_information_ * e;
        if (jacobians == nullptr) return true;

        const Eigen::Matrix2d a = rz_t_ * ri_t;
        Eigen::Matrix2d dri_t;  // d(Ri') / d(theta_i)
        dri_t << -si, ci, -ci, -si;
        if (jacobians[0] != nullptr) {
            Eigen::Matrix3d j = Eigen::Matrix3d::Zero();
            j.topLeftCorner<2, 2>() = -a;
            j.block<2, 1>(0, 2) = rz_t_ * dri_t * d;
            j(2, 2) = -1.0;
            Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> out(jacobians[0]);
            out = sqrt_information_ * j;
        }
        if (jacobians[1] != nullptr) {
            Eigen::Matrix3d j = Eigen::Matrix3d::Zero();
            j.topLeftCorner<2, 2>() = a;
            j(2, 2) = 1.0;
            Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> out(jacobians[1]);
            out = sqrt_information_ * j;
        }
        return true;
    }

  private:
    Pose2 measurement_;
    Eigen::Matrix3d sqrt_information_;
    Eigen::Matrix2d rz_t_;  // R(measurement)'
};

bool Finite(const Pose2& p) {
    return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.theta_rad);
}

std::string EdgeName(std::size_t index, const PoseGraphEdge& e) {
    return "edge " + std::to_string(index) + " (" + std::to_string(e.from) + " -> " +
           std::to_string(e.to) + ")";
}

}  // namespace

void PoseGraph::AddVertex(std::int64_t id, const Pose2& estimate) {
    Pose2 p = estimate;
    p.theta_rad = NormalizeAngle(p.theta_rad);
    vertices_[id] = p;
}

bool PoseGraph::HasVertex(std::int64_t id) const { return vertices_.count(id) != 0; }

void PoseGraph::AddEdge(const PoseGraphEdge& edge) { edges_.push_back(edge); }

void PoseGraph::SetFixed(std::int64_t id, bool fixed) {
    if (fixed) {
        fixed_[id] = true;
    } else {
        fixed_.erase(id);
    }
}

bool PoseGraph::IsFixed(std::int64_t id) const {
    const auto it = fixed_.find(id);
    return it != fixed_.end() && it->second;
}

std::vector<std::int64_t> PoseGraph::FixedIds() const {
    std::vector<std::int64_t> ids;
    for (const auto& [id, fixed] : fixed_) {
        if (fixed) ids.push_back(id);
    }
    return ids;
}

void PoseGraph::Clear() {
    vertices_.clear();
    edges_.clear();
    fixed_.clear();
}

double PoseGraph::Chi2() const {
    double chi2 = 0.0;
    for (const auto& edge : edges_) {
        const auto from = vertices_.find(edge.from);
        const auto to = vertices_.find(edge.to);
        if (from == vertices_.end() || to == vertices_.end()) continue;
        const Eigen::Vector3d e = EdgeError(from->second, to->second, edge.measurement);
        chi2 += e.dot(edge.information * e);
    }
    return chi2;
}

std::string PoseGraph::Validate() const {
    for (std::size_t i = 0; i < edges_.size(); ++i) {
        const PoseGraphEdge& e = edges_[i];
        if (!HasVertex(e.from) || !HasVertex(e.to)) {
            return EdgeName(i, e) + " names a missing vertex " +
                   std::to_string(HasVertex(e.from) ? e.to : e.from);
        }
        if (e.from == e.to) return EdgeName(i, e) + " joins a vertex to itself";
        if (!Finite(e.measurement) || !e.information.allFinite()) {
            return EdgeName(i, e) + " has a non-finite measurement or information";
        }
    }
    for (const auto& [id, p] : vertices_) {
        if (!Finite(p)) return "vertex " + std::to_string(id) + " has a non-finite estimate";
    }
    return {};
}

PoseGraphSummary PoseGraph::Optimize(const PoseGraphOptions& options) {
    PoseGraphSummary summary;
    if (std::string problem = Validate(); !problem.empty()) {
        summary.message = "pose graph not optimised: " + problem;
        summary.chi2_initial = summary.chi2_final = std::nan("");
        return summary;
    }
    summary.chi2_initial = Chi2();
    summary.chi2_final = summary.chi2_initial;
    if (edges_.empty()) {
        summary.solved = true;
        summary.converged = true;
        summary.message = "no edges";
        return summary;
    }

    // Parameter blocks are 3-vectors owned here; results are copied back only
    // when the solver says the solution is usable.
    std::map<std::int64_t, std::array<double, 3>> state;
    for (const auto& [id, p] : vertices_) state[id] = {p.x_m, p.y_m, p.theta_rad};

    // One loss object shared by every residual; the problem does not own it
    // (and is destroyed first).
    std::unique_ptr<ceres::LossFunction> loss;
    if (options.robust_loss_width > 0.0) {
        if (options.robust_loss == RobustLoss::kCauchy) {
            loss = std::make_unique<ceres::CauchyLoss>(options.robust_loss_width);
        } else {
            loss = std::make_unique<ceres::HuberLoss>(options.robust_loss_width);
        }
    }
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    for (const auto& edge : edges_) {
        auto* cost = new RelativePoseCost(edge.measurement, SqrtInformation(edge.information));
        problem.AddResidualBlock(cost, loss.get(), state[edge.from].data(),
                                 state[edge.to].data());
    }
    bool any_fixed = false;
    for (auto& [id, values] : state) {
        if (!IsFixed(id) || !problem.HasParameterBlock(values.data())) continue;
        problem.SetParameterBlockConstant(values.data());
        any_fixed = true;
    }
    if (!any_fixed) {
        // Gauge: the first vertex (lowest id) that an edge touches.
        for (auto& [id, values] : state) {
            if (!problem.HasParameterBlock(values.data())) continue;
            problem.SetParameterBlockConstant(values.data());
            break;
        }
    }

    ceres::Solver::Options solver_options;
    solver_options.minimizer_type = ceres::TRUST_REGION;
    solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
        solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
        solver_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
    } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::CX_SPARSE)) {
        solver_options.sparse_linear_algebra_library_type = ceres::CX_SPARSE;
    } else {
        solver_options.linear_solver_type = ceres::DENSE_QR;
    }
    solver_options.max_num_iterations = std::max(0, options.max_iterations);
    solver_options.function_tolerance = options.function_tolerance;
    solver_options.initial_trust_region_radius = options.initial_trust_region_radius;
    solver_options.gradient_tolerance = 1e-12;
    solver_options.parameter_tolerance = 1e-10;
    solver_options.num_threads = std::max(1, options.threads);
    solver_options.logging_type = ceres::SILENT;
    solver_options.minimizer_progress_to_stdout = false;

    ceres::Solver::Summary ceres_summary;
    ceres::Solve(solver_options, &problem, &ceres_summary);

    summary.iterations =
        ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps;
    summary.seconds = ceres_summary.total_time_in_seconds;
    summary.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
    summary.solved = ceres_summary.IsSolutionUsable();
    summary.message = ceres_summary.BriefReport();
    if (summary.solved) {
        for (const auto& [id, values] : state) {
            vertices_[id] = {values[0], values[1], NormalizeAngle(values[2])};
        }
        summary.chi2_final = Chi2();
    }
    return summary;
}

}  // namespace forager::estimation

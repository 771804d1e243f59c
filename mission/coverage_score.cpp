#include "mission/coverage_score.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace forager::mission {

std::vector<Eigen::Vector2d> CameraGroundFootprint(
    const std::vector<drivers::camera::CameraModel>& cameras, double max_range_m,
    double spacing_m) {
    std::vector<Eigen::Vector2d> points;
    if (!(spacing_m > 0.0) || !(max_range_m > 0.0)) return points;
    const int n = static_cast<int>(std::ceil(max_range_m / spacing_m));
    for (int i = -n; i <= n; ++i) {
        for (int j = -n; j <= n; ++j) {
            const Eigen::Vector2d p(i * spacing_m, j * spacing_m);
            if (p.norm() > max_range_m) continue;
            for (const auto& camera : cameras) {
                const auto pixel = camera.Project(Eigen::Vector3d(p.x(), p.y(), 0.0), 0.05);
                if (pixel && camera.InImage(*pixel)) {
                    points.push_back(p);
                    break;
                }
            }
        }
    }
    return points;
}

CoverageScore::CoverageScore(planning::OccupancyGrid free,
                             std::vector<Eigen::Vector2d> camera_footprint_base, double pitch_m)
    : free_(std::move(free)), footprint_base_(std::move(camera_footprint_base)), pitch_m_(pitch_m) {
    if (free_.free.empty()) return;
    camera_covered_ = cv::Mat::zeros(free_.free.size(), CV_8UC1);
    disc_covered_ = cv::Mat::zeros(free_.free.size(), CV_8UC1);
    free_cells_ = static_cast<std::size_t>(cv::countNonZero(free_.free));
    cv::distanceTransform(free_.free, clearance_m_, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    clearance_m_ *= free_.resolution_m;
}

MapObstacleScore CoverageScore::ScoreObstacles(const cv::Mat& occupied, double resolution_m,
                                               const Eigen::Vector2d& origin_m,
                                               double margin_m) const {
    MapObstacleScore score;
    if (free_cells_ == 0 || occupied.empty() || occupied.type() != CV_8UC1) return score;
    // Sampled on the truth raster (finer than the map): each free truth cell
    // under a map obstacle and clear of true obstacles counts its own area.
    std::size_t false_cells = 0;
    for (int row = 0; row < free_.free.rows; ++row) {
        for (int col = 0; col < free_.free.cols; ++col) {
            if (!(clearance_m_.at<float>(row, col) > margin_m)) continue;
            const planning::Point p = free_.CellCentre(row, col);
            const int mc = static_cast<int>(std::floor((p.x() - origin_m.x()) / resolution_m));
            const int mr = static_cast<int>(std::floor((p.y() - origin_m.y()) / resolution_m));
            if (mr < 0 || mc < 0 || mr >= occupied.rows || mc >= occupied.cols) continue;
            if (occupied.at<std::uint8_t>(mr, mc) != 0) ++false_cells;
        }
    }
    score.false_obstacle_m2 =
        static_cast<double>(false_cells) * free_.resolution_m * free_.resolution_m;
    score.false_obstacle_pct = Percent(false_cells);
    return score;
}

void CoverageScore::Mark(cv::Mat* covered, std::size_t* count, const Eigen::Vector2d& p) {
    const double res = free_.resolution_m;
    const int col = static_cast<int>(std::floor((p.x() - free_.origin_m.x()) / res));
    const int row = static_cast<int>(std::floor((p.y() - free_.origin_m.y()) / res));
    if (row < 0 || col < 0 || row >= covered->rows || col >= covered->cols) return;
    std::uint8_t& cell = covered->at<std::uint8_t>(row, col);
    if (!cell && free_.free.at<std::uint8_t>(row, col)) {
        cell = 1;
        ++*count;
    }
}

void CoverageScore::Observe(double x_m, double y_m, double yaw_rad) {
    if (free_cells_ == 0) return;
    const Eigen::Vector2d at(x_m, y_m);
    const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
    for (const Eigen::Vector2d& b : footprint_base_) {
        Mark(&camera_covered_, &camera_cells_, at + Eigen::Vector2d(c * b.x() - s * b.y(),
                                                                    s * b.x() + c * b.y()));
    }
    // Every cell whose centre lies within pitch/2 of the rover.
    const double r = 0.5 * pitch_m_;
    const double res = free_.resolution_m;
    const int c0 = static_cast<int>(std::floor((x_m - r - free_.origin_m.x()) / res));
    const int r0 = static_cast<int>(std::floor((y_m - r - free_.origin_m.y()) / res));
    const int n = static_cast<int>(std::ceil(2 * r / res)) + 1;
    for (int row = std::max(0, r0); row < std::min(disc_covered_.rows, r0 + n); ++row) {
        for (int col = std::max(0, c0); col < std::min(disc_covered_.cols, c0 + n); ++col) {
            const planning::Point centre = free_.CellCentre(row, col);
            if (std::hypot(centre.x() - x_m, centre.y() - y_m) > r) continue;
            std::uint8_t& cell = disc_covered_.at<std::uint8_t>(row, col);
            if (!cell && free_.free.at<std::uint8_t>(row, col)) {
                cell = 1;
                ++disc_cells_;
            }
        }
    }
}

double CoverageScore::Percent(std::size_t cells) const {
    return free_cells_ ? 100.0 * static_cast<double>(cells) / static_cast<double>(free_cells_)
                       : 0.0;
}

}  // namespace forager::mission

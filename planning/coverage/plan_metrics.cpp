#include "planning/coverage/plan_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "planning/coverage/arkin_baseline.hpp"
#include "planning/coverage/coverage_check.hpp"

namespace forager::planning {

OccupancyGrid StartComponent(OccupancyGrid cspace, const Point& start) {
    if (cspace.free.empty() || cv::countNonZero(cspace.free) == 0) return cspace;
    const Point cell = (start - cspace.origin_m) / cspace.resolution_m;
    cv::Point seed(static_cast<int>(std::floor(cell.x())), static_cast<int>(std::floor(cell.y())));
    if (seed.x < 0 || seed.y < 0 || seed.x >= cspace.free.cols || seed.y >= cspace.free.rows ||
        cspace.free.at<std::uint8_t>(seed) == 0) {
        std::vector<cv::Point> free_cells;
        cv::findNonZero(cspace.free, free_cells);
        double best = 1e300;
        const cv::Point from = seed;
        for (const cv::Point& p : free_cells) {
            const double d = cv::norm(p - from);
            if (d < best) {
                best = d;
                seed = p;
            }
        }
    }
    cv::Mat mask = cv::Mat::zeros(cspace.free.rows + 2, cspace.free.cols + 2, CV_8UC1);
    cv::floodFill(cspace.free, mask, seed, cv::Scalar(255), nullptr, cv::Scalar(0), cv::Scalar(0),
                  8 | cv::FLOODFILL_MASK_ONLY | (255 << 8));
    cspace.free = mask(cv::Rect(1, 1, cspace.free.cols, cspace.free.rows)).clone();
    return cspace;
}

PlanMetrics EvaluatePlan(const CoveragePlan& plan, const CoveragePlannerConfig& config,
                         const OccupancyGrid* map, const std::optional<Ring>& boundary,
                         const Point& start) {
    PlanMetrics m;
    const double pitch = config.pitch_m;
    m.pitch_m = pitch;
    m.path_m = plan.length_m;
    m.lower_bound_m = plan.lower_bound_m;
    m.sectors = static_cast<double>(plan.decomposition.sectors.size());
    m.ncv = static_cast<double>(plan.decomposition.ncv);
    m.free_area_m2 = plan.free_area_m2;
    m.unreachable_area_m2 = plan.unreachable_area_m2;
    if (!plan.ok) return m;
    const ArkinPlan arkin = ArkinZigZag(plan.region, pitch, start);
    const ArkinPlan arkin_minimal =
        ArkinZigZag(plan.region, pitch, start, ArkinAugmentation::kMinimal);
    m.arkin_m = arkin.length_m;
    m.arkin_minimal_m = arkin_minimal.length_m;
    m.improvement_vs_arkin_pct =
        arkin.length_m > 0.0 ? 100.0 * (1.0 - plan.length_m / arkin.length_m) : 0.0;
    CoverageReport ours, theirs;
    if (map == nullptr) {
        const double cell = std::clamp(pitch / 10.0, 0.05, 0.25);
        ours = CheckCoverage({plan.region}, plan.waypoints, 0.5 * pitch, cell);
        theirs = CheckCoverage({plan.region}, arkin.waypoints, 0.5 * pitch, cell);
    } else {
        const OccupancyGrid cspace =
            StartComponent(ConfigurationSpace(*map, config.map, boundary), start);
        ours = CheckCoverage(cspace, plan.waypoints, 0.5 * pitch);
        theirs = CheckCoverage(cspace, arkin.waypoints, 0.5 * pitch);
    }
    m.coverage_pct = 100.0 * ours.covered_fraction;
    m.arkin_coverage_pct = 100.0 * theirs.covered_fraction;
    return m;
}

namespace {

void AppendEscaped(std::string& out, const std::string& s) {
    out += '"';
    for (const char ch : s) {
        const auto c = static_cast<unsigned char>(ch);
        if (c == '"' || c == '\\') {
            out += '\\';
            out += ch;
        } else if (c < 0x20) {
            char buffer[8];
            std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
            out += buffer;
        } else {
            out += ch;
        }
    }
    out += '"';
}

void AppendNumber(std::string& out, const std::string& key, double v, bool& first) {
    if (!first) out += ",\n";
    first = false;
    out += "  ";
    AppendEscaped(out, key);
    char buffer[40];
    // JSON has no NaN or infinity.
    std::snprintf(buffer, sizeof buffer, ": %.6g", std::isfinite(v) ? v : 0.0);
    out += buffer;
}

}  // namespace

std::string MetricsToJson(const PlanMetrics& m,
                          const std::vector<std::pair<std::string, std::string>>& strings,
                          const std::vector<std::pair<std::string, double>>& numbers) {
    std::string out = "{\n";
    bool first = true;
    for (const auto& [key, value] : strings) {
        if (!first) out += ",\n";
        first = false;
        out += "  ";
        AppendEscaped(out, key);
        out += ": ";
        AppendEscaped(out, value);
    }
    AppendNumber(out, "pitch_m", m.pitch_m, first);
    AppendNumber(out, "path_m", m.path_m, first);
    AppendNumber(out, "lower_bound_m", m.lower_bound_m, first);
    AppendNumber(out, "arkin_m", m.arkin_m, first);
    AppendNumber(out, "arkin_minimal_m", m.arkin_minimal_m, first);
    AppendNumber(out, "improvement_vs_arkin_pct", m.improvement_vs_arkin_pct, first);
    AppendNumber(out, "sectors", m.sectors, first);
    AppendNumber(out, "ncv", m.ncv, first);
    AppendNumber(out, "coverage_pct", m.coverage_pct, first);
    AppendNumber(out, "arkin_coverage_pct", m.arkin_coverage_pct, first);
    AppendNumber(out, "free_area_m2", m.free_area_m2, first);
    AppendNumber(out, "unreachable_area_m2", m.unreachable_area_m2, first);
    for (const auto& [key, value] : numbers) AppendNumber(out, key, value, first);
    out += "\n}\n";
    return out;
}

}  // namespace forager::planning

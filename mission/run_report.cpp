#include "mission/run_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace forager::mission {

namespace {

std::string Num(double v, int precision = 3) {
    if (!std::isfinite(v)) return "null";
    char text[48];
    std::snprintf(text, sizeof text, "%.*f", precision, v);
    return text;
}

std::string JsonString(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') {
            out += '\\';
            out += c;
        } else if (c == '\n') {
            out += "\\n";
        } else if (static_cast<unsigned char>(c) >= 0x20) {
            out += c;
        }
    }
    return out + "\"";
}

std::string HtmlEscape(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '&': out += "&amp;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out;
}

// The truth pose at t (truth sorted by time): positions interpolated linearly, the heading
// along the shorter turn; nullopt outside the truth's time span.
std::optional<StampedPose> TruthPoseAt(const std::vector<StampedPose>& truth, double t) {
    if (truth.empty() || t < truth.front().t_s - 1e-6 || t > truth.back().t_s + 1e-6) {
        return std::nullopt;
    }
    auto it = std::lower_bound(truth.begin(), truth.end(), t,
                               [](const StampedPose& p, double v) { return p.t_s < v; });
    if (it == truth.begin()) return *it;
    if (it == truth.end()) return truth.back();
    const StampedPose& b = *it;
    const StampedPose& a = *(it - 1);
    const double span = b.t_s - a.t_s;
    const double u = span > 0 ? (t - a.t_s) / span : 0.0;
    const double turn = std::remainder(b.yaw_rad - a.yaw_rad, 2.0 * std::numbers::pi);
    return StampedPose{t, a.x_m + u * (b.x_m - a.x_m), a.y_m + u * (b.y_m - a.y_m),
                       a.yaw_rad + u * turn};
}

// Counts the edges per kind, and with the truth those off it by more than kGraphEdgeOff*.
void TallyGraphEdges(const RunRecord& record, RunSummary* s) {
    for (GraphEdgeTally* t : {&s->sequential_edges, &s->loop_edges, &s->chain_edges}) {
        *t = GraphEdgeTally{0, record.truth.empty() ? -1 : 0};
    }
    for (const GraphEdgeRecord& e : record.graph_edges) {
        GraphEdgeTally& t = e.kind == GraphEdgeKind::kLoop    ? s->loop_edges
                            : e.kind == GraphEdgeKind::kChain ? s->chain_edges
                                                              : s->sequential_edges;
        ++t.edges;
        const auto from = TruthPoseAt(record.truth, e.from_t_s);
        const auto to = TruthPoseAt(record.truth, e.to_t_s);
        if (!from || !to) continue;
        const double c = std::cos(from->yaw_rad), sn = std::sin(from->yaw_rad);
        const double dx = to->x_m - from->x_m, dy = to->y_m - from->y_m;
        const double true_x = c * dx + sn * dy, true_y = -sn * dx + c * dy;
        const double true_theta = to->yaw_rad - from->yaw_rad;
        if (std::hypot(e.x_m - true_x, e.y_m - true_y) > kGraphEdgeOffM ||
            std::abs(std::remainder(e.theta_rad - true_theta, 2.0 * std::numbers::pi)) > kGraphEdgeOffRad) {
            ++t.off_truth;
        }
    }
}

// An SVG line chart of one series, for the HTML report.
std::string SvgChart(const std::vector<TimeValue>& series, const std::string& y_label,
                     double y_min_floor = 0.0) {
    const int w = 640, h = 220, left = 55, bottom = 30, top = 10, right = 10;
    std::ostringstream svg;
    svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w << "' height='" << h
        << "' style='background:#fff;border:1px solid #ccc'>";
    if (series.size() < 2) {
        svg << "<text x='20' y='40'>no data</text></svg>";
        return svg.str();
    }
    double t0 = series.front().t_s, t1 = series.back().t_s;
    double v0 = y_min_floor, v1 = y_min_floor;
    for (const TimeValue& p : series) {
        v0 = std::min(v0, p.value);
        v1 = std::max(v1, p.value);
    }
    if (v1 - v0 < 1e-9) v1 = v0 + 1.0;
    if (t1 - t0 < 1e-9) t1 = t0 + 1.0;
    const double pw = w - left - right, ph = h - top - bottom;
    auto X = [&](double t) { return left + (t - t0) / (t1 - t0) * pw; };
    auto Y = [&](double v) { return top + ph - (v - v0) / (v1 - v0) * ph; };
    svg << "<polyline fill='none' stroke='#1f77b4' stroke-width='1.5' points='";
    const std::size_t step = std::max<std::size_t>(1, series.size() / 1500);
    for (std::size_t i = 0; i < series.size(); i += step) {
        svg << Num(X(series[i].t_s), 1) << "," << Num(Y(series[i].value), 1) << " ";
    }
    svg << "'/>";
    svg << "<line x1='" << left << "' y1='" << top + ph << "' x2='" << left + pw << "' y2='"
        << top + ph << "' stroke='#000'/><line x1='" << left << "' y1='" << top << "' x2='"
        << left << "' y2='" << top + ph << "' stroke='#000'/>";
    svg << "<text x='" << left << "' y='" << h - 8 << "' font-size='11'>" << Num(t0, 0)
        << " s</text><text x='" << left + pw - 40 << "' y='" << h - 8 << "' font-size='11'>"
        << Num(t1, 0) << " s</text>";
    svg << "<text x='2' y='" << top + 10 << "' font-size='11'>" << Num(v1, 2)
        << "</text><text x='2' y='" << top + ph << "' font-size='11'>" << Num(v0, 2)
        << "</text><text x='" << left + 10 << "' y='" << top + 12 << "' font-size='12'>"
        << HtmlEscape(y_label) << "</text></svg>";
    return svg.str();
}

hal::Status WriteFile(const std::filesystem::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
    out.close();
    if (!out) return hal::Status::Error("cannot write " + path.string());
    return hal::Status::Ok();
}

}  // namespace

RunSummary Summarise(const RunRecord& record, double sample_match_radius_m) {
    RunSummary s;
    s.mission_s = record.mission_s;
    s.samples_placed = static_cast<int>(record.true_samples.size());
    if (record.true_samples.empty()) {
        s.samples_found = static_cast<int>(record.collected.size());
    } else {
        // A true sample counts once, however many collections were near it.
        for (const TrueSample& t : record.true_samples) {
            bool found = t.collected;
            for (const CollectedSample& c : record.collected) {
                if ((c.position_m - t.position_m).norm() <= sample_match_radius_m) found = true;
            }
            if (found) ++s.samples_found;
        }
    }
    if (!record.coverage_pct.empty()) s.coverage_pct = record.coverage_pct.back().value;
    s.coverage_pitch_disc_pct = record.coverage_pitch_disc_pct;
    const std::vector<StampedPose>& driven = record.truth.empty() ? record.estimate : record.truth;
    for (std::size_t i = 1; i < driven.size(); ++i) {
        s.path_length_m += std::hypot(driven[i].x_m - driven[i - 1].x_m,
                                      driven[i].y_m - driven[i - 1].y_m);
    }
    if (!driven.empty()) s.home_distance_m = std::hypot(driven.back().x_m, driven.back().y_m);
    double sum = 0.0;
    int n = 0;
    for (const StampedPose& e : record.estimate) {
        if (auto t = TruthPoseAt(record.truth, e.t_s)) {
            const double err = std::hypot(e.x_m - t->x_m, e.y_m - t->y_m);
            sum += err;
            s.ate_max_m = std::max(s.ate_max_m, err);
            ++n;
        }
    }
    s.ate_mean_m = n ? sum / n : std::nan("");
    if (n == 0) s.ate_max_m = std::nan("");
    for (const TaskTiming& t : record.tasks) s.deadline_misses += t.deadline_misses;
    TallyGraphEdges(record, &s);
    return s;
}

std::string ReportJson(const RunRecord& r, const RunSummary& s) {
    std::ostringstream j;
    j << "{\n  \"world\": " << JsonString(r.world) << ",\n  \"seed\": " << r.seed
      << ",\n  \"backend\": " << JsonString(r.backend)
      << ",\n  \"git_commit\": " << JsonString(r.git_commit)
      << ",\n  \"final_state\": " << JsonString(ToString(r.final_state))
      << ",\n  \"return_reason\": " << JsonString(r.return_reason)
      << ",\n  \"samples_found\": " << s.samples_found
      << ",\n  \"samples_placed\": " << s.samples_placed
      << ",\n  \"coverage_pct\": " << Num(s.coverage_pct, 2)
      << ",\n  \"coverage_pitch_disc_pct\": " << Num(s.coverage_pitch_disc_pct, 2)
      << ",\n  \"path_length_m\": " << Num(s.path_length_m, 2)
      << ",\n  \"mission_s\": " << Num(s.mission_s, 2) << ",\n  \"wall_s\": " << Num(r.wall_s, 2)
      << ",\n  \"ate_mean_m\": " << Num(s.ate_mean_m, 4)
      << ",\n  \"ate_max_m\": " << Num(s.ate_max_m, 4)
      << ",\n  \"home_distance_m\": " << Num(s.home_distance_m, 3)
      << ",\n  \"deadline_misses\": " << s.deadline_misses << ",\n  \"keyframes\": " << r.keyframes
      << ",\n  \"loop_closures\": " << r.loop_closures;
    // {"edges": n, "off_truth": k}: off by more than 0.5 m or 0.02 rad (-1: no truth).
    for (const auto& [key, tally] : {std::pair{"graph_sequential_edges", &s.sequential_edges},
                                     std::pair{"graph_loop_edges", &s.loop_edges},
                                     std::pair{"graph_chain_edges", &s.chain_edges}}) {
        j << ",\n  \"" << key << "\": {\"edges\": " << tally->edges
          << ", \"off_truth\": " << tally->off_truth << "}";
    }
    j << ",\n  \"replans\": " << r.replans
      << ",\n  \"stalls\": " << r.stalls
      << ",\n  \"wheel_slip_revolutions\": " << r.wheel_slip_revolutions
      << ",\n  \"imu_holds\": " << r.imu_holds;
    if (r.false_obstacle_m2 >= 0.0) {
        j << ",\n  \"false_obstacle_m2\": " << Num(r.false_obstacle_m2, 1)
          << ",\n  \"false_obstacle_pct\": " << Num(r.false_obstacle_pct, 2);
    }
    j << ",\n  \"faults_ever\": " << JsonString(r.faults_ever);
    j << ",\n  \"collected\": [";
    for (std::size_t i = 0; i < r.collected.size(); ++i) {
        const CollectedSample& c = r.collected[i];
        j << (i ? ", " : "") << "{\"t_s\": " << Num(ToSeconds(c.time), 2)
          << ", \"x_m\": " << Num(c.position_m.x()) << ", \"y_m\": " << Num(c.position_m.y())
          << ", \"class_id\": " << c.class_id << ", \"probability\": " << Num(c.probability)
          << "}";
    }
    j << "],\n  \"true_samples\": [";
    for (std::size_t i = 0; i < r.true_samples.size(); ++i) {
        const TrueSample& t = r.true_samples[i];
        j << (i ? ", " : "") << "{\"class\": " << JsonString(t.class_name)
          << ", \"x_m\": " << Num(t.position_m.x()) << ", \"y_m\": " << Num(t.position_m.y())
          << ", \"collected\": " << (t.collected ? "true" : "false") << "}";
    }
    j << "],\n  \"given_up\": [";
    for (std::size_t i = 0; i < r.given_up.size(); ++i) {
        j << (i ? ", " : "") << "[" << Num(r.given_up[i].x()) << ", " << Num(r.given_up[i].y())
          << "]";
    }
    j << "],\n  \"events\": [";
    for (std::size_t i = 0; i < r.events.size(); ++i) {
        const MissionEvent& e = r.events[i];
        j << (i ? ",\n    " : "\n    ") << "{\"t_s\": " << Num(ToSeconds(e.time), 2)
          << ", \"from\": " << JsonString(ToString(e.from))
          << ", \"to\": " << JsonString(ToString(e.to))
          << ", \"reason\": " << JsonString(e.reason) << "}";
    }
    j << "],\n  \"tasks\": [";
    for (std::size_t i = 0; i < r.tasks.size(); ++i) {
        const TaskTiming& t = r.tasks[i];
        j << (i ? ",\n    " : "\n    ") << "{\"name\": " << JsonString(t.name)
          << ", \"cpu_s\": " << Num(t.cpu_s, 4) << ", \"max_ms\": " << Num(t.max_ms, 3)
          << ", \"runs\": " << t.runs << ", \"deadline_misses\": " << t.deadline_misses << "}";
    }
    j << "]";
    for (const auto& [key, value] : r.extra_json) j << ",\n  " << JsonString(key) << ": " << value;
    j << "\n}\n";
    return j.str();
}

std::string DetectionsCsv(const RunRecord& r) {
    std::ostringstream csv;
    csv << "t_s,camera,class,probability,pixel_x,pixel_y,bearing_rad,range_m,map_x_m,map_y_m\n";
    for (const DetectionRecord& d : r.detections) {
        csv << Num(d.t_s) << "," << d.camera << "," << d.class_name << "," << Num(d.probability)
            << "," << Num(d.pixel_x, 1) << "," << Num(d.pixel_y, 1) << "," << Num(d.bearing_rad, 4)
            << "," << Num(d.range_m) << "," << Num(d.map_position_m.x()) << ","
            << Num(d.map_position_m.y()) << "\n";
    }
    return csv.str();
}

std::string TumTrajectory(const std::vector<StampedPose>& poses) {
    std::ostringstream tum;
    char line[160];
    for (const StampedPose& p : poses) {
        std::snprintf(line, sizeof line, "%.6f %.6f %.6f 0 0 0 %.9f %.9f\n", p.t_s, p.x_m, p.y_m,
                      std::sin(0.5 * p.yaw_rad), std::cos(0.5 * p.yaw_rad));
        tum << line;
    }
    return tum.str();
}

std::string PathGeoJson(const RunRecord& r) {
    std::ostringstream g;
    auto coords = [&](const std::vector<Eigen::Vector2d>& pts, bool close) {
        g << "[";
        for (std::size_t i = 0; i < pts.size(); ++i) {
            g << (i ? "," : "") << "[" << Num(pts[i].x()) << "," << Num(pts[i].y()) << "]";
        }
        if (close && !pts.empty()) g << ",[" << Num(pts[0].x()) << "," << Num(pts[0].y()) << "]";
        g << "]";
    };
    g << "{\"type\": \"FeatureCollection\", \"frame\": \"map\", \"units\": \"m\", \"features\": [";
    bool first = true;
    auto begin = [&](const char* kind, const std::string& props) {
        g << (first ? "\n" : ",\n") << "{\"type\": \"Feature\", \"properties\": " << props
          << ", \"geometry\": {\"type\": \"" << kind << "\", \"coordinates\": ";
        first = false;
    };
    if (r.boundary.size() >= 3) {
        begin("Polygon", "{\"kind\": \"boundary\"}");
        g << "[";
        coords(r.boundary, true);
        g << "]}}";
    }
    for (std::size_t i = 0; i < r.sectors.size(); ++i) {
        if (r.sectors[i].size() < 3) continue;
        begin("Polygon", "{\"kind\": \"sector\", \"sector\": " + std::to_string(i) + "}");
        g << "[";
        coords(r.sectors[i], true);
        g << "]}}";
    }
    if (r.planned_path.size() >= 2) {
        begin("LineString", "{\"kind\": \"planned_path\"}");
        coords(r.planned_path, false);
        g << "}}";
    }
    std::vector<Eigen::Vector2d> driven;
    for (const StampedPose& p : r.estimate) driven.emplace_back(p.x_m, p.y_m);
    if (driven.size() >= 2) {
        begin("LineString", "{\"kind\": \"driven_path_estimate\"}");
        coords(driven, false);
        g << "}}";
    }
    for (const CollectedSample& c : r.collected) {
        begin("Point", "{\"kind\": \"collected_sample\", \"class_id\": " +
                           std::to_string(c.class_id) + "}");
        g << "[" << Num(c.position_m.x()) << "," << Num(c.position_m.y()) << "]}}";
    }
    g << "\n]}\n";
    return g.str();
}

cv::Mat DrawRunMap(const RunRecord& r, double pixels_per_m) {
    // Extent: boundary, map, and everything driven or seen.
    Eigen::Vector2d lo(1e18, 1e18), hi(-1e18, -1e18);
    auto grow = [&](const Eigen::Vector2d& p) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    };
    for (const auto& p : r.boundary) grow(p);
    for (const auto& p : r.truth) grow({p.x_m, p.y_m});
    for (const auto& p : r.estimate) grow({p.x_m, p.y_m});
    for (const auto& t : r.true_samples) grow(t.position_m);
    if (lo.x() > hi.x()) {
        lo = {-10, -10};
        hi = {10, 10};
    }
    lo -= Eigen::Vector2d(3, 3);
    hi += Eigen::Vector2d(3, 3);
    const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
    pixels_per_m = std::min(pixels_per_m, 3000.0 / extent);
    const int w = static_cast<int>(std::ceil((hi.x() - lo.x()) * pixels_per_m));
    const int h = static_cast<int>(std::ceil((hi.y() - lo.y()) * pixels_per_m));
    cv::Mat img(h, w, CV_8UC3, cv::Scalar(235, 235, 235));
    auto P = [&](const Eigen::Vector2d& p) {
        return cv::Point(static_cast<int>(std::lround((p.x() - lo.x()) * pixels_per_m)),
                         static_cast<int>(std::lround((hi.y() - p.y()) * pixels_per_m)));
    };
    if (!r.drivability.empty()) {
        const double res = r.drivability_resolution_m;
        for (int row = 0; row < r.drivability.rows; ++row) {
            for (int col = 0; col < r.drivability.cols; ++col) {
                const std::uint8_t v = r.drivability.at<std::uint8_t>(row, col);
                if (v == 127) continue;  // unknown: canvas colour
                const Eigen::Vector2d a = r.drivability_origin_m + res * Eigen::Vector2d(col, row);
                const cv::Scalar colour = v == 0     ? cv::Scalar(30, 30, 30)
                                          : v == 200 ? cv::Scalar(150, 150, 150)
                                                     : cv::Scalar(255, 255, 255);
                cv::rectangle(img, P(a + Eigen::Vector2d(0, res)), P(a + Eigen::Vector2d(res, 0)),
                              colour, cv::FILLED);
            }
        }
    }
    auto polyline = [&](const std::vector<Eigen::Vector2d>& pts, bool closed, cv::Scalar colour,
                        int thickness) {
        std::vector<cv::Point> px;
        for (const auto& p : pts) px.push_back(P(p));
        if (px.size() >= 2) cv::polylines(img, px, closed, colour, thickness, cv::LINE_AA);
    };
    polyline(r.boundary, true, cv::Scalar(0, 140, 0), 2);
    for (const auto& s : r.sectors) polyline(s, true, cv::Scalar(200, 120, 40), 1);
    polyline(r.planned_path, false, cv::Scalar(200, 200, 120), 1);
    std::vector<Eigen::Vector2d> truth, estimate;
    for (const auto& p : r.truth) truth.emplace_back(p.x_m, p.y_m);
    for (const auto& p : r.estimate) estimate.emplace_back(p.x_m, p.y_m);
    polyline(truth, false, cv::Scalar(0, 160, 255), 2);
    polyline(estimate, false, cv::Scalar(0, 0, 0), 1);
    for (const DetectionRecord& d : r.detections) {
        cv::drawMarker(img, P(d.map_position_m), cv::Scalar(255, 0, 255), cv::MARKER_CROSS, 6, 1);
    }
    for (const TrueSample& t : r.true_samples) {
        cv::circle(img, P(t.position_m), 7, t.collected ? cv::Scalar(0, 200, 0)
                                                        : cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
    }
    for (const CollectedSample& c : r.collected) {
        cv::circle(img, P(c.position_m), 3, cv::Scalar(0, 200, 0), cv::FILLED);
    }
    for (const Eigen::Vector2d& g : r.given_up) {
        cv::drawMarker(img, P(g), cv::Scalar(0, 0, 200), cv::MARKER_TILTED_CROSS, 10, 2);
    }
    cv::drawMarker(img, P(Eigen::Vector2d::Zero()), cv::Scalar(255, 0, 0), cv::MARKER_STAR, 14, 2);
    return img;
}

std::string ReportHtml(const RunRecord& r, const RunSummary& s) {
    std::ostringstream h;
    h << "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>Forager run "
      << HtmlEscape(r.world) << "</title><style>body{font-family:sans-serif;margin:20px}"
      << "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:3px 8px;"
      << "text-align:right}th{background:#eee}td.l{text-align:left}</style></head><body>\n";
    h << "<h1>Forager run: " << HtmlEscape(r.world.empty() ? r.backend : r.world) << "</h1>\n";
    h << "<p>Backend " << HtmlEscape(r.backend) << ", seed " << r.seed << ", commit "
      << HtmlEscape(r.git_commit) << ". Final state <b>" << ToString(r.final_state) << "</b>"
      << (r.return_reason.empty() ? "" : " (returned home: " + HtmlEscape(r.return_reason) + ")")
      << ".</p>\n<table><tr><th>samples found</th><th>placed</th><th>camera coverage %</th>"
      << "<th>pitch-disc coverage %</th><th>path m</th><th>mission s</th><th>wall s</th>"
      << "<th>ATE mean m</th><th>ATE max m</th>"
      << "<th>end to start m</th><th>deadline misses</th><th>keyframes</th><th>loop closures</th>"
      << "</tr><tr><td>" << s.samples_found << "</td><td>" << s.samples_placed << "</td><td>"
      << Num(s.coverage_pct, 1) << "</td><td>" << Num(s.coverage_pitch_disc_pct, 1)
      << "</td><td>" << Num(s.path_length_m, 1) << "</td><td>"
      << Num(s.mission_s, 1) << "</td><td>" << Num(r.wall_s, 1) << "</td><td>"
      << Num(s.ate_mean_m, 3) << "</td><td>" << Num(s.ate_max_m, 3) << "</td><td>"
      << Num(s.home_distance_m, 2) << "</td><td>" << s.deadline_misses << "</td><td>"
      << r.keyframes << "</td><td>" << r.loop_closures << "</td></tr></table>\n";
    if (s.loop_edges.off_truth >= 0) {
        h << "<p>Pose graph: " << s.sequential_edges.edges << " sequential, "
          << s.loop_edges.edges << " loop and " << s.chain_edges.edges
          << " chain edges, of which " << s.sequential_edges.off_truth << ", "
          << s.loop_edges.off_truth << " and " << s.chain_edges.off_truth
          << " are off the truth by more than " << Num(kGraphEdgeOffM, 1) << " m or "
          << Num(kGraphEdgeOffRad, 2) << " rad.</p>\n";
    }
    h << "<h2>Map</h2><p>Drivability map (black: not drivable, grey: overhang, white: free), "
      << "boundary (green), sectors (blue), planned path (pale), path driven (orange: truth, "
      << "black: estimate), true samples (green circle: collected, red: missed), detections "
      << "(magenta crosses), given-up places (red crosses), start (blue star).</p>\n"
      << "<img src='map.png' style='max-width:100%'>\n";
    h << "<h2>Coverage over time</h2><p>Share of the true free area inside the boundary that "
      << "the cameras have seen within the detection range.</p>"
      << SvgChart(r.coverage_pct, "camera coverage %") << "\n";
    h << "<h2>Localisation error over time</h2>"
      << SvgChart(r.localisation_error_m, "position error m") << "\n";
    h << "<h2>Mission events</h2><table><tr><th>t s</th><th>from</th><th>to</th>"
      << "<th>reason</th></tr>";
    for (const MissionEvent& e : r.events) {
        h << "<tr><td>" << Num(ToSeconds(e.time), 1) << "</td><td class='l'>" << ToString(e.from)
          << "</td><td class='l'>" << ToString(e.to) << "</td><td class='l'>"
          << HtmlEscape(e.reason) << "</td></tr>";
    }
    h << "</table>\n<h2>Tasks</h2><table><tr><th>task</th><th>runs</th><th>CPU s</th>"
      << "<th>max ms</th><th>deadline misses</th></tr>";
    for (const TaskTiming& t : r.tasks) {
        h << "<tr><td class='l'>" << HtmlEscape(t.name) << "</td><td>" << t.runs << "</td><td>"
          << Num(t.cpu_s, 3) << "</td><td>" << Num(t.max_ms, 2) << "</td><td>"
          << t.deadline_misses << "</td></tr>";
    }
    h << "</table>\n<p>Faults during the run: " << HtmlEscape(r.faults_ever) << "</p>\n";
    h << "<p>Files: report.json, map.png, detections.csv, path.geojson, trajectory_*.tum, "
      << "drivability.pgm/.yaml, posegraph.g2o, timing.txt.</p></body></html>\n";
    return h.str();
}

hal::Status WriteRunReport(const std::filesystem::path& dir, const RunRecord& record,
                           RunSummary* summary_out) {
    const RunSummary summary = Summarise(record);
    if (summary_out) *summary_out = summary;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return hal::Status::Error("cannot create " + dir.string() + ": " + ec.message());
    const std::pair<const char*, std::string> files[] = {
        {"report.json", ReportJson(record, summary)},
        {"report.html", ReportHtml(record, summary)},
        {"detections.csv", DetectionsCsv(record)},
        {"path.geojson", PathGeoJson(record)},
        {"trajectory_estimate.tum", TumTrajectory(record.estimate)},
    };
    for (const auto& [name, text] : files) {
        if (hal::Status s = WriteFile(dir / name, text); !s.ok()) return s;
    }
    if (!record.truth.empty()) {
        if (hal::Status s = WriteFile(dir / "trajectory_truth.tum", TumTrajectory(record.truth));
            !s.ok()) {
            return s;
        }
    }
    if (!cv::imwrite((dir / "map.png").string(), DrawRunMap(record))) {
        return hal::Status::Error("cannot write " + (dir / "map.png").string());
    }
    return hal::Status::Ok();
}

}  // namespace forager::mission

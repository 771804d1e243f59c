#include "perception/localization/localization.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace forager::perception {

namespace {

cv::Rect Grow(const cv::Rect& r, int margin) {
    return {r.x - margin, r.y - margin, r.width + 2 * margin, r.height + 2 * margin};
}

}  // namespace

BlobShape MeasureBlob(const cv::Mat& mask, const cv::Mat& luma) {
    BlobShape s;
    if (mask.empty() || mask.type() != CV_8UC1) return s;
    const cv::Moments m = cv::moments(mask, true);
    if (m.m00 <= 0.0) return s;
    s.area_px = m.m00;
    // Second moments of the pixel set; each pixel is a unit square, whose own
    // variance 1/12 keeps one-pixel-wide blobs from degenerating.
    const double c20 = m.mu20 / m.m00 + 1.0 / 12.0;
    const double c02 = m.mu02 / m.m00 + 1.0 / 12.0;
    const double c11 = m.mu11 / m.m00;
    const double half_trace = 0.5 * (c20 + c02);
    const double root = std::sqrt(0.25 * (c20 - c02) * (c20 - c02) + c11 * c11);
    const double l1 = half_trace + root;
    const double l2 = std::max(half_trace - root, 0.0);
    // An ellipse of uniform density with semi-axes a, b has variances a^2/4, b^2/4.
    s.major_axis_px = 4.0 * std::sqrt(l1);
    s.minor_axis_px = 4.0 * std::sqrt(l2);
    s.eccentricity = l1 > 0.0 ? std::sqrt(std::max(0.0, 1.0 - l2 / l1)) : 0.0;
    s.vertical_spread = c02 / (c20 + c02);

    std::vector<std::vector<cv::Point>> contours;
    cv::Mat work = mask.clone();  // findContours may modify its input in older OpenCV
    cv::findContours(work, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    std::size_t best = 0;
    for (std::size_t i = 1; i < contours.size(); ++i) {
        if (contours[i].size() > contours[best].size()) best = i;
    }
    if (!contours.empty()) {
        const auto& c = contours[best];
        // The contour runs through pixel centres; the outline of the pixel
        // squares is 4 longer (exact for a w x h rectangle: 2(w + h)).
        s.perimeter_px = cv::arcLength(c, true) + 4.0;
        std::vector<cv::Point> hull;
        cv::convexHull(c, hull);
        // Polygon areas through pixel centres miss half a pixel along the
        // outline (Pick's theorem); add it back so areas compare with pixel counts.
        const double contour_area = cv::contourArea(c) + 0.5 * cv::arcLength(c, true) + 1.0;
        const double hull_area = cv::contourArea(hull) + 0.5 * cv::arcLength(hull, true) + 1.0;
        s.convex_area_px = hull_area;
        s.solidity = hull_area > 0.0 ? std::min(1.0, contour_area / hull_area) : 1.0;
        const cv::Rect box = cv::boundingRect(c);
        s.extent = std::min(1.0, s.area_px / static_cast<double>(box.area()));
    }
    if (!luma.empty() && luma.size() == mask.size() && luma.type() == CV_8UC1) {
        cv::Scalar mean, deviation;
        cv::meanStdDev(luma, mean, deviation, mask);
        s.albedo = mean[0] / 255.0;
        s.luma_spread = deviation[0] / 255.0;
    }
    return s;
}

Localizer::Localizer(const LocalizationParams& params) : params_(params) {}

void Localizer::Localize(const cv::Mat& bgr, const cv::Mat& saliency,
                         std::vector<BlobCandidate>* candidates) {
    candidates->clear();
    if (bgr.empty() || bgr.type() != CV_8UC3 || saliency.type() != CV_8UC1 ||
        saliency.size() != bgr.size()) {
        return;
    }
    double s_max = 0.0;
    cv::minMaxLoc(saliency, nullptr, &s_max);
    if (s_max < params_.min_saliency_max) return;

    // Delta = nu * S_max, and never below ignore_fraction * S_max.
    const double delta = std::max(params_.nu, params_.ignore_fraction) * s_max;
    const double level = std::max(0.0, std::ceil(delta) - 1.0);  // S_b = S > level = S >= Delta
    cv::threshold(saliency, binary_, level, 255, cv::THRESH_BINARY);
    // Labels only, then box, area and peak of every label in one pass over
    // the label image: OpenCV's connectedComponentsWithStats costs ten
    // times the labelling itself (its statistics pass), and the peak needs a
    // pass anyway.
    const int count = cv::connectedComponents(binary_, labels_, 8, CV_32S);
    label_stats_.assign(static_cast<std::size_t>(std::max(count, 1)), LabelStats{});
    for (int y = 0; y < labels_.rows; ++y) {
        const int* lab = labels_.ptr<int>(y);
        const std::uint8_t* s = saliency.ptr<std::uint8_t>(y);
        for (int x = 0; x < labels_.cols; ++x) {
            if (lab[x] == 0) continue;
            LabelStats& st = label_stats_[static_cast<std::size_t>(lab[x])];
            if (st.area_px == 0) {
                st.x_min = st.x_max = x;
                st.y_min = st.y_max = y;
            } else {
                st.x_min = std::min(st.x_min, x);
                st.x_max = std::max(st.x_max, x);
                st.y_max = y;  // rows come in order
            }
            ++st.area_px;
            st.peak = std::max(st.peak, static_cast<int>(s[x]));
        }
    }
    auto box_of = [&](int l) {
        const LabelStats& st = label_stats_[static_cast<std::size_t>(l)];
        return cv::Rect(st.x_min, st.y_min, st.x_max - st.x_min + 1, st.y_max - st.y_min + 1);
    };
    std::vector<int> order;
    order.reserve(static_cast<std::size_t>(std::max(count - 1, 0)));
    for (int l = 1; l < count; ++l) order.push_back(l);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
        const LabelStats& sa = label_stats_[static_cast<std::size_t>(a)];
        const LabelStats& sb = label_stats_[static_cast<std::size_t>(b)];
        if (sa.peak != sb.peak) return sa.peak > sb.peak;
        return sa.area_px > sb.area_px;
    });

    // Non-maximum suppression: the strongest blob of a neighbourhood absorbs
    // the weaker fragments around it. A label joins the first component (in
    // creation order) whose box grown by nms_radius_px meets its box; the
    // cell index only narrows the components tested.
    components_.clear();
    nms_cols_ = (labels_.cols + kNmsCellPx - 1) / kNmsCellPx;
    nms_rows_ = (labels_.rows + kNmsCellPx - 1) / kNmsCellPx;
    nms_cells_.resize(static_cast<std::size_t>(nms_cols_ * nms_rows_));
    for (auto& cell : nms_cells_) cell.clear();
    auto cell_range = [&](const cv::Rect& r, int* c0, int* c1, int* r0, int* r1) {
        *c0 = std::clamp(r.x / kNmsCellPx, 0, nms_cols_ - 1);
        *c1 = std::clamp((r.x + r.width - 1) / kNmsCellPx, 0, nms_cols_ - 1);
        *r0 = std::clamp(r.y / kNmsCellPx, 0, nms_rows_ - 1);
        *r1 = std::clamp((r.y + r.height - 1) / kNmsCellPx, 0, nms_rows_ - 1);
    };
    // Registers component ci in the cells its grown box reaches and it is not
    // yet listed in (boxes only grow: what it was listed in stays true).
    auto index = [&](int ci) {
        Component& comp = components_[static_cast<std::size_t>(ci)];
        int c0, c1, r0, r1;
        cell_range(Grow(comp.box, params_.nms_radius_px), &c0, &c1, &r0, &r1);
        for (int r = r0; r <= r1; ++r) {
            for (int c = c0; c <= c1; ++c) {
                if (comp.cells.contains(cv::Point(c, r))) continue;
                nms_cells_[static_cast<std::size_t>(r * nms_cols_ + c)].push_back(ci);
            }
        }
        comp.cells = cv::Rect(c0, r0, c1 - c0 + 1, r1 - r0 + 1);
    };
    for (int l : order) {
        const cv::Rect box = box_of(l);
        const int area = label_stats_[static_cast<std::size_t>(l)].area_px;
        int first = -1;
        int c0, c1, r0, r1;
        cell_range(box, &c0, &c1, &r0, &r1);
        for (int r = r0; r <= r1; ++r) {
            for (int c = c0; c <= c1; ++c) {
                for (int ci : nms_cells_[static_cast<std::size_t>(r * nms_cols_ + c)]) {
                    if (first >= 0 && ci >= first) continue;
                    const Component& comp = components_[static_cast<std::size_t>(ci)];
                    if ((Grow(comp.box, params_.nms_radius_px) & box).area() > 0) first = ci;
                }
            }
        }
        if (first >= 0) {
            Component& c = components_[static_cast<std::size_t>(first)];
            c.box |= box;
            c.area_px += area;
            c.labels.push_back(l);
            index(first);
        } else {
            Component c;
            c.box = box;
            c.area_px = area;
            c.peak = label_stats_[static_cast<std::size_t>(l)].peak;
            c.labels.push_back(l);
            components_.push_back(std::move(c));
            index(static_cast<int>(components_.size()) - 1);
        }
    }

    const double max_w = params_.b_x_max_fraction * bgr.cols;
    const double max_h = params_.b_y_max_fraction * bgr.rows;
    for (const auto& c : components_) {
        if (static_cast<int>(candidates->size()) >= params_.max_candidates) break;
        if (c.area_px < params_.a_low_px) continue;
        if (c.box.width > max_w || c.box.height > max_h) continue;
        BlobCandidate candidate;
        candidate.peak_saliency = c.peak / s_max;
        if (Refine(bgr, c, &candidate)) candidates->push_back(std::move(candidate));
    }
}

bool Localizer::Refine(const cv::Mat& bgr, const Component& component, BlobCandidate* candidate) {
    const LocalizationParams& p = params_;
    const int margin_x = std::max(p.roi_min_margin_px,
                                  static_cast<int>(std::lround(p.roi_margin_fraction *
                                                               component.box.width)));
    const int margin_y = std::max(p.roi_min_margin_px,
                                  static_cast<int>(std::lround(p.roi_margin_fraction *
                                                               component.box.height)));
    const cv::Rect roi = cv::Rect(component.box.x - margin_x, component.box.y - margin_y,
                                  component.box.width + 2 * margin_x,
                                  component.box.height + 2 * margin_y) &
                         cv::Rect(0, 0, bgr.cols, bgr.rows);
    if (roi.area() <= 0) return false;
    candidate->roi = roi;
    cv::cvtColor(bgr(roi), candidate->ycrcb, cv::COLOR_BGR2YCrCb);
    cv::split(candidate->ycrcb, channel_);

    // The saliency blob inside the region of interest.
    saliency_mask_.create(roi.size(), CV_8UC1);
    saliency_mask_.setTo(0);
    for (int y = 0; y < roi.height; ++y) {
        const int* lab = labels_.ptr<int>(roi.y + y) + roi.x;
        std::uint8_t* m = saliency_mask_.ptr<std::uint8_t>(y);
        for (int x = 0; x < roi.width; ++x) {
            if (lab[x] == 0) continue;
            for (int l : component.labels) {
                if (lab[x] == l) {
                    m[x] = 255;
                    break;
                }
            }
        }
    }

    if (!p.edge_refinement) {
        candidate->mask = saliency_mask_.clone();
        candidate->refined = false;
        return Finish(roi, candidate);
    }

    // Edges of Y, Cb and Cr, each bilateral-filtered and sharpened, OR-ed.
    edges_or_.create(roi.size(), CV_8UC1);
    edges_or_.setTo(0);
    for (int c = 0; c < 3; ++c) {
        cv::bilateralFilter(channel_[c], filtered_, p.bilateral_diameter_px,
                            p.bilateral_sigma_colour, p.bilateral_sigma_space_px);
        cv::GaussianBlur(filtered_, blurred_, cv::Size(0, 0), p.sharpen_sigma_px);
        cv::addWeighted(filtered_, 1.0 + p.sharpen_amount, blurred_, -p.sharpen_amount, 0.0,
                        sharp_);
        const bool luma = c == 0;
        cv::Canny(sharp_, edges_, luma ? p.canny_luma_low : p.canny_chroma_low,
                  luma ? p.canny_luma_high : p.canny_chroma_high);
        cv::bitwise_or(edges_or_, edges_, edges_or_);
    }

    // Close one-pixel gaps, then fill: whatever the border cannot reach
    // without crossing an edge is inside some closed outline.
    cv::dilate(edges_or_, edges_, cv::Mat());
    cv::copyMakeBorder(edges_, fill_, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
    cv::floodFill(fill_, cv::Point(0, 0), 128, nullptr, 0, 0, 4);
    cv::Mat inside = fill_(cv::Rect(1, 1, roi.width, roi.height)) != 128;
    // Only outlines around the saliency blob count: closed cells of
    // background texture farther away are not the object.
    const int reach = std::max(2, std::max(component.box.width, component.box.height) / 2);
    cv::dilate(saliency_mask_, blurred_,
               cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                         cv::Size(2 * reach + 1, 2 * reach + 1)));
    cv::bitwise_and(inside, blurred_, inside);
    cv::bitwise_or(inside, saliency_mask_, inside);

    const int regions = cv::connectedComponents(inside, region_labels_, 8, CV_32S);
    std::vector<int> overlap(static_cast<std::size_t>(std::max(regions, 1)), 0);
    std::vector<int> area(static_cast<std::size_t>(std::max(regions, 1)), 0);
    for (int y = 0; y < roi.height; ++y) {
        const int* lab = region_labels_.ptr<int>(y);
        const std::uint8_t* s = saliency_mask_.ptr<std::uint8_t>(y);
        for (int x = 0; x < roi.width; ++x) {
            const auto l = static_cast<std::size_t>(lab[x]);
            ++area[l];
            if (s[x]) ++overlap[l];
        }
    }
    int best = 0;
    for (int l = 1; l < regions; ++l) {
        if (overlap[static_cast<std::size_t>(l)] > overlap[static_cast<std::size_t>(best)]) best = l;
    }
    const double saliency_area = cv::countNonZero(saliency_mask_);
    const bool use_refined =
        best > 0 && area[static_cast<std::size_t>(best)] <= p.max_refined_growth * saliency_area;
    if (use_refined) {
        candidate->mask = region_labels_ == best;
        // A blob that stays the saliency blob exactly was not refined by any edge.
        candidate->refined = area[static_cast<std::size_t>(best)] >
                             overlap[static_cast<std::size_t>(best)];
    } else {
        candidate->mask = saliency_mask_.clone();
        candidate->refined = false;
    }
    return Finish(roi, candidate);
}

bool Localizer::Finish(const cv::Rect& roi, BlobCandidate* candidate) {
    const cv::Moments m = cv::moments(candidate->mask, true);
    if (m.m00 <= 0.0) return false;
    candidate->centre_x_px = roi.x + m.m10 / m.m00;
    candidate->centre_y_px = roi.y + m.m01 / m.m00;
    const cv::Rect box = cv::boundingRect(candidate->mask);
    candidate->box = {roi.x + box.x, roi.y + box.y, roi.x + box.x + box.width - 1,
                      roi.y + box.y + box.height - 1};
    candidate->shape = MeasureBlob(candidate->mask, channel_[0]);
    return true;
}

}  // namespace forager::perception

// bench-perception.json, the cascade's part (the paper's Tables 5 and 6):
// leave-one-environment-out 3-fold cross-validation on the simulator's data
// set (train on two environments, test on the third), with and without
// presence detection; localization within 20 px of the true centre; per-frame
// stage times at 640x480 on one core. Times are thread CPU time
// (CLOCK_THREAD_CPUTIME_ID), not wall time: on a machine shared with other
// work, wall time measures the other work. The pipeline is the defaults of
// CascadeParams (saliency method FTL, nu, no edge refinement) and of the
// presence and classifier params, the same that forager train-detector uses.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <cstdio>
#include <map>
#include <set>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "mission/detector_models.hpp"
#include "perception/cascade.hpp"
#include "tests/bench/bench_json.hpp"
#include "tests/bench/perception/perception_dataset.hpp"

namespace {

using namespace forager;
using perception::DetectionClass;

constexpr double kMatchRadiusPx = 20.0;  // a correct localization (3.3.2)

struct Candidate {
    double x = 0.0, y = 0.0;
    std::vector<float> features;
    std::optional<DetectionClass> train_label;
};

struct ImageData {
    std::string file;
    std::string environment;
    std::vector<perception::LabelledObject> objects;
    cv::Mat histogram;
    std::vector<Candidate> candidates;
    const mission::LabelledImage* source = nullptr;
};

struct Counts {
    double tp = 0, fp = 0, fn = 0;
    std::array<double, perception::kDetectionClassCount> class_tp{}, class_det{};
    // Table 5.
    double images_localized = 0, objects_localized = 0, objects_missed = 0, false_positives = 0;
    double background_rejected = 0;
    // Why each missed object was missed (the first stage that lost it), by class.
    struct Misses {
        double presence = 0, not_localized = 0, background = 0, low_probability = 0,
               wrong_class = 0;
    };
    std::array<Misses, perception::kDetectionClassCount> misses{};
};

double Safe(double a, double b) { return b > 0 ? a / b : 0.0; }

// FORAGER_BENCH_CASCADE_LIST_MISSES set: a line per object the cascade with
// presence detection missed, for looking at them by hand.
const bool kListMisses = std::getenv("FORAGER_BENCH_CASCADE_LIST_MISSES") != nullptr;

void ListMiss(const ImageData& image, const perception::LabelledObject& o, const char* reason) {
    double nearest = 1e9;
    for (const auto& k : image.candidates) {
        nearest = std::min(nearest, std::hypot(k.x - o.centre_x_px, k.y - o.centre_y_px));
    }
    std::printf("miss %s %s box %dx%d at (%.0f, %.0f), %zu candidates, nearest %.0f px: %s\n",
                image.file.c_str(), perception::ToString(o.label), o.box.x_max - o.box.x_min + 1,
                o.box.y_max - o.box.y_min + 1, o.centre_x_px, o.centre_y_px,
                image.candidates.size(), nearest, reason);
}

// One test image through the trained models (pd: presence gate on).
void Evaluate(const ImageData& image, const perception::PresenceDetector& presence,
              const perception::SampleClassifier& classifier, bool pd, double min_probability,
              Counts* c) {
    const bool present = !pd || presence.Predict(image.histogram).present;
    if (!present) {
        c->fn += static_cast<double>(image.objects.size());
        c->objects_missed += static_cast<double>(image.objects.size());
        if (image.objects.empty()) c->background_rejected += 1;
        for (const auto& o : image.objects) {
            c->misses[static_cast<std::size_t>(o.label)].presence += 1;
            if (kListMisses) ListMiss(image, o, "presence");
        }
        return;
    }
    c->images_localized += 1;
    // Localization (Table 5): objects with a candidate within 20 px.
    for (const auto& o : image.objects) {
        bool found = false;
        for (const auto& k : image.candidates) {
            found |= std::hypot(k.x - o.centre_x_px, k.y - o.centre_y_px) <= kMatchRadiusPx;
        }
        (found ? c->objects_localized : c->objects_missed) += 1;
    }
    for (const auto& k : image.candidates) {
        bool near = false;
        for (const auto& o : image.objects) {
            near |= std::hypot(k.x - o.centre_x_px, k.y - o.centre_y_px) <= kMatchRadiusPx;
        }
        if (!near) c->false_positives += 1;
    }
    // Detections (Table 6), matched greedily by probability.
    struct Det {
        double x, y, p;
        DetectionClass cls;
    };
    std::vector<Det> dets;
    std::vector<perception::ClassProbabilities> probabilities;
    for (const auto& k : image.candidates) {
        const auto p = classifier.Classify(k.features);
        probabilities.push_back(p);
        if (p.best == DetectionClass::kBackground || p.best_probability < min_probability) continue;
        dets.push_back({k.x, k.y, p.best_probability, p.best});
    }
    std::sort(dets.begin(), dets.end(), [](const Det& a, const Det& b) { return a.p > b.p; });
    std::vector<bool> used(image.objects.size(), false);
    for (const auto& d : dets) {
        c->class_det[static_cast<std::size_t>(d.cls)] += 1;
        bool hit = false;
        for (std::size_t i = 0; i < image.objects.size(); ++i) {
            const auto& o = image.objects[i];
            if (used[i] || o.label != d.cls) continue;
            if (std::hypot(d.x - o.centre_x_px, d.y - o.centre_y_px) <= kMatchRadiusPx) {
                used[i] = true;
                hit = true;
                break;
            }
        }
        if (hit) {
            c->tp += 1;
            c->class_tp[static_cast<std::size_t>(d.cls)] += 1;
        } else {
            c->fp += 1;
        }
    }
    for (std::size_t i = 0; i < image.objects.size(); ++i) {
        if (used[i]) continue;
        c->fn += 1;
        const auto& o = image.objects[i];
        auto& why = c->misses[static_cast<std::size_t>(o.label)];
        bool near = false, right_but_unsure = false, other_class = false;
        for (std::size_t k = 0; k < image.candidates.size(); ++k) {
            const auto& cand = image.candidates[k];
            if (std::hypot(cand.x - o.centre_x_px, cand.y - o.centre_y_px) > kMatchRadiusPx) continue;
            near = true;
            const auto& p = probabilities[k];
            right_but_unsure |= p.best == o.label;
            other_class |= p.best != o.label && p.best != DetectionClass::kBackground &&
                           p.best_probability >= min_probability;
        }
        const char* reason = "background";
        if (!near) {
            why.not_localized += 1;
            reason = "not_localized";
        } else if (other_class) {
            why.wrong_class += 1;
            reason = "other_class";
        } else if (right_but_unsure) {
            why.low_probability += 1;
            reason = "below_min_probability";
        } else {
            why.background += 1;
        }
        if (pd && kListMisses) ListMiss(image, o, reason);
    }
}

TEST(CascadeBench, LeaveOneEnvironmentOutAndTimes) {
    cv::setNumThreads(1);  // "on one core"
    const auto dataset_dir = bench::EnsurePerceptionDataset();
    ASSERT_TRUE(dataset_dir.ok) << dataset_dir.error;
    std::string error;
    const auto dataset = mission::ReadLabelledDataset(dataset_dir.folder, &error);
    ASSERT_TRUE(dataset) << error;

    // Saliency, localization and features once per image: they do not depend on the fold.
    perception::CascadeParams cascade_params;
    // For exploring other operating points by hand; the JSON is meant for the defaults.
    if (const char* nu = std::getenv("FORAGER_BENCH_CASCADE_NU")) {
        cascade_params.localization.nu = std::atof(nu);
        std::printf("nu = %g (FORAGER_BENCH_CASCADE_NU)\n", cascade_params.localization.nu);
    }
    perception::ClassifierParams classifier_params;
    if (const char* w = std::getenv("FORAGER_BENCH_SHAPE_WEIGHT")) {
        classifier_params.shape_weight = std::atof(w);
        std::printf("shape weight = %g (FORAGER_BENCH_SHAPE_WEIGHT)\n", classifier_params.shape_weight);
    }
    if (const char* w = std::getenv("FORAGER_BENCH_BACKGROUND_WEIGHT")) {
        classifier_params.background_weight = std::atof(w);
        std::printf("background weight = %g (FORAGER_BENCH_BACKGROUND_WEIGHT)\n",
                    classifier_params.background_weight);
    }
    perception::SaliencyComputer saliency(cascade_params.saliency_method);
    perception::Localizer localizer(cascade_params.localization);
    std::vector<ImageData> images;
    std::vector<perception::BlobCandidate> blobs;
    cv::Mat map;
    std::set<std::string> environments;
    // The camera of each image: the configured one at the pitch of its view
    // (views.csv), for the classifier's sizes in metres.
    const mission::CameraSection dataset_camera = bench::PerceptionDatasetCamera();
    auto camera_of = [&](const mission::LabelledImage& image) {
        return mission::CameraModelOfImage(dataset_camera, image);
    };
    for (const auto& li : dataset->images) {
        const cv::Mat bgr = cv::imread((dataset->folder / li.file).string(), cv::IMREAD_COLOR);
        ASSERT_FALSE(bgr.empty()) << li.file;
        ASSERT_TRUE(li.camera_pitch_rad) << li.file << " has no pitch in views.csv";
        const auto camera = camera_of(li);
        ImageData d;
        d.source = &li;
        d.file = li.file;
        d.environment = li.environment;
        d.objects = li.objects;
        environments.insert(li.environment);
        saliency.Compute(bgr, map);
        perception::SaliencyHistogram(map, d.histogram);
        d.histogram = d.histogram.clone();
        localizer.Localize(bgr, map, &blobs);
        for (auto& b : blobs) {
            b.metres_per_px = perception::MetresPerPixel(
                camera, bgr.size(), {b.centre_x_px, b.centre_y_px}, cascade_params.ground_z_m,
                cascade_params.max_ground_distance_m);
            Candidate k;
            k.x = b.centre_x_px;
            k.y = b.centre_y_px;
            perception::ComputeFeatures(b, classifier_params.features, &k.features);
            k.train_label = perception::CandidateLabel(b, d.objects, kMatchRadiusPx);
            d.candidates.push_back(std::move(k));
        }
        images.push_back(std::move(d));
    }
    ASSERT_EQ(environments.size(), 3u);

    Counts pd, nopd;
    std::vector<double> t_loc, t_cls, t_bg, t_obj;
    for (const auto& held_out : environments) {
        cv::Mat presence_features;
        std::vector<bool> presence_labels;
        std::vector<perception::TrainingSample> samples;
        for (const auto& d : images) {
            if (d.environment == held_out) continue;
            presence_features.push_back(d.histogram);
            presence_labels.push_back(!d.objects.empty());
            for (const auto& k : d.candidates) {
                if (!k.train_label) continue;
                samples.push_back({k.features, *k.train_label});
            }
        }
        perception::PresenceDetector presence;
        ASSERT_TRUE(presence.Train(presence_features, presence_labels, &error)) << error;
        perception::ClassifierTrainingReport report;
        auto classifier = perception::SampleClassifier::Train(samples, classifier_params, &error,
                                                              &report);
        ASSERT_TRUE(classifier) << error;
        std::printf("fold %s: %d blobs, C=%g, cv F1 %.3f, %d SVs, vote agreement %.3f\n",
                    held_out.c_str(), report.samples, report.chosen_c, report.cv_f1,
                    report.support_vectors, report.vote_agreement);
        for (const auto& d : images) {
            if (d.environment != held_out) continue;
            Evaluate(d, presence, *classifier, true, cascade_params.min_probability, &pd);
            Evaluate(d, presence, *classifier, false, cascade_params.min_probability, &nopd);
        }

        // Times: the full cascade on this fold's test images (40 of each kind).
        perception::DetectionCascade cascade(cascade_params, *classifier, presence);
        std::vector<perception::Detection> detections;
        std::vector<perception::BlobCandidate> cands;
        int n_obj = 0, n_bg = 0;
        // Thread CPU time: "on one core", and fair on a machine shared with other work.
        struct Clock {
            static double now() {
                timespec t{};
                clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
                return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
            }
        };
        auto ms = [](double a, double b) { return b - a; };
        for (const auto& d : images) {
            if (d.environment != held_out) continue;
            const bool object = !d.objects.empty();
            if ((object && n_obj >= 40) || (!object && n_bg >= 40)) continue;
            const cv::Mat bgr = cv::imread((dataset->folder / d.file).string(), cv::IMREAD_COLOR);
            const drivers::camera::CameraModel camera = camera_of(*d.source);
            const auto t0 = Clock::now();
            cascade.Detect(bgr, 0, camera, &detections);
            const auto t1 = Clock::now();
            (object ? t_obj : t_bg).push_back(ms(t0, t1));
            (object ? n_obj : n_bg) += 1;
            if (!object) continue;
            const cv::Mat& s = cascade.ComputeSaliency(bgr);
            const auto t2 = Clock::now();
            cascade.Localize(bgr, s, &cands);
            const auto t3 = Clock::now();
            for (auto& k : cands) {
                k.metres_per_px = perception::MetresPerPixel(
                    camera, bgr.size(), {k.centre_x_px, k.centre_y_px}, cascade_params.ground_z_m,
                    cascade_params.max_ground_distance_m);
                cascade.Classify(k);
            }
            const auto t4 = Clock::now();
            t_loc.push_back(ms(t2, t3));
            t_cls.push_back(ms(t3, t4));
        }
    }

    bench::BenchJson json("perception");
    auto put = [&](const std::string& prefix, const Counts& c) {
        const double p = Safe(c.tp, c.tp + c.fp);
        const double r = Safe(c.tp, c.tp + c.fn);
        json.Set("cascade." + prefix + ".precision", p);
        json.Set("cascade." + prefix + ".recall", r);
        json.Set("cascade." + prefix + ".f1", Safe(2 * p * r, p + r));
        for (DetectionClass k : perception::kSampleClasses) {
            const auto i = static_cast<std::size_t>(k);
            json.Set("cascade." + prefix + ".precision." + perception::ToString(k),
                     Safe(c.class_tp[i], c.class_det[i]));
        }
        const double objects = c.objects_localized + c.objects_missed;
        json.Set("localization." + prefix + ".within_20px", Safe(c.objects_localized, objects));
        json.Set("localization." + prefix + ".images_localized", c.images_localized);
        json.Set("localization." + prefix + ".objects_localized", c.objects_localized);
        json.Set("localization." + prefix + ".objects_missed", c.objects_missed);
        json.Set("localization." + prefix + ".false_positives", c.false_positives);
        json.Set("localization." + prefix + ".background_rejected", c.background_rejected);
        std::printf("%s: P %.3f R %.3f F1 %.3f (tp %.0f fp %.0f fn %.0f); localized %.0f / %.0f, "
                    "%.0f candidate false positives, %.0f images localized\n",
                    prefix.c_str(), p, r, Safe(2 * p * r, p + r), c.tp, c.fp, c.fn,
                    c.objects_localized, objects, c.false_positives, c.images_localized);
        Counts::Misses total;
        for (DetectionClass k : perception::kSampleClasses) {
            const auto i = static_cast<std::size_t>(k);
            const auto& m = c.misses[i];
            std::printf("  %-6s precision %.3f (%.0f / %.0f); missed: presence %.0f, not localized "
                        "%.0f, background %.0f, below min probability %.0f, other class %.0f\n",
                        perception::ToString(k), Safe(c.class_tp[i], c.class_det[i]),
                        c.class_tp[i], c.class_det[i], m.presence, m.not_localized, m.background,
                        m.low_probability, m.wrong_class);
            total.presence += m.presence;
            total.not_localized += m.not_localized;
            total.background += m.background;
            total.low_probability += m.low_probability;
            total.wrong_class += m.wrong_class;
        }
        // Where the recall goes: the stage that lost each missed object.
        json.Set("cascade." + prefix + ".missed.presence", total.presence);
        json.Set("cascade." + prefix + ".missed.not_localized", total.not_localized);
        json.Set("cascade." + prefix + ".missed.background", total.background);
        json.Set("cascade." + prefix + ".missed.below_min_probability", total.low_probability);
        json.Set("cascade." + prefix + ".missed.other_class", total.wrong_class);
    };
    put("pd", pd);
    put("nopd", nopd);
    json.Set("cascade.nu", cascade_params.localization.nu);
    json.Set("time.localization_ms_median", bench::Median(t_loc));
    json.Set("time.classification_ms_median", bench::Median(t_cls));
    json.Set("time.cascade_background_ms_median", bench::Median(t_bg));
    json.Set("time.cascade_object_ms_median", bench::Median(t_obj));
    std::printf("times (thread CPU ms, median): localization %.2f, classification %.2f, cascade background "
                "%.2f, cascade object %.2f\n",
                bench::Median(t_loc), bench::Median(t_cls), bench::Median(t_bg),
                bench::Median(t_obj));
    if (!std::getenv("FORAGER_BENCH_CASCADE_NU")) json.Merge();
}

}  // namespace

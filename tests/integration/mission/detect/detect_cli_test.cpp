// `forager train-detector` and `forager detect` as a user runs them: train on
// a small exported sim data set, detect on one of its images, and clear
// errors for missing or broken model files and bad arguments.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "hal/sim/camera/dataset_export.hpp"

#include "tests/integration/mission/forager_process.hpp"

namespace {

using Result = forager::testing::ForagerResult;
using forager::testing::RunForager;

namespace fs = std::filesystem;
namespace hal = forager::hal;

fs::path TempDir(const std::string& name) {
    return forager::testing::FreshTempDir("detect-cli", name);
}

std::string Read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

TEST(DetectCli, GivenAnExportedDataSetWhenTrainedAndDetectedThenModelsJsonAndOverlaysAreWritten) {
    const fs::path data = TempDir("data");
    hal::sim::DatasetExportOptions o;
    o.output_dir = data.string();
    o.seed = 21;
    o.environments = {hal::sim::Environment::kSand};
    o.images_per_class = 3;
    o.background_images = 8;
    o.worlds_per_environment = 1;
    ASSERT_TRUE(hal::sim::ExportDataset(o));

    const fs::path models = TempDir("models");
    Result r = RunForager("train-detector " + data.string() + " -o " + models.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("support vectors"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(models / "presence.yaml"));
    EXPECT_TRUE(fs::exists(models / "classifier.yaml"));

    const fs::path out = TempDir("out");
    const fs::path image = data / "sand" / "tube" / "image_0000.png";
    ASSERT_TRUE(fs::exists(image));
    r = RunForager("detect " + image.string() + " --models " + models.string() + " -o " +
                   out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string json = Read(out / "image_0000.json");
    EXPECT_NE(json.find("\"detections\""), std::string::npos) << json;
    EXPECT_NE(json.find("\"presence\""), std::string::npos) << json;
    EXPECT_NE(json.find("\"size\": [640, 480]"), std::string::npos) << json;
    EXPECT_TRUE(fs::exists(out / "image_0000_overlay.png"));

    // Without presence detection every image goes on to localization.
    r = RunForager("detect " + image.string() + " --models " + models.string() + " -o " +
                   out.string() + " --no-presence");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    fs::remove_all(data);
    fs::remove_all(models);
    fs::remove_all(out);
}

TEST(DetectCli, GivenMissingOrBrokenModelsWhenDetectingThenAClearErrorAndExitCode1) {
    const fs::path models = TempDir("bad-models");
    const fs::path out = TempDir("bad-out");
    const std::string image = std::string(FORAGER_SOURCE_DIR) + "/README.md";
    Result r = RunForager("detect " + image + " --models " + models.string() + " -o " + out.string());
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("presence.yaml"), std::string::npos) << r.output;

    // A good presence model but a broken classifier: the message names the file.
    std::ofstream(models / "classifier.yaml") << "%YAML:1.0\nformat: forager-sample-classifier\n";
    const fs::path shipped = fs::path(FORAGER_SOURCE_DIR) / "config/models/presence.yaml";
    ASSERT_TRUE(fs::exists(shipped));
    fs::copy_file(shipped, models / "presence.yaml", fs::copy_options::overwrite_existing);
    r = RunForager("detect " + image + " --models " + models.string() + " -o " + out.string());
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("classifier.yaml"), std::string::npos) << r.output;
    fs::remove_all(models);
    fs::remove_all(out);
}

TEST(DetectCli, GivenTheShippedModelsWhenDetectingAnUnreadableImageThenExitCode1) {
    const fs::path out = TempDir("unreadable");
    const Result r = RunForager("detect /nonexistent/picture.png -o " + out.string());
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("not a readable image"), std::string::npos) << r.output;
    fs::remove_all(out);
}

TEST(DetectCli, GivenBadArgumentsThenUsageAndExitCode2) {
    EXPECT_EQ(RunForager("detect").exit_code, 2);
    EXPECT_EQ(RunForager("detect a.png").exit_code, 2);  // no -o
    EXPECT_EQ(RunForager("detect a.png -o /tmp/x --camera 7").exit_code, 2);
    EXPECT_EQ(RunForager("train-detector").exit_code, 2);
    EXPECT_EQ(RunForager("train-detector /tmp").exit_code, 2);  // no -o
    EXPECT_EQ(RunForager("train-detector /tmp -o /tmp/x --shape-weight -1").exit_code, 2);
    EXPECT_EQ(RunForager("train-detector /tmp -o /tmp/x --background-weight 0").exit_code, 2);
    EXPECT_EQ(RunForager("detect --help").exit_code, 0);
    const Result r = RunForager("train-detector /nonexistent -o /tmp/forager-x");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.output.find("labels.csv"), std::string::npos) << r.output;
}

}  // namespace

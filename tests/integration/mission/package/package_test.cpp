// The Debian package as the rover computer receives it: packed with cpack
// from this build folder (what `make package` does), unpacked with dpkg-deb
// like dpkg would install it, and then used: the executable runs, the
// shipped configuration loads, systemd accepts the unit, and the unit's
// command makes a run folder under the configured data directory.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/integration/mission/forager_process.hpp"

namespace {

using Result = forager::testing::ForagerResult;
using forager::testing::ReadWholeFile;
using forager::testing::RunShell;

namespace fs = std::filesystem;

bool HaveTool(const std::string& tool) {
    return RunShell("command -v " + tool + " >/dev/null").exit_code == 0;
}

std::string Quote(const fs::path& path) { return "'" + path.string() + "'"; }

class DebianPackage : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        if (!HaveTool("dpkg-deb")) {
            skip_reason_ = new std::string("dpkg-deb is not installed");
            return;
        }
        dir_ = new fs::path(fs::temp_directory_path() /
                            ("forager-package-" + std::to_string(getpid())));
        fs::remove_all(*dir_);
        fs::create_directories(*dir_);
        std::string error;
        deb_ = new fs::path(PackedDeb(&error));
        if (deb_->empty()) {
            error_ = new std::string(error);
            return;
        }
        const Result x = RunShell("dpkg-deb -x " + Quote(*deb_) + " " + Quote(*dir_ / "root") +
                               " && dpkg-deb -e " + Quote(*deb_) + " " +
                               Quote(*dir_ / "control"));
        if (x.exit_code != 0) error_ = new std::string("dpkg-deb failed:\n" + x.output);
    }

    // The .deb of this build folder, packed by cpack into its own output
    // folder (`make package` may run beside the tests). Each test is its own
    // process under ctest: the first packs, the others reuse the package
    // while it is newer than everything that goes into it.
    static fs::path PackedDeb(std::string* error) {
        const fs::path out = fs::path(FORAGER_BINARY_DIR) / "package-test";
        fs::create_directories(out);
        const int lock = open((out / ".lock").c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
        if (lock >= 0) flock(lock, LOCK_EX);
        fs::path deb;
        for (const auto& entry : fs::directory_iterator(out)) {
            if (entry.path().extension() == ".deb") deb = entry.path();
        }
        const fs::path source = FORAGER_SOURCE_DIR;
        const std::vector<fs::path> inputs = {
            FORAGER_EXECUTABLE, FORAGER_CPACK_CONFIG, source / "config/rover-linux.yaml",
            source / "config/models", source / "config/worlds", source / "README.md",
            source / "toolchain/forager.service", source / "toolchain/forager.default",
            source / "toolchain/debian/conffiles", source / "toolchain/debian/postinst",
            source / "toolchain/debian/prerm", source / "toolchain/debian/postrm"};
        bool fresh = !deb.empty();
        for (const auto& input : inputs) {
            std::error_code ec;
            const auto t = fs::last_write_time(input, ec);
            if (!ec && fresh && t > fs::last_write_time(deb)) fresh = false;
        }
        if (!fresh) {
            if (!deb.empty()) fs::remove(deb);
            deb.clear();
            const Result packed = RunShell(std::string(Quote(FORAGER_CPACK_COMMAND)) + " --config " +
                                        Quote(FORAGER_CPACK_CONFIG) + " -G DEB -B " + Quote(out));
            for (const auto& entry : fs::directory_iterator(out)) {
                if (entry.path().extension() == ".deb") deb = entry.path();
            }
            if (packed.exit_code != 0 || deb.empty()) {
                *error = "cpack failed (exit " + std::to_string(packed.exit_code) + "):\n" +
                         packed.output;
                deb.clear();
            }
        }
        if (lock >= 0) close(lock);
        return deb;
    }

    static void TearDownTestSuite() {
        if (dir_ != nullptr) fs::remove_all(*dir_);
    }

    void SetUp() override {
        if (skip_reason_ != nullptr) GTEST_SKIP() << *skip_reason_;
        ASSERT_EQ(error_, nullptr) << *error_;
    }

    static fs::path Root() { return *dir_ / "root"; }
    static fs::path Unit() { return Root() / "lib/systemd/system/forager.service"; }

    static std::string Field(const std::string& name) {
        const Result r = RunShell("dpkg-deb -f " + Quote(*deb_) + " " + name);
        return r.exit_code == 0 ? r.output : std::string();
    }

    // The shell command of ExecStart= with systemd's escapes ($$, %%) undone.
    static std::string ServiceShellCommand() {
        std::istringstream unit(ReadWholeFile(Unit()));
        std::string line;
        while (std::getline(unit, line)) {
            const std::string prefix = "ExecStart=/bin/sh -c '";
            if (line.rfind(prefix, 0) != 0 || line.back() != '\'') continue;
            std::string body = line.substr(prefix.size(), line.size() - prefix.size() - 1);
            std::string out;
            for (std::size_t i = 0; i < body.size(); ++i) {
                out += body[i];
                if ((body[i] == '$' || body[i] == '%') && i + 1 < body.size() &&
                    body[i + 1] == body[i]) {
                    ++i;
                }
            }
            return out;
        }
        return {};
    }

    static std::string* skip_reason_;
    static std::string* error_;
    static fs::path* dir_;
    static fs::path* deb_;
};

std::string* DebianPackage::skip_reason_ = nullptr;
std::string* DebianPackage::error_ = nullptr;
fs::path* DebianPackage::dir_ = nullptr;
fs::path* DebianPackage::deb_ = nullptr;

TEST_F(DebianPackage, HoldsTheExecutableConfigurationUnitAndShareFolders) {
    const fs::path forager = Root() / "usr/bin/forager";
    ASSERT_TRUE(fs::exists(forager));
    EXPECT_EQ(access(forager.c_str(), X_OK), 0) << "not executable";
    // The default configuration is the repository's linux one, unchanged.
    const fs::path config = Root() / "etc/forager/rover.yaml";
    ASSERT_TRUE(fs::exists(config));
    EXPECT_EQ(ReadWholeFile(config),
              ReadWholeFile(fs::path(FORAGER_SOURCE_DIR) / "config/rover-linux.yaml"));
    EXPECT_TRUE(fs::exists(Unit()));
    EXPECT_NE(ReadWholeFile(Root() / "etc/default/forager").find("FORAGER_DATA_DIR=/var/lib/forager"),
              std::string::npos);
    for (const char* share : {"models", "worlds"}) {
        if (fs::is_directory(fs::path(FORAGER_SOURCE_DIR) / "config" / share)) {
            EXPECT_TRUE(fs::is_directory(Root() / "usr/share/forager" / share)) << share;
        }
    }
}

// Every leaf key of a YAML mapping, dotted ("cameras.camera_0.device"), with its scalar value.
void CollectLeaves(const YAML::Node& node, const std::string& prefix,
                   std::map<std::string, std::string>* leaves) {
    if (node.IsMap()) {
        for (const auto& entry : node) {
            const std::string key = entry.first.as<std::string>();
            CollectLeaves(entry.second, prefix.empty() ? key : prefix + "." + key, leaves);
        }
    } else {
        (*leaves)[prefix] = node.IsScalar() ? node.as<std::string>() : std::string();
    }
}

TEST_F(DebianPackage, ShippedConfigurationHasTheDeskKeysAndNamesRealDevices) {
    // Given the shipped configuration and the repository's desk (sim) one
    std::map<std::string, std::string> shipped;
    std::map<std::string, std::string> desk;
    CollectLeaves(YAML::LoadFile((Root() / "etc/forager/rover.yaml").string()), "", &shipped);
    CollectLeaves(YAML::LoadFile(std::string(FORAGER_SOURCE_DIR) + "/config/rover.yaml"), "",
                  &desk);
    // Then both set the same keys, so a key added to one is not forgotten in the other
    std::set<std::string> shipped_keys;
    std::set<std::string> desk_keys;
    for (const auto& [key, value] : shipped) shipped_keys.insert(key);
    for (const auto& [key, value] : desk) desk_keys.insert(key);
    EXPECT_EQ(shipped_keys, desk_keys);
    // And the service's file is for the linux backend: no device is a simulated one
    EXPECT_EQ(shipped["hal.backend"], "linux");
    for (const auto& [key, value] : shipped) {
        EXPECT_NE(value.rfind("sim:", 0), 0u) << key << ": " << value;
    }
}

TEST_F(DebianPackage, ControlNamesRuntimeLibrariesConffilesAndScripts) {
    EXPECT_EQ(Field("Package"), "forager\n");
    // dpkg-shlibdeps found the libraries the executable links against.
    const std::string depends = Field("Depends");
    for (const char* library : {"libc6", "libstdc++6", "libyaml-cpp"}) {
        EXPECT_NE(depends.find(library), std::string::npos) << library << " in " << depends;
    }
    // Local edits of the configuration survive upgrades.
    const std::string conffiles = ReadWholeFile(*dir_ / "control/conffiles");
    EXPECT_NE(conffiles.find("/etc/forager/rover.yaml"), std::string::npos) << conffiles;
    EXPECT_NE(conffiles.find("/etc/default/forager"), std::string::npos) << conffiles;
    EXPECT_EQ(access((*dir_ / "control/postinst").c_str(), X_OK), 0);
    EXPECT_NE(ReadWholeFile(*dir_ / "control/postinst").find("enable forager.service"),
              std::string::npos);
}

TEST_F(DebianPackage, ExtractedExecutableRunsAndLoadsTheShippedConfiguration) {
    const std::string forager = Quote(Root() / "usr/bin/forager");
    const Result help = RunShell(forager + " --help");
    EXPECT_EQ(help.exit_code, 0) << help.output;
    EXPECT_NE(help.output.find("run"), std::string::npos) << help.output;
    EXPECT_EQ(RunShell(forager + " run --help").exit_code, 0);
    // The service runs the shipped file on the linux backend: it must load as such.
    const Result config = RunShell(forager + " config --config " +
                                Quote(Root() / "etc/forager/rover.yaml") +
                                " --set hal.backend=linux");
    EXPECT_EQ(config.exit_code, 0) << config.output;
}

TEST_F(DebianPackage, UnitStartsTheLinuxRunAtBootWithRealTimeLimits) {
    const std::string unit = ReadWholeFile(Unit());
    const std::string command = ServiceShellCommand();
    EXPECT_NE(command.find("exec /usr/bin/forager run --hal linux --config "
                           "/etc/forager/rover.yaml --out \"$run_dir\""),
              std::string::npos)
        << command;
    for (const char* line : {"LimitRTPRIO=99\n", "LimitMEMLOCK=infinity\n", "Restart=on-failure\n",
                             "EnvironmentFile=-/etc/default/forager\n",
                             "WantedBy=multi-user.target\n"}) {
        EXPECT_NE(unit.find(line), std::string::npos) << line;
    }
}

TEST_F(DebianPackage, SystemdAcceptsTheUnit) {
    if (!HaveTool("systemd-analyze")) {
        GTEST_SKIP() << "systemd-analyze is not installed (apt-get install systemd)";
    }
    const Result r = RunShell("systemd-analyze verify " + Quote(Unit()));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(r.output.find("forager.service:"), std::string::npos) << r.output;
}

TEST_F(DebianPackage, ServiceCommandWritesARunFolderUnderTheDataDirectory) {
    std::string command = ServiceShellCommand();
    ASSERT_FALSE(command.empty());
    // The unpacked files stand in for the installed ones.
    for (const std::string installed : {"/usr/bin/forager", "/etc/forager/rover.yaml"}) {
        const auto at = command.find(installed);
        ASSERT_NE(at, std::string::npos) << installed;
        command.replace(at, installed.size(), (Root() / installed.substr(1)).string());
    }
    const fs::path data = *dir_ / "data";
    // Devices that exist nowhere: the run stops at opening them (exit 1),
    // after the run folder and its effective configuration were written.
    const std::string args =
        "--set imu.device=/nonexistent/forager-imu --set motors.can_interface=fgrnone0 "
        "--set lidar.bind_address=127.0.0.1";
    const std::string script = *dir_ / "start.sh";
    {
        std::ofstream out(script);
        out << command << "\n";
    }
    const Result r = RunShell("env FORAGER_DATA_DIR=" + Quote(data) + " FORAGER_ARGS='" + args +
                           "' /bin/sh " + Quote(script));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    ASSERT_TRUE(fs::is_symlink(data / "runs/latest")) << r.output;
    const fs::path run = fs::read_symlink(data / "runs/latest");
    EXPECT_EQ(run.parent_path(), data / "runs");
    // Named by the UTC start time: 20260101T120000Z.
    EXPECT_EQ(run.filename().string().size(), 16u) << run;
    EXPECT_EQ(run.filename().string().back(), 'Z') << run;
    EXPECT_TRUE(fs::exists(run / "config.yaml")) << r.output;
    EXPECT_NE(ReadWholeFile(run / "config.yaml").find("fgrnone0"), std::string::npos);
}

}  // namespace

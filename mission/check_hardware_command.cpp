#include "mission/check_hardware_command.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <set>

#include "hal/linux/hardware_probe.hpp"
#include "mission/args.hpp"
#include "mission/cli.hpp"
#include "mission/config/config_schema.hpp"

namespace forager::mission {

namespace {

constexpr std::size_t kVelodyneDataBytes = 1206;
constexpr std::size_t kVelodynePositionBytes = 512;
constexpr int kMaxDatagrams = 200;  // enough to characterise the stream; ends the wait
constexpr std::uint32_t kOdriveHeartbeatCmd = 0x01;

std::string Seconds(Duration d) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.1f s", ToSeconds(d));
    return text;
}

std::string Hex(unsigned value, int digits) {
    char text[16];
    std::snprintf(text, sizeof(text), "0x%0*X", digits, value);
    return text;
}

std::string Join(const std::vector<std::string>& items, const char* separator = ", ") {
    std::string out;
    for (const auto& item : items) {
        if (!out.empty()) out += separator;
        out += item;
    }
    return out;
}

HardwareCheck Found(std::string id, std::string name, std::string detail, bool needed = true) {
    return {std::move(id), std::move(name), needed, true, std::move(detail)};
}

HardwareCheck Missing(std::string id, std::string name, std::string reason, bool needed = true) {
    return {std::move(id), std::move(name), needed, false, std::move(reason)};
}

// --- network -------------------------------------------------------------------------------

HardwareCheck CheckNetwork(const LidarSection& lidar) {
    const std::string name = "network interfaces";
    const auto addresses = hal::ListUpIpv4Addresses();
    std::vector<std::string> listed;
    bool have_external = false;
    bool have_bind = false;
    std::uint32_t bind = 0;
    const bool bind_any = !hal::ParseIpv4(lidar.bind_address, &bind) || bind == 0;
    for (const auto& a : addresses) {
        listed.push_back(a.interface + " " + hal::FormatIpv4(a.address));
        if ((a.address >> 24) != 127) have_external = true;
        if (a.address == bind) have_bind = true;
    }
    const std::string all = listed.empty() ? "none up with IPv4" : Join(listed);
    if (bind_any) {
        if (!have_external) {
            return Missing("network", name,
                           "no interface up with an IPv4 address other than loopback (" + all +
                               "); the Velodyne needs one on its subnet");
        }
        return Found("network", name, all);
    }
    if (!have_bind) {
        return Missing("network", name,
                       "no interface has lidar.bind_address " + lidar.bind_address + " (" + all +
                           ")");
    }
    return Found("network", name, all);
}

// --- Velodyne ------------------------------------------------------------------------------

const char* VelodyneModel(std::uint8_t product_id) {
    switch (product_id) {
        case 0x21: return "HDL-32E";
        case 0x22: return "VLP-16";
        case 0x28: return "VLP-32C";
        case 0xA1: return "VLS-128";
        default: return nullptr;
    }
}

HardwareCheck CheckVelodynePort(const LidarSection& lidar, bool data, Duration wait) {
    const int port = data ? lidar.data_port : lidar.position_port;
    const std::size_t expected = data ? kVelodyneDataBytes : kVelodynePositionBytes;
    const std::string id = data ? "lidar.data" : "lidar.position";
    const std::string name = std::string("velodyne ") + (data ? "data" : "position") + " udp " +
                             lidar.bind_address + ":" + std::to_string(port);
    hal::UdpConfig config;
    config.bind_address = lidar.bind_address;
    config.port = static_cast<std::uint16_t>(port);
    config.accept_source = lidar.sensor_address;
    config.receive_buffer_bytes = lidar.receive_buffer_bytes;
    const hal::UdpProbeResult r = hal::ProbeUdpPort(
        config, wait, kMaxDatagrams, [&](std::span<const std::uint8_t> bytes) {
            if (bytes.size() != expected) return false;
            // Every data block starts with the flag 0xEEFF (wire bytes FF EE).
            return !data || (bytes[0] == 0xFF && bytes[1] == 0xEE);
        });
    if (!r.open.ok()) return Missing(id, name, "cannot listen: " + r.open.message(), data);
    if (r.receive_error != hal::IoStatus::kOk) {
        return Missing(id, name,
                       "receive failed (" + std::string(hal::ToString(r.receive_error)) + ")",
                       data);
    }
    if (r.accepted == 0) {
        std::string reason;
        if (r.datagrams == 0) {
            reason = "no packet within " + Seconds(wait);
        } else {
            std::vector<std::string> sizes;
            for (std::size_t s : r.rejected_sizes) sizes.push_back(std::to_string(s));
            reason = std::to_string(r.datagrams) + " datagrams, none a " +
                     std::to_string(expected) + "-byte Velodyne " +
                     (data ? "data" : "position") + " packet (sizes " + Join(sizes) + ")";
        }
        if (r.rejected_source > 0) {
            reason += "; " + std::to_string(r.rejected_source) +
                      " from senders other than lidar.sensor_address " + lidar.sensor_address;
        }
        return Missing(id, name, reason, data);
    }
    std::vector<std::string> from;
    for (std::uint32_t a : r.sources) from.push_back(hal::FormatIpv4(a));
    std::string detail = std::to_string(r.accepted) + " packets in " + Seconds(r.listened) +
                         " from " + Join(from);
    const std::uint8_t product_id = data ? r.last_accepted[1205] : 0;
    if (product_id != 0) {
        const char* model = VelodyneModel(product_id);
        detail += ", product id " + Hex(product_id, 2) + " (" + (model ? model : "unknown") + ")";
        if (model != nullptr && lidar.expected_model != model) {
            detail += ", but lidar.expected_model is " + lidar.expected_model;
        }
    }
    if (r.accepted < r.datagrams) {
        detail += "; " + std::to_string(r.datagrams - r.accepted) + " other datagrams";
    }
    return Found(id, name, detail, data);
}

// --- IMU -----------------------------------------------------------------------------------

std::uint16_t BigEndian16(const std::uint8_t* p) {
    return static_cast<std::uint16_t>(p[0] << 8 | p[1]);
}

// 3DM-GX3-25 `EA 02` reply: EA 02, 16 ASCII characters, checksum = byte sum (u16 big-endian).
bool ParseGx3ModelName(const std::vector<std::uint8_t>& r, std::string* model) {
    if (r.size() != 20 || r[0] != 0xEA || r[1] != 0x02) return false;
    std::uint16_t sum = 0;
    for (std::size_t i = 0; i < 18; ++i) sum = static_cast<std::uint16_t>(sum + r[i]);
    if (sum != BigEndian16(&r[18])) return false;
    std::string text(r.begin() + 2, r.begin() + 18);
    while (!text.empty() && (text.back() == ' ' || text.back() == '\0')) text.pop_back();
    *model = text;
    return true;
}

// 3DM-GX1 `F0` reply: F0, firmware word, checksum = header + word (u16 big-endian).
bool ParseGx1Firmware(const std::vector<std::uint8_t>& r, int* firmware) {
    if (r.size() != 5 || r[0] != 0xF0) return false;
    const std::uint16_t word = BigEndian16(&r[1]);
    if (static_cast<std::uint16_t>(0xF0 + word) != BigEndian16(&r[3])) return false;
    *firmware = word;
    return true;
}

HardwareCheck CheckImu(const ImuSection& imu, Duration wait) {
    const std::string name =
        "imu serial " + imu.device + " " + std::to_string(imu.baud_rate) + " baud";
    hal::SerialConfig config;
    config.device = imu.device;
    config.baud_rate = imu.baud_rate;
    // A unit in polled mode answers read-only identify queries (protocols.md 2.1, 2.3).
    const bool ask_gx3 = imu.protocol != "gx1";
    const bool ask_gx1 = imu.protocol != "gx3-25";
    std::vector<hal::SerialQuery> queries;
    if (ask_gx3) queries.push_back({{0xEA, 0x02}, 20});
    if (ask_gx1) queries.push_back({{0xF0}, 5});
    // A unit in continuous mode streams records by itself; a few records say so.
    const hal::SerialProbeResult r = hal::ProbeSerial(config, wait, 256, queries);
    if (!r.open.ok()) return Missing("imu", name, r.open.message());
    if (r.streamed_bytes > 0) {
        return Found("imu", name,
                     std::to_string(r.streamed_bytes) + " bytes in " + Seconds(r.listened) +
                         " (streaming)");
    }
    for (std::size_t i = 0; i < r.replies.size(); ++i) {
        const std::vector<std::uint8_t>& reply = r.replies[i];
        if (reply.empty()) continue;
        const bool gx3 = ask_gx3 && i == 0;
        if (gx3) {
            std::string model;
            if (ParseGx3ModelName(reply, &model)) {
                return Found("imu", name, "answers the GX3 identify query: " + model);
            }
            return Found("imu", name,
                         std::to_string(reply.size()) +
                             " bytes after the GX3 identify query, not a valid reply");
        }
        int firmware = 0;
        if (ParseGx1Firmware(reply, &firmware)) {
            return Found("imu", name,
                         "answers the GX1 firmware query: version " +
                             std::to_string(firmware / 1000) + "." +
                             std::to_string(firmware % 1000 / 100) + "." +
                             std::to_string(firmware % 100));
        }
        return Found("imu", name,
                     std::to_string(reply.size()) +
                         " bytes after the GX1 firmware query, not a valid reply");
    }
    return Missing("imu", name,
                   "opened, but no byte within " + Seconds(wait) +
                       " and no answer to an identify query (power, cable, baud rate?)");
}

// --- CAN -----------------------------------------------------------------------------------

std::vector<HardwareCheck> CheckCan(const MotorSection& motors, Duration wait) {
    std::vector<HardwareCheck> checks;
    const auto interfaces = hal::ListCanInterfaceInfo();
    std::vector<std::string> listed;
    for (const auto& i : interfaces) listed.push_back(i.name + (i.up ? " (up)" : " (down)"));
    const std::string all = listed.empty() ? "none" : Join(listed);
    const std::string ifname = motors.can_interface;
    const auto it = std::find_if(interfaces.begin(), interfaces.end(),
                                 [&](const hal::CanInterfaceInfo& i) { return i.name == ifname; });
    if (it == interfaces.end()) {
        checks.push_back(Missing("can.interfaces", "can interfaces",
                                 "no CAN interface '" + ifname + "' (CAN interfaces: " + all +
                                     ")"));
    } else if (!it->up) {
        checks.push_back(Missing("can.interfaces", "can interfaces",
                                 ifname + " is down: ip link set " + ifname +
                                     " up type can bitrate <bus rate>"));
    } else {
        checks.push_back(Found("can.interfaces", "can interfaces", all));
    }

    const std::string frames_name = ifname + " frames";
    const std::string heartbeat_name = "motor heartbeats (" + motors.protocol + ")";
    const bool odrive = motors.protocol == "odrive";
    auto missing_both = [&](const std::string& reason) {
        checks.push_back(Missing("can.frames", frames_name, reason));
        if (odrive) checks.push_back(Missing("motors.heartbeat", heartbeat_name, reason));
    };
    if (!checks.back().found) {
        missing_both("no bus to listen on");
        return checks;
    }
    const std::set<int> wanted(motors.node_ids.begin(), motors.node_ids.end());
    auto heard_nodes = [](const hal::CanProbeResult& r) {
        std::set<int> heard;
        for (std::uint32_t id : r.standard_data_ids) {
            if ((id & 0x1F) == kOdriveHeartbeatCmd) heard.insert(static_cast<int>(id >> 5));
        }
        return heard;
    };
    hal::CanConfig config;
    config.interface = ifname;
    // Once every motor controller was heard the bus is known to work.
    const hal::CanProbeResult r =
        hal::ProbeCanBus(config, wait, [&](const hal::CanProbeResult& so_far) {
            return odrive && !wanted.empty() && heard_nodes(so_far) == wanted;
        });
    if (!r.open.ok()) {
        missing_both("cannot open: " + r.open.message());
        return checks;
    }
    const std::set<int> heard = heard_nodes(r);
    std::vector<std::string> error_text;
    for (const auto& [what, count] : r.errors) error_text.push_back(what + " x" + std::to_string(count));
    const std::string error_note =
        error_text.empty() ? "" : "; error events: " + Join(error_text) +
                                      ", state " + hal::ToString(r.state);
    if (r.frames == 0) {
        checks.push_back(Missing("can.frames", frames_name,
                                 "no frame within " + Seconds(wait) + error_note));
    } else {
        checks.push_back(Found("can.frames", frames_name,
                               std::to_string(r.frames) + " frames with " +
                                   std::to_string(r.ids.size()) + " identifiers in " +
                                   Seconds(r.listened) + error_note));
    }
    if (odrive) {
        std::vector<std::string> silent;
        std::vector<std::string> talking;
        for (int node : wanted) {
            (heard.count(node) ? talking : silent)
                .push_back(std::to_string(node) + " (" +
                           Hex(static_cast<unsigned>(node) << 5 | kOdriveHeartbeatCmd, 3) + ")");
        }
        if (silent.empty()) {
            checks.push_back(Found("motors.heartbeat", heartbeat_name, "nodes " + Join(talking)));
        } else {
            checks.push_back(Missing("motors.heartbeat", heartbeat_name,
                                     "no heartbeat within " + Seconds(wait) + " from node(s) " +
                                         Join(silent) +
                                         (talking.empty() ? "" : "; heard " + Join(talking))));
        }
    }
    return checks;
}

// --- cameras -------------------------------------------------------------------------------

std::vector<HardwareCheck> CheckCameras(const RoverConfig& config) {
    std::vector<HardwareCheck> checks;
    // Aravis' in-process fake camera stands in for a real one on a bench.
    const bool with_fake = std::any_of(config.cameras.begin(), config.cameras.end(),
                                       [](const CameraSection& c) {
                                           return c.device.rfind("Fake", 0) == 0;
                                       });
    const std::vector<std::string> aravis = hal::ListAravisCameras(with_fake);
    checks.push_back(aravis.empty()
                         ? Missing("cameras.aravis", "aravis cameras", "none found", false)
                         : Found("cameras.aravis", "aravis cameras", Join(aravis), false));

    const std::vector<hal::VideoDeviceInfo> video = hal::ListVideoDevices();
    std::vector<std::string> video_text;
    for (const auto& d : video) video_text.push_back(d.path + " (" + d.description + ")");
    checks.push_back(video.empty()
                         ? Missing("cameras.v4l2", "v4l2 devices", "no /dev/video*", false)
                         : Found("cameras.v4l2", "v4l2 devices", Join(video_text), false));

    const hal::UsbCameraListing usb = hal::ListUsbCameras();
    if (!usb.status.ok()) {
        checks.push_back(Missing("cameras.usb", "usb point grey cameras",
                                 "libusb: " + usb.status.message(), false));
    } else if (usb.cameras.empty()) {
        checks.push_back(Missing("cameras.usb", "usb point grey cameras",
                                 "no device of vendor 0x1E10", false));
    } else {
        std::vector<std::string> text;
        for (const auto& u : usb.cameras) {
            text.push_back(u.model + " at bus " + std::to_string(u.bus) + " address " +
                           std::to_string(u.address));
        }
        checks.push_back(Found("cameras.usb", "usb point grey cameras", Join(text), false));
    }

    for (std::size_t i = 0; i < config.cameras.size(); ++i) {
        const CameraSection& camera = config.cameras[i];
        const std::string id = "camera." + std::to_string(i);
        const std::string name = "camera " + camera.name + " (" +
                                 (camera.device.empty() ? "first Aravis camera" : camera.device) +
                                 ")";
        const std::string key = "cameras.camera_" + std::to_string(i) + ".device";
        if (camera.device.rfind("sim:", 0) == 0) {
            checks.push_back(Missing(id, name,
                                     "a sim camera; set " + key +
                                         " to an Aravis camera id or /dev/videoN"));
        } else if (camera.device.rfind("/dev/video", 0) == 0) {
            const auto it = std::find_if(video.begin(), video.end(), [&](const hal::VideoDeviceInfo& d) {
                return d.path == camera.device;
            });
            if (it == video.end()) {
                checks.push_back(Missing(id, name, "no such V4L2 device"));
            } else if (!it->capture) {
                checks.push_back(Missing(id, name, it->description));
            } else {
                checks.push_back(Found(id, name, "V4L2 " + it->description));
            }
        } else if (camera.device.empty()) {
            checks.push_back(aravis.empty()
                                 ? Missing(id, name, "Aravis finds no camera")
                                 : Found(id, name, "Aravis camera " + aravis.front()));
        } else if (std::find(aravis.begin(), aravis.end(), camera.device) != aravis.end()) {
            checks.push_back(Found(id, name, "Aravis camera"));
        } else {
            checks.push_back(Missing(id, name,
                                     "Aravis finds no camera with this id (found: " +
                                         (aravis.empty() ? "none" : Join(aravis)) + ")"));
        }
    }
    return checks;
}

}  // namespace

std::vector<HardwareCheck> CheckHardware(const RoverConfig& config, Duration wait) {
    std::vector<HardwareCheck> checks;
    checks.push_back(CheckNetwork(config.lidar));
    checks.push_back(CheckVelodynePort(config.lidar, true, wait));
    checks.push_back(CheckVelodynePort(config.lidar, false, wait));
    checks.push_back(CheckImu(config.imu, wait));
    for (auto& c : CheckCan(config.motors, wait)) checks.push_back(std::move(c));
    for (auto& c : CheckCameras(config)) checks.push_back(std::move(c));
    return checks;
}

std::string FormatCheck(const HardwareCheck& check) {
    std::string line = check.name + ": " + (check.found ? "found " : "missing: ") + check.detail;
    if (!check.needed) line += " (optional)";
    return line;
}

std::string CheckHardwareHelp() {
    return "options:\n"
           "  --config FILE      configuration (default: config/rover.yaml, else\n"
           "                     /etc/forager/rover.yaml)\n"
           "  --set KEY=VALUE    override one value (repeatable)\n"
           "  --wait-s S         how long to listen on each device (default 1)\n"
           "Each check prints 'found ...' or 'missing: <reason>'; lines marked (optional)\n"
           "are listed for information. Exit code 0 when every needed device is found.\n";
}

int CheckHardwareCommand(const std::vector<std::string>& argv) {
    RoverConfig config;
    ConfigSchema schema;
    BindRoverConfig(&config, &schema);
    std::string path;
    double wait_s = 1.0;
    try {
        const Args args(argv, {}, {"config", "set", "wait-s"});
        if (!args.positional().empty()) {
            throw UsageError("unexpected argument '" + args.positional().front() + "'");
        }
        path = args.Value("config").value_or(DefaultConfigPath());
        wait_s = args.Number("wait-s", 0.01, 60.0).value_or(1.0);
        schema.ApplyFile(path);
        schema.ApplyOverrides(args.Values("set"));
        const auto problems = CheckRoverConfig(config);
        if (!problems.empty()) {
            std::fprintf(stderr, "%s: inconsistent configuration:\n", path.c_str());
            for (const auto& p : problems) std::fprintf(stderr, "  %s\n", p.c_str());
            return kExitUsage;
        }
    } catch (const UsageError& e) {
        std::fprintf(stderr, "forager check-hardware: %s\n\nusage: forager check-hardware "
                             "[options]\n%s",
                     e.what(), CheckHardwareHelp().c_str());
        return kExitUsage;
    } catch (const ConfigError& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return kExitUsage;
    }

    std::printf("configuration %s\n", path.c_str());
    std::fflush(stdout);
    const auto checks = CheckHardware(config, FromSeconds(wait_s));
    int needed = 0;
    int missing = 0;
    for (const auto& check : checks) {
        std::printf("%s\n", FormatCheck(check).c_str());
        if (!check.needed) continue;
        ++needed;
        if (!check.found) ++missing;
    }
    if (missing == 0) {
        std::printf("all %d needed checks found their device\n", needed);
        return kExitOk;
    }
    std::printf("%d of %d needed checks missing\n", missing, needed);
    return kExitFailure;
}

}  // namespace forager::mission

#include "mission/plan_command.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>

#include "mission/args.hpp"
#include "mission/cli.hpp"
#include "planning/coverage/coverage_planner.hpp"
#include "planning/coverage/plan_export.hpp"
#include "planning/coverage/plan_metrics.hpp"

namespace forager::mission {

namespace pl = forager::planning;
namespace fs = std::filesystem;

namespace {

// Limits that keep a stray or hostile file from exhausting memory or time: far beyond any
// field or building map (a 2 km x 2 km field at 0.25 m is 64 M cells).
constexpr std::uintmax_t kMaxTextBytes = 64u << 20;
constexpr std::uintmax_t kMaxImageBytes = 512u << 20;
constexpr double kMaxCells = 80e6;
constexpr std::size_t kMaxPolygonVertices = 20000;

struct MapError {
    std::string message;
};

int Usage(const std::string& problem) {
    std::fprintf(stderr, "forager plan: %s\n\nusage: forager plan MAP --pitch-m P -o DIR\n%s",
                 problem.c_str(), PlanHelp().c_str());
    return kExitUsage;
}

int Fail(const std::string& problem) {
    std::fprintf(stderr, "forager plan: %s\n", problem.c_str());
    return kExitFailure;
}

std::optional<std::string> ReadText(const fs::path& path, std::string* error) {
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    if (ec || !fs::is_regular_file(path, ec)) {
        *error = "cannot read " + path.string() + " (no such file, or not a regular file)";
        return std::nullopt;
    }
    if (size > kMaxTextBytes) {
        *error = path.string() + " is larger than " + std::to_string(kMaxTextBytes >> 20) +
                 " MiB";
        return std::nullopt;
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        *error = "cannot open " + path.string();
        return std::nullopt;
    }
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) {
        *error = "read error on " + path.string();
        return std::nullopt;
    }
    return text.str();
}

std::string Lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string TrimmedStart(const std::string& text) {
    std::size_t i = 0;
    if (text.rfind("\xEF\xBB\xBF", 0) == 0) i = 3;  // UTF-8 byte-order mark
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    return text.substr(i, 32);
}

// ---- polygons from GeoJSON and WKT ----

enum class Coords { kAuto, kLonLat, kMetres };

struct ParsedPolygons {
    std::vector<pl::PolygonWithHoles> polygons;
    bool lonlat = false;
    std::size_t skipped_positions = 0;  // malformed coordinate entries
};

// A GeoJSON position [x, y, ...]; nullopt when malformed.
std::optional<pl::Point> Position(const YAML::Node& node) {
    if (!node.IsSequence() || node.size() < 2) return std::nullopt;
    try {
        const double x = node[0].as<double>();
        const double y = node[1].as<double>();
        if (!std::isfinite(x) || !std::isfinite(y)) return std::nullopt;
        return pl::Point(x, y);
    } catch (const YAML::Exception&) {
        return std::nullopt;
    }
}

pl::Ring RingOf(const YAML::Node& node, std::size_t& skipped) {
    pl::Ring ring;
    if (!node.IsSequence()) return ring;
    for (const YAML::Node& p : node) {
        if (const auto q = Position(p)) {
            ring.push_back(*q);
        } else {
            ++skipped;
        }
        if (ring.size() > kMaxPolygonVertices) break;
    }
    if (ring.size() >= 2 && (ring.front() - ring.back()).norm() == 0.0) ring.pop_back();
    return ring;
}

void PolygonOf(const YAML::Node& rings, ParsedPolygons& out) {
    if (!rings.IsSequence() || rings.size() == 0) return;
    pl::PolygonWithHoles polygon;
    polygon.outer = RingOf(rings[0], out.skipped_positions);
    for (std::size_t i = 1; i < rings.size(); ++i) {
        pl::Ring hole = RingOf(rings[i], out.skipped_positions);
        if (hole.size() >= 3) polygon.holes.push_back(std::move(hole));
    }
    if (polygon.outer.size() >= 3) out.polygons.push_back(std::move(polygon));
}

void Geometry(const YAML::Node& g, ParsedPolygons& out, int depth) {
    if (!g.IsMap() || depth > 8) return;
    const YAML::Node type = g["type"];
    if (!type || !type.IsScalar()) return;
    const std::string t = type.Scalar();
    if (t == "FeatureCollection") {
        if (g["features"] && g["features"].IsSequence()) {
            for (const YAML::Node& f : g["features"]) Geometry(f, out, depth + 1);
        }
    } else if (t == "Feature") {
        if (g["geometry"]) Geometry(g["geometry"], out, depth + 1);
    } else if (t == "GeometryCollection") {
        if (g["geometries"] && g["geometries"].IsSequence()) {
            for (const YAML::Node& f : g["geometries"]) Geometry(f, out, depth + 1);
        }
    } else if (t == "Polygon") {
        PolygonOf(g["coordinates"], out);
    } else if (t == "MultiPolygon") {
        if (g["coordinates"] && g["coordinates"].IsSequence()) {
            for (const YAML::Node& p : g["coordinates"]) PolygonOf(p, out);
        }
    }
}

ParsedPolygons ParseGeoJson(const std::string& text) {
    ParsedPolygons out;
    YAML::Node root;
    try {
        // JSON is YAML's flow syntax; yaml-cpp reads GeoJSON as it is.
        root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
        throw MapError{std::string("not valid JSON: ") + e.what()};
    }
    if (!root.IsMap()) throw MapError{"not a GeoJSON object"};
    try {
        Geometry(root, out, 0);
        // RFC 7946 positions are longitude/latitude; our own plan files say "units": "m", and
        // a legacy "crs" member names a projected system.
        const YAML::Node units = root["units"];
        out.lonlat = !(units && units.IsScalar() && units.Scalar() == "m") && !root["crs"];
    } catch (const YAML::Exception& e) {
        throw MapError{std::string("malformed GeoJSON: ") + e.what()};
    }
    return out;
}

// WKT: POLYGON ((x y, x y, ...), (...)) or MULTIPOLYGON (((...)), ((...))), any case.
class WktReader {
  public:
    explicit WktReader(const std::string& text) : text_(text) {}

    ParsedPolygons Parse() {
        ParsedPolygons out;
        SkipSpace();
        const std::string word = Lower(Word());
        if (word != "polygon" && word != "multipolygon") {
            throw MapError{"WKT: expected POLYGON or MULTIPOLYGON, found '" + word + "'"};
        }
        SkipDimension();
        if (word == "polygon") {
            out.polygons.push_back(Polygon(out.skipped_positions));
        } else {
            Expect('(');
            do {
                out.polygons.push_back(Polygon(out.skipped_positions));
            } while (Accept(','));
            Expect(')');
        }
        return out;
    }

  private:
    pl::PolygonWithHoles Polygon(std::size_t& skipped) {
        pl::PolygonWithHoles polygon;
        Expect('(');
        std::vector<pl::Ring> rings;
        do {
            rings.push_back(RingText(skipped));
        } while (Accept(','));
        Expect(')');
        polygon.outer = rings.front();
        for (std::size_t i = 1; i < rings.size(); ++i) {
            if (rings[i].size() >= 3) polygon.holes.push_back(std::move(rings[i]));
        }
        return polygon;
    }

    pl::Ring RingText(std::size_t& skipped) {
        pl::Ring ring;
        Expect('(');
        do {
            SkipSpace();
            const auto x = Number();
            const auto y = Number();
            while (Number()) {
            }  // Z / M values
            if (x && y) {
                ring.emplace_back(*x, *y);
            } else {
                ++skipped;
                while (pos_ < text_.size() && text_[pos_] != ',' && text_[pos_] != ')') ++pos_;
            }
            if (ring.size() > kMaxPolygonVertices) throw MapError{"WKT: too many vertices"};
        } while (Accept(','));
        Expect(')');
        if (ring.size() >= 2 && (ring.front() - ring.back()).norm() == 0.0) ring.pop_back();
        return ring;
    }

    void SkipSpace() {
        while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_])))
            ++pos_;
    }
    std::string Word() {
        std::string w;
        while (pos_ < text_.size() && std::isalpha(static_cast<unsigned char>(text_[pos_])))
            w += text_[pos_++];
        return w;
    }
    void SkipDimension() {  // "Z", "M", "ZM", "EMPTY" is not a polygon we can plan
        SkipSpace();
        const std::size_t at = pos_;
        const std::string w = Lower(Word());
        if (w == "empty") throw MapError{"WKT: the polygon is EMPTY"};
        if (w != "z" && w != "m" && w != "zm") pos_ = at;
    }
    bool Accept(char c) {
        SkipSpace();
        if (pos_ < text_.size() && text_[pos_] == c) {
            ++pos_;
            return true;
        }
        return false;
    }
    void Expect(char c) {
        if (!Accept(c)) {
            throw MapError{std::string("WKT: expected '") + c + "' at character " +
                           std::to_string(pos_ + 1)};
        }
    }
    std::optional<double> Number() {
        SkipSpace();
        if (pos_ >= text_.size()) return std::nullopt;
        const char* begin = text_.c_str() + pos_;
        char* end = nullptr;
        const double v = std::strtod(begin, &end);
        if (end == begin) return std::nullopt;
        pos_ += static_cast<std::size_t>(end - begin);
        if (!std::isfinite(v)) return std::nullopt;
        return v;
    }

    const std::string& text_;
    std::size_t pos_ = 0;
};

// Equirectangular projection about `origin` (lon, lat degrees) to metres east / north: far
// below a centimetre of error across a field a few kilometres wide.
pl::Point Project(const pl::Point& lonlat, const pl::Point& origin) {
    constexpr double kEarthRadius_m = 6371008.8;
    constexpr double kDeg = std::numbers::pi / 180.0;
    return {kEarthRadius_m * std::cos(origin.y() * kDeg) * (lonlat.x() - origin.x()) * kDeg,
            kEarthRadius_m * (lonlat.y() - origin.y()) * kDeg};
}

struct PolygonFile {
    pl::PolygonWithHoles polygon;  // metres
    bool projected = false;
    std::optional<pl::Point> lonlat_origin;
    std::size_t skipped_positions = 0;
};

bool LooksLikeWkt(const std::string& text) {
    const std::string head = Lower(TrimmedStart(text));
    return head.rfind("polygon", 0) == 0 || head.rfind("multipolygon", 0) == 0;
}

PolygonFile ReadPolygonFile(const fs::path& path, Coords coords,
                            const std::optional<pl::Point>& lonlat_origin) {
    std::string error;
    const auto text = ReadText(path, &error);
    if (!text) throw MapError{error};
    ParsedPolygons parsed;
    try {
        if (LooksLikeWkt(*text)) {
            parsed = WktReader(*text).Parse();
            parsed.lonlat = false;
        } else if (TrimmedStart(*text).rfind('{', 0) == 0) {
            parsed = ParseGeoJson(*text);
        } else {
            throw MapError{"neither GeoJSON nor WKT"};
        }
    } catch (const MapError& e) {
        throw MapError{path.string() + ": " + e.message};
    }
    if (coords == Coords::kLonLat) parsed.lonlat = true;
    if (coords == Coords::kMetres) parsed.lonlat = false;
    if (parsed.polygons.empty()) throw MapError{path.string() + ": no polygon with 3 vertices"};
    // The largest polygon is the map (a MultiPolygon's or a collection's other parts are
    // separate fields).
    PolygonFile file;
    file.skipped_positions = parsed.skipped_positions;
    std::size_t vertices = 0;
    const auto largest = std::max_element(
        parsed.polygons.begin(), parsed.polygons.end(), [](const auto& a, const auto& b) {
            return std::abs(pl::SignedArea(a.outer)) < std::abs(pl::SignedArea(b.outer));
        });
    pl::PolygonWithHoles polygon = *largest;
    vertices += polygon.outer.size();
    for (const auto& h : polygon.holes) vertices += h.size();
    if (vertices > kMaxPolygonVertices) {
        throw MapError{path.string() + ": more than " + std::to_string(kMaxPolygonVertices) +
                       " vertices"};
    }
    if (parsed.lonlat) {
        auto check = [&](const pl::Ring& ring) {
            for (const pl::Point& p : ring) {
                if (std::abs(p.x()) > 180.0 || std::abs(p.y()) > 90.0) {
                    throw MapError{path.string() +
                                   ": coordinates are not longitude/latitude (GeoJSON's default); "
                                   "give --coords m for a polygon in metres"};
                }
            }
        };
        check(polygon.outer);
        for (const auto& h : polygon.holes) check(h);
        file.lonlat_origin = lonlat_origin ? *lonlat_origin : polygon.outer.front();
        auto project = [&](pl::Ring& ring) {
            for (pl::Point& p : ring) p = Project(p, *file.lonlat_origin);
        };
        project(polygon.outer);
        for (auto& h : polygon.holes) project(h);
        file.projected = true;
    }
    polygon.outer = pl::CleanRing(polygon.outer, 1e-6);
    for (auto& h : polygon.holes) h = pl::CleanRing(h, 1e-6);
    file.polygon = pl::Oriented(std::move(polygon));
    return file;
}

// ---- grid maps ----

struct GridFile {
    pl::OccupancyGrid grid;
    std::string image;
};

cv::Mat ReadImage(const fs::path& path) {
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    if (ec || !fs::is_regular_file(path, ec)) {
        throw MapError{"cannot read " + path.string() + " (no such file, or not a regular file)"};
    }
    if (size > kMaxImageBytes) throw MapError{path.string() + " is too large for a map image"};
    cv::Mat image;
    try {
        image = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception& e) {
        throw MapError{path.string() + ": not a readable image (" + e.what() + ")"};
    }
    if (image.empty()) throw MapError{path.string() + ": not a readable image"};
    if (static_cast<double>(image.rows) * image.cols > kMaxCells) {
        throw MapError{path.string() + ": more than " + std::to_string(kMaxCells / 1e6) +
                       " million cells"};
    }
    return image;
}

GridFile ReadMapServerYaml(const fs::path& path) {
    std::string error;
    const auto text = ReadText(path, &error);
    if (!text) throw MapError{error};
    GridFile file;
    try {
        const YAML::Node root = YAML::Load(*text);
        if (!root.IsMap() || !root["image"] || !root["resolution"]) {
            throw MapError{path.string() + ": a map_server YAML needs 'image' and 'resolution'"};
        }
        const double resolution = root["resolution"].as<double>();
        if (!(resolution > 0.0 && resolution <= 100.0)) {
            throw MapError{path.string() + ": resolution must be in (0, 100] m"};
        }
        pl::Point origin(0.0, 0.0);
        if (const YAML::Node o = root["origin"]; o && o.IsSequence() && o.size() >= 2) {
            origin = {o[0].as<double>(), o[1].as<double>()};
            // A rotated map origin (yaw) is rare and would need the whole grid rotated; the
            // plan is then in the map image's axes, which we say.
            if (o.size() >= 3 && std::abs(o[2].as<double>()) > 1e-9) {
                std::fprintf(stderr,
                             "forager plan: %s: origin yaw %.4f rad ignored; the plan is in the "
                             "image's axes\n",
                             path.string().c_str(), o[2].as<double>());
            }
        }
        const bool negate = root["negate"] && root["negate"].as<int>() != 0;
        const double free_thresh = root["free_thresh"] ? root["free_thresh"].as<double>() : 0.196;
        fs::path image = root["image"].as<std::string>();
        if (image.is_relative()) image = path.parent_path() / image;
        file.image = image.string();
        file.grid = pl::GridFromMapServerImage(ReadImage(image), resolution, origin, negate,
                                               std::clamp(free_thresh, 0.0, 1.0));
    } catch (const YAML::Exception& e) {
        throw MapError{path.string() + ": malformed map_server YAML: " + e.what()};
    }
    return file;
}

std::optional<pl::Point> ParsePair(const std::string& text) {
    const auto comma = text.find(',');
    if (comma == std::string::npos) return std::nullopt;
    char* end = nullptr;
    const std::string a = text.substr(0, comma);
    const std::string b = text.substr(comma + 1);
    const double x = std::strtod(a.c_str(), &end);
    if (a.empty() || *end != '\0') return std::nullopt;
    const double y = std::strtod(b.c_str(), &end);
    if (b.empty() || *end != '\0') return std::nullopt;
    if (!std::isfinite(x) || !std::isfinite(y)) return std::nullopt;
    return pl::Point(x, y);
}

bool WriteText(const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    return static_cast<bool>(out);
}

enum class MapKind { kYaml, kImage, kPolygon };

MapKind KindOf(const fs::path& path) {
    const std::string ext = Lower(path.extension().string());
    if (ext == ".yaml" || ext == ".yml") return MapKind::kYaml;
    if (ext == ".geojson" || ext == ".json" || ext == ".wkt") return MapKind::kPolygon;
    if (ext == ".pgm" || ext == ".png" || ext == ".bmp" || ext == ".tif" || ext == ".tiff" ||
        ext == ".jpg" || ext == ".jpeg" || ext == ".ppm") {
        return MapKind::kImage;
    }
    // Unknown extension: look at the first bytes.
    std::ifstream in(path, std::ios::binary);
    std::string head(64, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
    const std::string start = TrimmedStart(head);
    if (start.rfind('{', 0) == 0 || LooksLikeWkt(head)) return MapKind::kPolygon;
    if (Lower(head).find("image:") != std::string::npos) return MapKind::kYaml;
    return MapKind::kImage;
}

}  // namespace

std::string PlanHelp() {
    return "Plans a coverage path over MAP (greedy-cut convex sectors, sector order by a\n"
           "Hamiltonian path, zig-zag sweeps per sector) and writes into DIR:\n"
           "  plan.geojson       free space, sectors, cuts and the path (metres, map frame)\n"
           "  plan.png           the decomposition and path (Figure 21 colours)\n"
           "  plan-metrics.json  path length, lower bound (area / pitch), Arkin single-direction\n"
           "                     zig-zag, improvement %, sectors, NCVs, coverage % of both\n"
           "                     paths, planning seconds\n"
           "MAP: a ROS map_server YAML (+ its PGM), a grey-level image (PGM/PNG, map_server\n"
           "grey levels: free when (255 - v) / 255 < free_thresh) with --resolution-m, or a\n"
           "polygon with holes (GeoJSON Polygon/MultiPolygon/Feature[Collection], or WKT).\n"
           "A polygon is planned as given (its inside is where the robot's centre may drive)\n"
           "unless --boundary or --robot-radius-m is given; then it is rasterised at\n"
           "--resolution-m and treated like a grid map.\n"
           "options:\n"
           "  --pitch-m P           sweep pitch = camera footprint diameter, m (default 6)\n"
           "  -o, --out DIR         output folder (created if missing; required)\n"
           "  --boundary FILE       governing boundary polygon (GeoJSON or WKT), intersected\n"
           "                        with the map\n"
           "  --resolution-m R      cell size of an image map, or of a rasterised polygon\n"
           "                        (default 0.1 for polygons; required for images)\n"
           "  --origin X,Y          map frame position of an image's lower-left corner, m\n"
           "                        (default 0,0)\n"
           "  --negate              image grey levels are inverted (map_server 'negate')\n"
           "  --robot-radius-m R    obstacles grow by this (default 0.5)\n"
           "  --simplify-m E        Ramer-Douglas-Peucker tolerance, m (default 0.25)\n"
           "  --start X,Y           the robot's start, m (default: a vertex of the largest free\n"
           "                        region)\n"
           "  --coords MODE         polygon coordinates: auto (GeoJSON lon/lat unless it says\n"
           "                        \"units\": \"m\"; WKT metres), lonlat or m (default auto)\n";
}

int PlanCommand(const std::vector<std::string>& argv) {
    fs::path map_path, out_dir;
    std::optional<fs::path> boundary_path;
    std::optional<double> resolution, robot_radius;
    std::optional<pl::Point> origin, start;
    pl::CoveragePlannerConfig config;
    Coords coords = Coords::kAuto;
    bool negate = false;
    try {
        std::vector<std::string> words;
        for (const auto& a : argv) words.push_back(a == "-o" ? "--out" : a);
        const Args args(words, {"negate"},
                        {"pitch-m", "out", "boundary", "resolution-m", "origin", "robot-radius-m",
                         "simplify-m", "start", "coords"});
        if (args.positional().empty()) return Usage("missing the map file");
        if (args.positional().size() > 1) {
            return Usage("unexpected argument '" + args.positional()[1] + "'");
        }
        map_path = args.positional().front();
        const auto out = args.Value("out");
        if (!out || out->empty()) return Usage("missing -o DIR");
        out_dir = *out;
        config.pitch_m = args.Number("pitch-m", 0.05, 1000.0).value_or(6.0);
        if (const auto b = args.Value("boundary")) boundary_path = *b;
        resolution = args.Number("resolution-m", 0.001, 100.0);
        robot_radius = args.Number("robot-radius-m", 0.0, 100.0);
        config.map.robot_radius_m = robot_radius.value_or(config.map.robot_radius_m);
        config.map.simplify_tolerance_m =
            args.Number("simplify-m", 0.0, 100.0).value_or(config.map.simplify_tolerance_m);
        negate = args.Flag("negate");
        if (const auto o = args.Value("origin")) {
            origin = ParsePair(*o);
            if (!origin) return Usage("option '--origin': '" + *o + "' is not X,Y");
        }
        if (const auto s = args.Value("start")) {
            start = ParsePair(*s);
            if (!start) return Usage("option '--start': '" + *s + "' is not X,Y");
        }
        if (const auto c = args.Value("coords")) {
            if (*c == "lonlat") {
                coords = Coords::kLonLat;
            } else if (*c == "m") {
                coords = Coords::kMetres;
            } else if (*c != "auto") {
                return Usage("option '--coords': '" + *c + "' is not auto, lonlat or m");
            }
        }
    } catch (const UsageError& e) {
        return Usage(e.what());
    }

    const MapKind kind = KindOf(map_path);
    if (kind == MapKind::kImage && !resolution) {
        return Usage("an image map needs --resolution-m (metres per pixel)");
    }

    // Read the map (and the boundary).
    std::optional<pl::OccupancyGrid> grid;
    std::optional<pl::PolygonWithHoles> polygon;
    std::optional<pl::Ring> boundary;
    std::string map_kind;
    try {
        std::optional<pl::Point> lonlat_origin;
        if (kind == MapKind::kYaml) {
            grid = ReadMapServerYaml(map_path).grid;
            map_kind = "map_server";
        } else if (kind == MapKind::kImage) {
            grid = pl::GridFromMapServerImage(ReadImage(map_path), *resolution,
                                              origin.value_or(pl::Point(0.0, 0.0)), negate);
            map_kind = "image";
        } else {
            PolygonFile file = ReadPolygonFile(map_path, coords, std::nullopt);
            if (file.skipped_positions > 0) {
                std::fprintf(stderr, "forager plan: %s: %zu malformed positions skipped\n",
                             map_path.string().c_str(), file.skipped_positions);
            }
            if (!pl::IsValid(file.polygon, 1e-9)) {
                throw MapError{map_path.string() +
                               ": the polygon is not valid (a ring crosses itself, or a hole "
                               "is not strictly inside the boundary or touches another)"};
            }
            lonlat_origin = file.lonlat_origin;
            polygon = std::move(file.polygon);
            map_kind = file.projected ? "polygon (lon/lat projected to metres)" : "polygon";
        }
        if (boundary_path) {
            // A lon/lat boundary is projected about the map's own origin, so both share a frame.
            PolygonFile b = ReadPolygonFile(*boundary_path, coords, lonlat_origin);
            boundary = b.polygon.outer;
        }
    } catch (const MapError& e) {
        return Fail(e.message);
    }
    if (polygon && (boundary || robot_radius)) {
        // Rasterised like a drawn map, then the grid pipeline (robot radius, boundary, RDP).
        const double res = resolution.value_or(0.1);
        const pl::Box box = pl::BoundingBox(polygon->outer);
        const pl::Point size = box.max - box.min;
        if ((size.x() / res + 8.0) * (size.y() / res + 8.0) > kMaxCells) {
            return Fail("the polygon rasterised at " + std::to_string(res) +
                        " m would exceed the cell limit; give a larger --resolution-m");
        }
        grid = pl::RasterisePolygon(*polygon, res, 2.0 * res);
        polygon.reset();
    }

    // Plan.
    if (!start) {
        if (polygon) {
            start = polygon->outer.front();
        } else {
            const auto regions = pl::FreeSpacePolygons(*grid, config.map, boundary);
            if (regions.empty()) {
                return Fail(map_path.string() + ": no free space (after growing obstacles by " +
                            std::to_string(config.map.robot_radius_m) + " m)");
            }
            start = regions.front().outer.front();
        }
    }
    const pl::CoveragePlanner planner(config);
    const auto t0 = std::chrono::steady_clock::now();
    const pl::CoveragePlan plan =
        polygon ? planner.Plan(*polygon, *start) : planner.Plan(*grid, boundary, *start);
    const double plan_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!plan.ok) return Fail(map_path.string() + ": no free space to cover");
    const pl::PlanMetrics metrics = pl::EvaluatePlan(
        plan, config, grid ? &*grid : nullptr, grid ? boundary : std::nullopt, *start);

    // Write.
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (!fs::is_directory(out_dir, ec)) return Fail("cannot create " + out_dir.string());
    const fs::path geojson = out_dir / "plan.geojson";
    const fs::path png = out_dir / "plan.png";
    const fs::path json = out_dir / "plan-metrics.json";
    if (!WriteText(geojson, pl::PlanToGeoJson(plan))) {
        return Fail("cannot write " + geojson.string());
    }
    bool png_ok = false;
    try {
        png_ok = cv::imwrite(png.string(), pl::DrawPlan(plan, 10.0, 2500));
    } catch (const cv::Exception&) {
        png_ok = false;
    }
    if (!png_ok) return Fail("cannot write " + png.string());
    const std::string metrics_json =
        pl::MetricsToJson(metrics, {{"map", map_path.string()}, {"map_kind", map_kind}},
                          {{"plan_s", plan_s},
                           {"start_x_m", start->x()},
                           {"start_y_m", start->y()},
                           {"waypoints", static_cast<double>(plan.waypoints.size())}});
    if (!WriteText(json, metrics_json)) return Fail("cannot write " + json.string());

    std::printf("map: %s (%s)\n", map_path.string().c_str(), map_kind.c_str());
    std::printf("free area: %.0f m2 (unreachable %.0f m2)\n", metrics.free_area_m2,
                metrics.unreachable_area_m2);
    std::printf("pitch: %.3f m\nsectors: %.0f (NCVs %.0f)\n", config.pitch_m, metrics.sectors,
                metrics.ncv);
    std::printf("path: %.1f m (lower bound %.1f m, Arkin %.1f m, %.1f %% shorter)\n",
                metrics.path_m, metrics.lower_bound_m, metrics.arkin_m,
                metrics.improvement_vs_arkin_pct);
    std::printf("coverage: %.2f %% (Arkin %.2f %%)\nplanning: %.3f s\n", metrics.coverage_pct,
                metrics.arkin_coverage_pct, plan_s);
    std::printf("wrote %s\nwrote %s\nwrote %s\n", geojson.string().c_str(), png.string().c_str(),
                json.string().c_str());
    return kExitOk;
}

}  // namespace forager::mission

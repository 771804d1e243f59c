#include "hal/sim/world/world.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "hal/sim/world/random.hpp"

namespace forager::hal::sim {

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
}  // namespace

const char* ToString(GroundType g) {
    switch (g) {
        case GroundType::kGreenGrass:
            return "green_grass";
        case GroundType::kSand:
            return "sand";
        case GroundType::kBrownGrass:
            return "brown_grass";
    }
    return "?";
}

const char* ToString(ObjectKind k) {
    switch (k) {
        case ObjectKind::kTree:
            return "tree";
        case ObjectKind::kShrub:
            return "shrub";
        case ObjectKind::kHedge:
            return "hedge";
        case ObjectKind::kBuilding:
            return "building";
        case ObjectKind::kRock:
            return "rock";
        case ObjectKind::kFence:
            return "fence";
        case ObjectKind::kSample:
            return "sample";
        case ObjectKind::kConfuser:
            return "confuser";
    }
    return "?";
}

const char* ToString(ConfuserClass c) {
    switch (c) {
        case ConfuserClass::kFlower:
            return "flower";
        case ConfuserClass::kGlare:
            return "glare";
        case ConfuserClass::kDryGrass:
            return "dry_grass";
        case ConfuserClass::kSand:
            return "sand";
    }
    return "?";
}

const SurfaceProperties& PropertiesOf(Surface s) {
    // Reflectivities are typical near-infrared values (vegetation and soil
    // brighter at 905 nm than in the visible), colours typical sunlit sRGB.
    static const std::array<SurfaceProperties, static_cast<std::size_t>(Surface::kCount)> table{{
        {0.32, {70, 125, 45}},    // green grass
        {0.50, {205, 185, 140}},  // sand
        {0.42, {150, 125, 70}},   // brown grass
        {0.22, {90, 65, 45}},     // bark
        {0.35, {45, 95, 40}},     // foliage
        {0.33, {60, 100, 45}},    // shrub
        {0.33, {40, 85, 35}},     // hedge
        {0.55, {170, 165, 155}},  // concrete
        {0.45, {130, 125, 115}},  // rock
        {0.60, {150, 150, 155}},  // fence metal
        {0.85, {240, 240, 235}},  // hook: white
        {0.60, {245, 110, 175}},  // ball: pink
        {0.70, {255, 105, 20}},   // tube: fluorescent orange
        {0.55, {225, 195, 45}},   // stone: yellow
        {0.40, {140, 95, 50}},    // wood: brown
    }};
    return table[static_cast<std::size_t>(s)];
}

Surface SurfaceOf(GroundType g) {
    switch (g) {
        case GroundType::kGreenGrass:
            return Surface::kGreenGrass;
        case GroundType::kSand:
            return Surface::kSand;
        case GroundType::kBrownGrass:
            return Surface::kBrownGrass;
    }
    return Surface::kGreenGrass;
}

Eigen::Vector3d SampleSize(SampleClass c) {
    switch (c) {
        case SampleClass::kHook:
            return {0.05, 0.05, 0.15};  // standing cylinder with a hook
        case SampleClass::kBall:
            return {0.067, 0.067, 0.067};  // tennis ball
        case SampleClass::kTube:
            return {0.20, 0.032, 0.032};  // PVC pipe lying down
        case SampleClass::kStone:
            return {0.08, 0.06, 0.05};
        case SampleClass::kWood:
            return {0.08, 0.08, 0.08};  // wooden cube
    }
    return {0.05, 0.05, 0.05};
}

Rgb SampleColour(SampleClass c) {
    switch (c) {
        case SampleClass::kHook:
            return PropertiesOf(Surface::kSampleHook).colour;
        case SampleClass::kBall:
            return PropertiesOf(Surface::kSampleBall).colour;
        case SampleClass::kTube:
            return PropertiesOf(Surface::kSampleTube).colour;
        case SampleClass::kStone:
            return PropertiesOf(Surface::kSampleStone).colour;
        case SampleClass::kWood:
            return PropertiesOf(Surface::kSampleWood).colour;
    }
    return {};
}

double Footprint::Distance(const Eigen::Vector2d& p) const {
    if (circle) return (p - center).norm() - radius_m;
    const double c = std::cos(yaw_rad);
    const double s = std::sin(yaw_rad);
    const Eigen::Vector2d d = p - center;
    const Eigen::Vector2d local(std::abs(c * d.x() + s * d.y()), std::abs(-s * d.x() + c * d.y()));
    const Eigen::Vector2d q = local - half_extents;
    return q.cwiseMax(0.0).norm() + std::min(std::max(q.x(), q.y()), 0.0);
}

double Footprint::BoundingRadius() const { return circle ? radius_m : half_extents.norm(); }

// ---------------------------------------------------------------- terrain

namespace {
// Grid coordinate clamped to [0, n]; NaN maps to 0.
double GridCoordinate(double v, double origin, double cell, int n) {
    const double u = (v - origin) / cell;
    if (!(u > 0.0)) return 0.0;
    return u < n ? u : static_cast<double>(n);
}
}  // namespace

Terrain::Terrain(double x0, double y0, double cell_size_m, int nx, int ny)
    : x0_(x0),
      y0_(y0),
      cell_(cell_size_m),
      nx_(nx),
      ny_(ny),
      heights_(static_cast<std::size_t>(nx + 1) * (ny + 1), 0.0f) {}

double Terrain::HeightAt(double x, double y) const {
    if (nx_ == 0 || ny_ == 0) return 0.0;
    const double u = GridCoordinate(x, x0_, cell_, nx_);
    const double v = GridCoordinate(y, y0_, cell_, ny_);
    const int i = std::min(static_cast<int>(u), nx_ - 1);
    const int j = std::min(static_cast<int>(v), ny_ - 1);
    const double fu = u - i;
    const double fv = v - j;
    const double h00 = Node(i, j), h10 = Node(i + 1, j);
    const double h01 = Node(i, j + 1), h11 = Node(i + 1, j + 1);
    return (h00 * (1.0 - fu) + h10 * fu) * (1.0 - fv) + (h01 * (1.0 - fu) + h11 * fu) * fv;
}

Eigen::Vector3d Terrain::NormalAt(double x, double y) const {
    if (nx_ == 0 || ny_ == 0) return Eigen::Vector3d::UnitZ();
    const double u = GridCoordinate(x, x0_, cell_, nx_);
    const double v = GridCoordinate(y, y0_, cell_, ny_);
    const int i = std::min(static_cast<int>(u), nx_ - 1);
    const int j = std::min(static_cast<int>(v), ny_ - 1);
    const double fu = u - i;
    const double fv = v - j;
    const double h00 = Node(i, j), h10 = Node(i + 1, j);
    const double h01 = Node(i, j + 1), h11 = Node(i + 1, j + 1);
    const double dhdx = ((h10 - h00) * (1.0 - fv) + (h11 - h01) * fv) / cell_;
    const double dhdy = ((h01 - h00) * (1.0 - fu) + (h11 - h10) * fu) / cell_;
    return Eigen::Vector3d(-dhdx, -dhdy, 1.0).normalized();
}

double Terrain::SlopeAt(double x, double y, double radius_m) const {
    double worst = std::acos(std::clamp(NormalAt(x, y).z(), -1.0, 1.0));
    for (int k = 0; k < 8; ++k) {
        const double a = k * kPi / 4.0;
        const Eigen::Vector3d n = NormalAt(x + radius_m * std::cos(a), y + radius_m * std::sin(a));
        worst = std::max(worst, std::acos(std::clamp(n.z(), -1.0, 1.0)));
    }
    return worst;
}

double Terrain::MinHeight() const {
    return heights_.empty() ? 0.0 : *std::min_element(heights_.begin(), heights_.end());
}

double Terrain::MaxHeight() const {
    return heights_.empty() ? 0.0 : *std::max_element(heights_.begin(), heights_.end());
}

// ---------------------------------------------------------------- world

namespace {
// Index of coordinate v in cells of `size` from `origin`, clamped to [0, n - 1]
// before the conversion (NaN and far-away values are safe).
int CellIndex(double v, double origin, double size, int n) {
    const double f = std::floor((v - origin) / size);
    if (!(f >= 0.0)) return 0;
    return f >= n - 1 ? n - 1 : static_cast<int>(f);
}
}  // namespace

void World::Reset(const WorldConfig& config, const Polygon& boundary, Terrain terrain) {
    config_ = config;
    boundary_ = boundary;
    terrain_ = std::move(terrain);
    ground_.assign(static_cast<std::size_t>(terrain_.nx()) * terrain_.ny(),
                   static_cast<std::uint8_t>(GroundType::kGreenGrass));
    objects_.clear();
    primitives_.clear();
    samples_.clear();
    SetSun(config.sun.azimuth_deg, config.sun.elevation_deg);
    Finalize();
}

void World::SetGroundType(int i, int j, GroundType g) {
    if (i < 0 || j < 0 || i >= terrain_.nx() || j >= terrain_.ny()) return;
    ground_[static_cast<std::size_t>(j) * terrain_.nx() + i] = static_cast<std::uint8_t>(g);
}

GroundType World::GroundTypeAt(double x, double y) const {
    if (ground_.empty()) return GroundType::kGreenGrass;
    const double cell = terrain_.cell_size();
    return GroundTypeOfCell(CellIndex(x, terrain_.x0(), cell, terrain_.nx()),
                            CellIndex(y, terrain_.y0(), cell, terrain_.ny()));
}

void World::SetSun(double azimuth_deg, double elevation_deg) {
    const double az = azimuth_deg * kDeg;
    const double el = elevation_deg * kDeg;
    sun_direction_ =
        Eigen::Vector3d(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el));
}

std::uint32_t World::NewObject(WorldObject object) {
    object.first_primitive = static_cast<std::uint32_t>(primitives_.size());
    object.primitive_count = 0;
    objects_.push_back(object);
    return static_cast<std::uint32_t>(objects_.size() - 1);
}

void World::AddPrimitive(std::uint32_t object, Shape shape, Surface surface,
                         const Eigen::Vector3d& center, const Eigen::Vector3d& half_size,
                         double yaw_rad) {
    Primitive p;
    p.shape = shape;
    p.surface = surface;
    p.object = object;
    p.center = center;
    p.half_size = half_size;
    p.yaw_rad = yaw_rad;
    p.cos_yaw = std::cos(yaw_rad);
    p.sin_yaw = std::sin(yaw_rad);
    primitives_.push_back(p);
    ++objects_[object].primitive_count;
}

namespace {
// Lowest and highest ground under a yawed rectangle (corners, edge midpoints and centre).
void GroundRange(const Terrain& t, double x, double y, double yaw, double hl, double hw, double* lo,
                 double* hi) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    *lo = std::numeric_limits<double>::infinity();
    *hi = -*lo;
    for (int a = -1; a <= 1; ++a) {
        for (int b = -1; b <= 1; ++b) {
            const double px = x + c * a * hl - s * b * hw;
            const double py = y + s * a * hl + c * b * hw;
            const double h = t.HeightAt(px, py);
            *lo = std::min(*lo, h);
            *hi = std::max(*hi, h);
        }
    }
}

// An object standing on the ground at (x, y) with a round footprint.
WorldObject RoundObject(ObjectKind kind, Surface surface, double x, double y, double ground_m,
                        const Eigen::Vector3d& size_m, double footprint_radius_m) {
    WorldObject o;
    o.kind = kind;
    o.position = {x, y, ground_m};
    o.size_m = size_m;
    o.colour = PropertiesOf(surface).colour;
    o.footprint.circle = true;
    o.footprint.center = {x, y};
    o.footprint.radius_m = footprint_radius_m;
    return o;
}

// An object centred on (x, y), yawed, with a rectangular footprint of the given half extents.
WorldObject BoxObject(ObjectKind kind, Surface surface, const Eigen::Vector3d& center,
                      double yaw_rad, const Eigen::Vector3d& size_m, double half_width_m) {
    WorldObject o;
    o.kind = kind;
    o.position = center;
    o.yaw_rad = yaw_rad;
    o.size_m = size_m;
    o.colour = PropertiesOf(surface).colour;
    o.footprint.circle = false;
    o.footprint.center = center.head<2>();
    o.footprint.half_extents = {0.5 * size_m.x(), half_width_m};
    o.footprint.yaw_rad = yaw_rad;
    return o;
}
}  // namespace

std::uint32_t World::AddTree(double x, double y, double trunk_radius_m, double canopy_radius_m,
                             double canopy_bottom_m, double canopy_depth_m) {
    const double g = terrain_.HeightAt(x, y);
    WorldObject o = RoundObject(
        ObjectKind::kTree, Surface::kFoliage, x, y, g,
        {2.0 * canopy_radius_m, 2.0 * canopy_radius_m, canopy_bottom_m + canopy_depth_m},
        trunk_radius_m);
    o.blocks_rover = true;
    o.clearance_height_m = canopy_bottom_m;
    const std::uint32_t id = NewObject(o);
    const double canopy_center = g + canopy_bottom_m + 0.5 * canopy_depth_m;
    const double trunk_bottom = g - 0.3;
    AddPrimitive(id, Shape::kCylinder, Surface::kBark, {x, y, 0.5 * (trunk_bottom + canopy_center)},
                 {trunk_radius_m, trunk_radius_m, 0.5 * (canopy_center - trunk_bottom)}, 0.0);
    AddPrimitive(id, Shape::kEllipsoid, Surface::kFoliage, {x, y, canopy_center},
                 {canopy_radius_m, canopy_radius_m, 0.5 * canopy_depth_m}, 0.0);
    return id;
}

std::uint32_t World::AddShrub(double x, double y, double radius_m, double height_m) {
    const double g = terrain_.HeightAt(x, y);
    const std::uint32_t id = NewObject(RoundObject(ObjectKind::kShrub, Surface::kShrub, x, y, g,
                                                   {2.0 * radius_m, 2.0 * radius_m, height_m},
                                                   radius_m));
    // Slightly buried: top at height_m, bottom 10 % below the ground.
    const double semi_z = 0.55 * height_m;
    AddPrimitive(id, Shape::kEllipsoid, Surface::kShrub, {x, y, g + height_m - semi_z},
                 {radius_m, radius_m, semi_z}, 0.0);
    return id;
}

std::uint32_t World::AddHedge(double x, double y, double yaw_rad, double length_m, double width_m,
                              double height_m) {
    double lo = 0.0, hi = 0.0;
    GroundRange(terrain_, x, y, yaw_rad, 0.5 * length_m, 0.5 * width_m, &lo, &hi);
    const double g = terrain_.HeightAt(x, y);
    const std::uint32_t id = NewObject(BoxObject(ObjectKind::kHedge, Surface::kHedge, {x, y, g},
                                                 yaw_rad, {length_m, width_m, height_m},
                                                 0.5 * width_m));
    const double bottom = lo - 0.1;
    const double top = g + height_m;
    AddPrimitive(id, Shape::kBox, Surface::kHedge, {x, y, 0.5 * (bottom + top)},
                 {0.5 * length_m, 0.5 * width_m, 0.5 * (top - bottom)}, yaw_rad);
    return id;
}

std::uint32_t World::AddBuilding(double x, double y, double yaw_rad, double length_m,
                                 double width_m, double height_m) {
    double lo = 0.0, hi = 0.0;
    GroundRange(terrain_, x, y, yaw_rad, 0.5 * length_m, 0.5 * width_m, &lo, &hi);
    const std::uint32_t id = NewObject(
        BoxObject(ObjectKind::kBuilding, Surface::kConcrete, {x, y, terrain_.HeightAt(x, y)},
                  yaw_rad, {length_m, width_m, height_m}, 0.5 * width_m));
    const double bottom = lo - 0.2;
    const double top = hi + height_m;
    AddPrimitive(id, Shape::kBox, Surface::kConcrete, {x, y, 0.5 * (bottom + top)},
                 {0.5 * length_m, 0.5 * width_m, 0.5 * (top - bottom)}, yaw_rad);
    return id;
}

std::uint32_t World::AddRock(double x, double y, double radius_m, double height_m) {
    const double g = terrain_.HeightAt(x, y);
    const std::uint32_t id = NewObject(RoundObject(ObjectKind::kRock, Surface::kRock, x, y, g,
                                                   {2.0 * radius_m, 1.6 * radius_m, height_m},
                                                   radius_m));
    // Half buried: the visible part is the upper half of the ellipsoid.
    AddPrimitive(id, Shape::kEllipsoid, Surface::kRock, {x, y, g},
                 {radius_m, 0.8 * radius_m, height_m}, 0.0);
    return id;
}

std::uint32_t World::AddFence(double x, double y, double yaw_rad, double length_m, double height_m,
                              double post_spacing_m) {
    constexpr double kPostRadius = 0.04;
    constexpr double kRailHalf = 0.02;
    const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
    const double mid_x = x + 0.5 * length_m * c, mid_y = y + 0.5 * length_m * s;
    const std::uint32_t id = NewObject(BoxObject(
        ObjectKind::kFence, Surface::kFenceMetal, {mid_x, mid_y, terrain_.HeightAt(mid_x, mid_y)},
        yaw_rad, {length_m, 2.0 * kPostRadius, height_m}, kPostRadius));
    const int posts = std::max(2, static_cast<int>(std::ceil(length_m / post_spacing_m)) + 1);
    const double step = length_m / (posts - 1);
    for (int k = 0; k < posts; ++k) {
        const double px = x + c * step * k;
        const double py = y + s * step * k;
        const double g = terrain_.HeightAt(px, py);
        AddPrimitive(id, Shape::kCylinder, Surface::kFenceMetal,
                     {px, py, g + 0.5 * (height_m - 0.2)},
                     {kPostRadius, kPostRadius, 0.5 * (height_m + 0.2)}, 0.0);
        if (k + 1 == posts) break;
        const double mx = px + 0.5 * step * c;
        const double my = py + 0.5 * step * s;
        const double gm = terrain_.HeightAt(mx, my);
        for (double rail : {0.4 * height_m, 0.95 * height_m}) {
            AddPrimitive(id, Shape::kBox, Surface::kFenceMetal, {mx, my, gm + rail},
                         {0.5 * step, kRailHalf, kRailHalf}, yaw_rad);
        }
    }
    return id;
}

std::uint32_t World::AddSample(SampleClass cls, double x, double y, double yaw_rad) {
    const double g = terrain_.HeightAt(x, y);
    const Eigen::Vector3d size = SampleSize(cls);
    WorldObject o;
    o.kind = ObjectKind::kSample;
    o.sample_class = cls;
    o.position = {x, y, g};
    o.yaw_rad = yaw_rad;
    o.size_m = size;
    o.colour = SampleColour(cls);
    o.footprint.circle = true;
    o.footprint.center = {x, y};
    o.footprint.radius_m = 0.5 * std::max(size.x(), size.y());
    o.blocks_rover = false;
    const std::uint32_t id = NewObject(o);
    samples_.push_back(id);
    const Eigen::Vector3d half = 0.5 * size;
    switch (cls) {
        case SampleClass::kHook:
            AddPrimitive(id, Shape::kCylinder, Surface::kSampleHook, {x, y, g + half.z()}, half,
                         0.0);
            break;
        case SampleClass::kBall:
            AddPrimitive(id, Shape::kEllipsoid, Surface::kSampleBall, {x, y, g + half.z()}, half,
                         0.0);
            break;
        case SampleClass::kTube:
            AddPrimitive(id, Shape::kBox, Surface::kSampleTube, {x, y, g + half.z()}, half,
                         yaw_rad);
            break;
        case SampleClass::kStone:
            AddPrimitive(id, Shape::kEllipsoid, Surface::kSampleStone, {x, y, g + 0.6 * half.z()},
                         half, yaw_rad);
            break;
        case SampleClass::kWood:
            AddPrimitive(id, Shape::kBox, Surface::kSampleWood, {x, y, g + half.z()}, half,
                         yaw_rad);
            break;
    }
    return id;
}

std::uint32_t World::AddConfuser(ConfuserClass cls, double x, double y, double radius_m,
                                 Rgb colour) {
    WorldObject o;
    o.kind = ObjectKind::kConfuser;
    o.confuser_class = cls;
    o.position = {x, y, terrain_.HeightAt(x, y)};
    const double height = cls == ConfuserClass::kFlower ? 0.05 + 2.0 * radius_m : 0.0;
    o.size_m = {2.0 * radius_m, 2.0 * radius_m, height};
    o.colour = colour;
    o.footprint.circle = true;
    o.footprint.center = {x, y};
    o.footprint.radius_m = radius_m;
    o.blocks_rover = false;
    return NewObject(o);
}

void World::Finalize() {
    const double x0 = terrain_.x0(), y0 = terrain_.y0();
    bx_ = std::max(1, static_cast<int>(std::ceil((terrain_.x1() - x0) / bucket_m_)));
    by_ = std::max(1, static_cast<int>(std::ceil((terrain_.y1() - y0) / bucket_m_)));
    const std::size_t buckets = static_cast<std::size_t>(bx_) * by_;
    std::vector<std::vector<std::uint32_t>> lists(buckets);
    for (std::uint32_t k = 0; k < objects_.size(); ++k) {
        const WorldObject& o = objects_[k];
        if (!o.blocks_rover) continue;
        const double r = o.footprint.BoundingRadius();
        const Eigen::Vector2d& c = o.footprint.center;
        const int i0 = CellIndex(c.x() - r, x0, bucket_m_, bx_);
        const int i1 = CellIndex(c.x() + r, x0, bucket_m_, bx_);
        const int j0 = CellIndex(c.y() - r, y0, bucket_m_, by_);
        const int j1 = CellIndex(c.y() + r, y0, bucket_m_, by_);
        for (int j = j0; j <= j1; ++j) {
            for (int i = i0; i <= i1; ++i)
                lists[static_cast<std::size_t>(j) * bx_ + i].push_back(k);
        }
    }
    bucket_first_.assign(buckets + 1, 0);
    bucket_items_.clear();
    for (std::size_t b = 0; b < buckets; ++b) {
        bucket_first_[b] = static_cast<std::uint32_t>(bucket_items_.size());
        bucket_items_.insert(bucket_items_.end(), lists[b].begin(), lists[b].end());
    }
    bucket_first_[buckets] = static_cast<std::uint32_t>(bucket_items_.size());
}

double World::ObstacleClearance(double x, double y, double search_radius_m) const {
    double best = search_radius_m;
    if (bucket_first_.empty()) return best;
    const double x0 = terrain_.x0(), y0 = terrain_.y0();
    if (!std::isfinite(x) || !std::isfinite(y)) return -search_radius_m;
    const int i0 = CellIndex(x - search_radius_m, x0, bucket_m_, bx_);
    const int i1 = CellIndex(x + search_radius_m, x0, bucket_m_, bx_);
    const int j0 = CellIndex(y - search_radius_m, y0, bucket_m_, by_);
    const int j1 = CellIndex(y + search_radius_m, y0, bucket_m_, by_);
    const Eigen::Vector2d p(x, y);
    for (int j = j0; j <= j1; ++j) {
        for (int i = i0; i <= i1; ++i) {
            const std::size_t b = static_cast<std::size_t>(j) * bx_ + i;
            for (std::uint32_t k = bucket_first_[b]; k < bucket_first_[b + 1]; ++k) {
                best = std::min(best, objects_[bucket_items_[k]].footprint.Distance(p));
            }
        }
    }
    return best;
}

bool World::Collides(double x, double y, double radius_m) const {
    return ObstacleClearance(x, y, radius_m + 1.0) < radius_m;
}

// ---------------------------------------------------------------- generation

namespace {

// Stage streams: each stage draws from its own generator, so adding (say)
// confusers to a file does not move its obstacles.
enum Stage : std::uint64_t {
    kStageBoundary = 1,
    kStageTerrain,
    kStageGround,
    kStageObstacles,
    kStageSamples,
    kStageConfusers,
};

Rng StageRng(std::uint64_t seed, Stage stage) {
    return Rng(SplitMix64(seed) ^ SplitMix64(0xA5A5A5A5ull + stage));
}

[[noreturn]] void Impossible(const WorldConfig& c, const std::string& key,
                             const std::string& what) {
    std::ostringstream out;
    out << c.source << ": key '" << key << "': " << what << " (world '" << c.name << "', seed "
        << c.seed << ")";
    throw WorldConfigError(out.str());
}

Polygon MakeBoundary(const WorldConfig& c) {
    if (!c.boundary.vertices.empty()) return Polygon(c.boundary.vertices);
    Rng rng = StageRng(c.seed, kStageBoundary);
    const double sx = c.boundary.size_x_m, sy = c.boundary.size_y_m;
    const int n = c.boundary.points_per_side;
    const std::array<Eigen::Vector2d, 5> corners{Eigen::Vector2d(0, 0), Eigen::Vector2d(sx, 0),
                                                 Eigen::Vector2d(sx, sy), Eigen::Vector2d(0, sy),
                                                 Eigen::Vector2d(0, 0)};
    std::vector<Eigen::Vector2d> v;
    for (int side = 0; side < 4; ++side) {
        for (int k = 0; k < n; ++k) {
            const double t = static_cast<double>(k) / n;
            Eigen::Vector2d p = corners[side] + t * (corners[side + 1] - corners[side]);
            if (c.boundary.jitter_m > 0.0) {
                p += Eigen::Vector2d(rng.Uniform(-1, 1), rng.Uniform(-1, 1)) * c.boundary.jitter_m;
            }
            v.push_back(p);
        }
    }
    return Polygon(std::move(v));
}

Terrain MakeTerrain(const WorldConfig& c, const Polygon& boundary) {
    const TerrainConfig& tc = c.terrain;
    const Eigen::Vector2d lo = boundary.Min() - Eigen::Vector2d::Constant(tc.margin_m);
    const Eigen::Vector2d hi = boundary.Max() + Eigen::Vector2d::Constant(tc.margin_m);
    const int nx = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / tc.cell_size_m)));
    const int ny = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / tc.cell_size_m)));
    Terrain t(lo.x(), lo.y(), tc.cell_size_m, nx, ny);
    Rng rng = StageRng(c.seed, kStageTerrain);
    const std::uint64_t hill_seed = rng.NextU64();
    const std::uint64_t rough_seed = rng.NextU64();
    const double gx = std::tan(tc.slope_x_deg * kDeg);
    const double gy = std::tan(tc.slope_y_deg * kDeg);
    const Eigen::Vector2d ref = boundary.Centroid();
    auto height = [&](double x, double y) {
        double h = gx * x + gy * y;
        if (tc.hill_amplitude_m > 0.0) {
            h += tc.hill_amplitude_m *
                 FractalNoise(hill_seed, x, y, tc.hill_wavelength_m, tc.hill_octaves);
        }
        if (tc.roughness_amplitude_m > 0.0) {
            h += tc.roughness_amplitude_m *
                 FractalNoise(rough_seed, x, y, tc.roughness_wavelength_m, 2);
        }
        return h;
    };
    // Heights relative to the middle of the area, so worlds sit around z = 0;
    // a purely planar world keeps z = 0 at the origin.
    const bool planar = tc.hill_amplitude_m == 0.0 && tc.roughness_amplitude_m == 0.0;
    const double offset = planar ? 0.0 : height(ref.x(), ref.y());
    for (int j = 0; j <= ny; ++j) {
        for (int i = 0; i <= nx; ++i) {
            t.SetNode(i, j,
                      height(lo.x() + i * tc.cell_size_m, lo.y() + j * tc.cell_size_m) - offset);
        }
    }
    return t;
}

double Quantile(std::vector<double> values, double q) {
    if (values.empty()) return 0.0;
    const auto k =
        static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1));
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
    return values[k];
}

void MakeGround(const WorldConfig& c, World* world) {
    const Terrain& t = world->terrain();
    Rng rng = StageRng(c.seed, kStageGround);
    const std::uint64_t seed_a = rng.NextU64();
    const std::uint64_t seed_b = rng.NextU64();
    const double f = c.ground.secondary_fraction;
    GroundType primary = GroundType::kGreenGrass;
    GroundType second_a = GroundType::kBrownGrass;
    GroundType second_b = GroundType::kSand;
    double fa = 0.6 * f, fb = 0.4 * f;
    double scale_a = c.ground.patch_size_m;
    switch (c.environment) {
        case Environment::kGreenGrass:
            break;
        case Environment::kSand:
            primary = GroundType::kSand;
            second_a = GroundType::kGreenGrass;
            second_b = GroundType::kBrownGrass;
            fa = 0.5 * f;
            fb = 0.5 * f;
            break;
        case Environment::kPatchyBrownGrass:
            // Brown grass in small patches over roughly half the ground.
            primary = GroundType::kGreenGrass;
            second_a = GroundType::kBrownGrass;
            second_b = GroundType::kSand;
            fa = 0.55;
            fb = 0.3 * f;
            scale_a = c.ground.patch_size_m / 3.0;
            break;
    }
    const int nx = t.nx(), ny = t.ny();
    std::vector<double> a(static_cast<std::size_t>(nx) * ny);
    std::vector<double> b(a.size());
    for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
            const double x = t.x0() + (i + 0.5) * t.cell_size();
            const double y = t.y0() + (j + 0.5) * t.cell_size();
            const std::size_t k = static_cast<std::size_t>(j) * nx + i;
            a[k] = FractalNoise(seed_a, x, y, scale_a, 3);
            b[k] = FractalNoise(seed_b, x, y, c.ground.patch_size_m, 3);
        }
    }
    const double qa = fa > 0.0 ? Quantile(a, 1.0 - fa) : std::numeric_limits<double>::infinity();
    const double qb = fb > 0.0 ? Quantile(b, 1.0 - fb) : std::numeric_limits<double>::infinity();
    for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
            const std::size_t k = static_cast<std::size_t>(j) * nx + i;
            GroundType g = primary;
            if (b[k] > qb) {
                g = second_b;
            } else if (a[k] > qa) {
                g = second_a;
            }
            world->SetGroundType(i, j, g);
        }
    }
}

// Linear clearance during generation (the index is built at the end).
double ClearanceTo(const std::vector<WorldObject>& objects, const Eigen::Vector2d& p) {
    double best = std::numeric_limits<double>::infinity();
    for (const WorldObject& o : objects) {
        if (o.kind == ObjectKind::kSample || o.kind == ObjectKind::kConfuser) continue;
        best = std::min(best, o.footprint.Distance(p));
    }
    return best;
}

Eigen::Vector2d RandomInside(Rng& rng, const Polygon& boundary) {
    const Eigen::Vector2d lo = boundary.Min(), hi = boundary.Max();
    for (int k = 0; k < 1000; ++k) {
        const Eigen::Vector2d p(rng.Uniform(lo.x(), hi.x()), rng.Uniform(lo.y(), hi.y()));
        if (boundary.Contains(p)) return p;
    }
    return boundary.Centroid();
}

Pose2 ChooseStart(const WorldConfig& c, const World& world) {
    const Polygon& boundary = world.boundary();
    const Terrain& t = world.terrain();
    const double max_slope = c.terrain.max_drivable_slope_deg * kDeg;
    const Eigen::Vector2d centroid = boundary.Centroid();
    Eigen::Vector2d p;
    if (c.start.automatic) {
        // Home is near the first boundary vertex, a few metres in.
        const Eigen::Vector2d v0 = boundary.vertices().front();
        const Eigen::Vector2d dir = (centroid - v0).normalized();
        const double inset = std::max(3.0, c.start.clear_radius_m * 0.75);
        p = v0 + dir * inset;
        for (int k = 0; k < 200 && boundary.SignedDistance(p) < 2.0; ++k) p += dir * 0.5;
    } else {
        p = {c.start.x_m, c.start.y_m};
    }
    // Walk towards the centroid until the ground is drivable.
    for (int k = 0; k < 400; ++k) {
        if (t.SlopeAt(p.x(), p.y(), 0.6) <= max_slope && boundary.Contains(p)) break;
        p += (centroid - p).normalized() * 0.5;
    }
    if (!boundary.Contains(p)) Impossible(c, "start", "the start position is outside the boundary");
    if (t.SlopeAt(p.x(), p.y(), 0.6) > max_slope) {
        Impossible(c, "terrain.max_drivable_slope_deg", "no drivable ground for the start");
    }
    Pose2 start;
    start.x_m = p.x();
    start.y_m = p.y();
    start.yaw_rad = c.start.automatic ? std::atan2(centroid.y() - p.y(), centroid.x() - p.x())
                                      : c.start.yaw_deg * kDeg;
    return start;
}

// Picks an obstacle position per the group's placement; false after too many tries.
bool PlaceObstacle(Rng& rng, const WorldConfig& c, const World& world, const ObstacleGroup& g,
                   double radius_m, Eigen::Vector2d* out, double* edge_yaw) {
    const Polygon& boundary = world.boundary();
    const Pose2 start = world.start_pose();
    const Eigen::Vector2d s(start.x_m, start.y_m);
    const Terrain& t = world.terrain();
    for (int attempt = 0; attempt < 400; ++attempt) {
        Eigen::Vector2d p;
        *edge_yaw = rng.Uniform(-kPi, kPi);
        if (g.placement == Placement::kInterior) {
            p = RandomInside(rng, boundary);
            if (boundary.SignedDistance(p) < radius_m + 0.5 * g.min_gap_m) continue;
        } else {
            Eigen::Vector2d dir;
            const Eigen::Vector2d on_edge =
                boundary.PointAt(rng.Uniform(0.0, boundary.Perimeter()), &dir);
            const Eigen::Vector2d inward(-dir.y(), dir.x());
            Range band = g.band_m;
            if (g.placement == Placement::kOutside)
                band = {std::min(band.min, -radius_m), std::min(band.max, -radius_m)};
            p = on_edge + inward * rng.Uniform(band.min, band.max);
            *edge_yaw = std::atan2(dir.y(), dir.x());
        }
        if (!t.Contains(p.x(), p.y())) continue;
        if ((p - s).norm() < c.start.clear_radius_m + radius_m) continue;
        if (ClearanceTo(world.objects(), p) < radius_m + g.min_gap_m) continue;
        *out = p;
        return true;
    }
    return false;
}

void MakeObstacles(const WorldConfig& c, World* world) {
    Rng rng = StageRng(c.seed, kStageObstacles);
    const ObstacleConfig& o = c.obstacles;
    auto fail = [&](const char* kind, std::size_t group, int placed, int count) {
        Impossible(c, "obstacles." + std::string(kind) + "[" + std::to_string(group) + "].count",
                   "placed only " + std::to_string(placed) + " of " + std::to_string(count) +
                       " without overlaps; lower the count or min_gap_m");
    };
    auto uniform = [&](const Range& r) { return rng.Uniform(r.min, r.max); };
    Eigen::Vector2d p;
    double yaw = 0.0;
    // Large things first, so the small ones fill the gaps.
    for (std::size_t gi = 0; gi < o.buildings.size(); ++gi) {
        const BuildingGroup& g = o.buildings[gi];
        for (int k = 0; k < g.count; ++k) {
            const double length = uniform(g.length_m), width = uniform(g.width_m);
            const double height = uniform(g.height_m);
            if (!PlaceObstacle(rng, c, *world, g, 0.5 * std::hypot(length, width), &p, &yaw)) {
                fail("buildings", gi, k, g.count);
            }
            world->AddBuilding(p.x(), p.y(), yaw, length, width, height);
        }
    }
    for (std::size_t gi = 0; gi < o.hedges.size(); ++gi) {
        const HedgeGroup& g = o.hedges[gi];
        for (int k = 0; k < g.count; ++k) {
            const double length = uniform(g.length_m), width = uniform(g.width_m);
            const double height = uniform(g.height_m);
            if (!PlaceObstacle(rng, c, *world, g, 0.5 * length, &p, &yaw)) {
                fail("hedges", gi, k, g.count);
            }
            world->AddHedge(p.x(), p.y(), yaw, length, width, height);
        }
    }
    for (std::size_t gi = 0; gi < o.fences.size(); ++gi) {
        const FenceGroup& g = o.fences[gi];
        for (int k = 0; k < g.count; ++k) {
            const double length = uniform(g.length_m), height = uniform(g.height_m);
            if (!PlaceObstacle(rng, c, *world, g, 0.5 * length, &p, &yaw)) {
                fail("fences", gi, k, g.count);
            }
            // p is the fence's middle; AddFence starts at one end.
            world->AddFence(p.x() - 0.5 * length * std::cos(yaw),
                            p.y() - 0.5 * length * std::sin(yaw), yaw, length, height,
                            g.post_spacing_m);
        }
    }
    for (std::size_t gi = 0; gi < o.trees.size(); ++gi) {
        const TreeGroup& g = o.trees[gi];
        for (int k = 0; k < g.count; ++k) {
            const double trunk = uniform(g.trunk_radius_m);
            const double canopy = std::max(uniform(g.canopy_radius_m), 2.0 * trunk);
            const double bottom = uniform(g.canopy_bottom_m), depth = uniform(g.canopy_depth_m);
            if (!PlaceObstacle(rng, c, *world, g, trunk, &p, &yaw)) fail("trees", gi, k, g.count);
            world->AddTree(p.x(), p.y(), trunk, canopy, bottom, depth);
        }
    }
    for (std::size_t gi = 0; gi < o.rocks.size(); ++gi) {
        const RockGroup& g = o.rocks[gi];
        for (int k = 0; k < g.count; ++k) {
            const double radius = uniform(g.radius_m), height = uniform(g.height_m);
            if (!PlaceObstacle(rng, c, *world, g, radius, &p, &yaw)) fail("rocks", gi, k, g.count);
            world->AddRock(p.x(), p.y(), radius, height);
        }
    }
    for (std::size_t gi = 0; gi < o.shrubs.size(); ++gi) {
        const ShrubGroup& g = o.shrubs[gi];
        for (int k = 0; k < g.count; ++k) {
            const double radius = uniform(g.radius_m), height = uniform(g.height_m);
            if (!PlaceObstacle(rng, c, *world, g, radius, &p, &yaw)) {
                fail("shrubs", gi, k, g.count);
            }
            world->AddShrub(p.x(), p.y(), radius, height);
        }
    }
}

void MakeSamples(const WorldConfig& c, World* world) {
    Rng rng = StageRng(c.seed, kStageSamples);
    const SampleConfig& sc = c.samples;
    const Pose2 start = world->start_pose();
    const Eigen::Vector2d s(start.x_m, start.y_m);
    const double max_slope = c.terrain.max_drivable_slope_deg * kDeg;
    std::vector<Eigen::Vector2d> placed;
    for (int k = 0; k < sc.count; ++k) {
        const SampleClass cls = sc.classes[static_cast<std::size_t>(k) % sc.classes.size()];
        bool ok = false;
        for (int attempt = 0; attempt < 5000 && !ok; ++attempt) {
            const Eigen::Vector2d p = RandomInside(rng, world->boundary());
            if (world->boundary().SignedDistance(p) < sc.boundary_margin_m) continue;
            if ((p - s).norm() < sc.start_clearance_m) continue;
            if (ClearanceTo(world->objects(), p) < sc.obstacle_clearance_m) continue;
            if (world->terrain().SlopeAt(p.x(), p.y(), 0.6) > max_slope) continue;
            bool apart = true;
            for (const auto& q : placed) apart = apart && (p - q).norm() >= sc.min_separation_m;
            if (!apart) continue;
            world->AddSample(cls, p.x(), p.y(), rng.Uniform(-kPi, kPi));
            placed.push_back(p);
            ok = true;
        }
        if (!ok) {
            Impossible(c, "samples.count",
                       "placed only " + std::to_string(k) + " of " + std::to_string(sc.count) +
                           " samples on clear, drivable ground");
        }
    }
}

void MakeConfusers(const WorldConfig& c, World* world) {
    Rng rng = StageRng(c.seed, kStageConfusers);
    static constexpr std::array<Rgb, 6> kFlowerColours{{{245, 245, 240},
                                                        {250, 220, 40},
                                                        {240, 120, 170},
                                                        {250, 140, 30},
                                                        {150, 80, 190},
                                                        {210, 30, 40}}};
    auto place = [&](ConfuserClass cls, int count, Range radius, auto colour_of) {
        for (int k = 0; k < count; ++k) {
            const double r = rng.Uniform(radius.min, radius.max);
            Eigen::Vector2d p = RandomInside(rng, world->boundary());
            for (int attempt = 0; attempt < 50 && ClearanceTo(world->objects(), p) < r; ++attempt) {
                p = RandomInside(rng, world->boundary());
            }
            world->AddConfuser(cls, p.x(), p.y(), r, colour_of());
        }
    };
    place(ConfuserClass::kFlower, c.confusers.flowers, Range{0.015, 0.04},
          [&] { return kFlowerColours[rng.Below(kFlowerColours.size())]; });
    place(ConfuserClass::kGlare, c.confusers.glare, Range{0.15, 0.5}, [] {
        return Rgb{255, 255, 250};
    });
    place(ConfuserClass::kDryGrass, c.confusers.dry_grass, Range{0.5, 2.0}, [] {
        return Rgb{200, 180, 110};
    });
    place(ConfuserClass::kSand, c.confusers.sand, Range{0.5, 2.5}, [] {
        return Rgb{210, 190, 140};
    });
}

}  // namespace

World GenerateWorld(const WorldConfig& config) {
    if (config.samples.classes.empty()) Impossible(config, "samples.classes", "no classes");
    const Polygon boundary = MakeBoundary(config);
    if (boundary.empty() || boundary.Area() < 1.0) {
        Impossible(config, "boundary", "the boundary polygon is degenerate");
    }
    World world;
    world.Reset(config, boundary, MakeTerrain(config, boundary));
    MakeGround(config, &world);
    world.SetStart(ChooseStart(config, world));
    MakeObstacles(config, &world);
    MakeSamples(config, &world);
    MakeConfusers(config, &world);
    world.Finalize();
    return world;
}

Status ValidateWorld(const World& world) {
    const WorldConfig& c = world.config();
    const double max_slope = c.terrain.max_drivable_slope_deg * kDeg + 1e-9;
    std::ostringstream problems;
    const Pose2 s = world.start_pose();
    if (world.boundary().empty()) problems << "no boundary; ";
    if (!world.InsideBoundary(s.x_m, s.y_m)) problems << "start outside the boundary; ";
    if (world.terrain().SlopeAt(s.x_m, s.y_m, 0.6) > max_slope) problems << "start too steep; ";
    if (world.ObstacleClearance(s.x_m, s.y_m) < 1.0) problems << "start inside an obstacle; ";
    const auto& objects = world.objects();
    for (std::size_t k = 0; k < world.samples().size(); ++k) {
        const WorldObject& o = objects[world.samples()[k]];
        const double x = o.position.x(), y = o.position.y();
        const std::string name =
            "sample " + std::to_string(k) + " (" + ToString(o.sample_class) + ")";
        if (world.boundary().SignedDistance({x, y}) < c.samples.boundary_margin_m - 1e-9) {
            problems << name << " outside the boundary margin; ";
        }
        if (world.ObstacleClearance(x, y) < c.samples.obstacle_clearance_m - 1e-9) {
            problems << name << " too close to an obstacle; ";
        }
        for (const WorldObject& other : objects) {
            if (&other == &o || other.kind == ObjectKind::kConfuser ||
                other.kind == ObjectKind::kSample)
                continue;
            if (other.footprint.Distance({x, y}) < 0.0)
                problems << name << " inside a " << ToString(other.kind) << "; ";
        }
        if (world.terrain().SlopeAt(x, y, 0.6) > max_slope)
            problems << name << " on too steep ground; ";
        for (std::size_t m = k + 1; m < world.samples().size(); ++m) {
            const WorldObject& q = objects[world.samples()[m]];
            if ((q.position - o.position).head<2>().norm() < c.samples.min_separation_m - 1e-9) {
                problems << name << " too close to sample " << m << "; ";
            }
        }
    }
    if (static_cast<int>(world.samples().size()) != c.samples.count)
        problems << "wrong sample count; ";
    const std::string text = problems.str();
    if (text.empty()) return Status::Ok();
    return Status::Error(c.source + ": world '" + c.name + "' seed " + std::to_string(c.seed) +
                         ": " + text);
}

}  // namespace forager::hal::sim

#pragma once
// Inside of the camera renderer: the world in the form the per-pixel loops
// want (single precision, flat arrays, bucket grids) and the baked ground
// textures; shading.hpp has the per-pixel functions over it. Not part of the
// public interface; camera_renderer.hpp is.
//
// Radiance unit throughout: DN at the reference exposure (0..255 for a
// surface of base colour under the reference light), linear.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "hal/sim/world/world.hpp"

namespace forager::hal::sim::camera_internal {

using Vec2f = Eigen::Vector2f;
using Vec3f = Eigen::Vector3f;

// ------------------------------------------------------------------ textures

// Tileable, mip-mapped RGB texture in metres: level 0 has size x size texels
// of texel_m; level k halves the resolution, down to 4 x 4. Texels are 8-bit
// R, G, B packed in a 32-bit word, row-major per level; channel values are
// `scale` x byte + `bias` (signed fields such as the macro noise use a bias).
// Sampling is bilinear in 8-bit fixed point: texture coordinates become
// integers in 1/256 texel, so there is no floor and no division per fetch,
// and the two horizontal lerps run two channels to a 32-bit word.
// Layout: each level is stored in blocks of 4 x 4 texels (a 64-byte cache
// line), blocks row-major, texels row-major inside a block (TexelIndex). A
// ground row of pixels crosses the texture in any direction with the
// camera's heading; in plain row-major order every step across texture rows
// was a new cache line, in blocks it is one line per four texels either way.
struct Texture {
    struct Level {
        int n = 0;
        int mask = 0;
        float fixed_per_m = 0.0f;  // 256 / texel size of this level
        std::size_t offset = 0;    // into texels
    };
    int size = 0;  // level-0 edge, a power of two >= 4
    float texel_m = 0.01f;
    float scale = 1.0f;
    float bias = 0.0f;
    std::vector<Level> levels;
    std::vector<std::uint32_t> texels;
    Vec3f mean = Vec3f::Zero();

    // Position of texel (i, j) of a level of edge n (both in [0, n)) in its block layout.
    static std::size_t TexelIndex(int i, int j, int n) {
        const auto bi = static_cast<std::size_t>(i >> 2), bj = static_cast<std::size_t>(j >> 2);
        return ((bj * static_cast<std::size_t>(n >> 2) + bi) << 4) +
               static_cast<std::size_t>(((j & 3) << 2) | (i & 3));
    }

    // Bilinear at (x_m, y_m) from `level` (clamped to the chain), wrapping.
    // Coordinates within about +-8 km of the origin.
    Vec3f Sample(float x_m, float y_m, int level) const {
        const int last = static_cast<int>(levels.size()) - 1;
        const Level& l = levels[static_cast<std::size_t>(level < 0 ? 0 : (level > last ? last : level))];
        // Truncation instead of floor shifts by at most 1/256 texel.
        const int uf = static_cast<int>(x_m * l.fixed_per_m) - 128;
        const int vf = static_cast<int>(y_m * l.fixed_per_m) - 128;
        const int i0 = (uf >> 8) & l.mask;
        const int j0 = (vf >> 8) & l.mask;
        const int i1 = (i0 + 1) & l.mask;
        const int j1 = (j0 + 1) & l.mask;
        const std::uint32_t wu = static_cast<std::uint32_t>(uf) & 255u;
        const std::uint32_t wv = static_cast<std::uint32_t>(vf) & 255u;
        const std::uint32_t iu = 256u - wu, iv = 256u - wv;
        const std::uint32_t* t = texels.data() + l.offset;
        const std::uint32_t a = t[TexelIndex(i0, j0, l.n)], b = t[TexelIndex(i1, j0, l.n)];
        const std::uint32_t c = t[TexelIndex(i0, j1, l.n)], d = t[TexelIndex(i1, j1, l.n)];
        // R and B share a word (bits 0-15 and 16-31), G has its own: every
        // lane holds at most 255 x 256 after a lerp, so nothing carries.
        const std::uint32_t top_rb = (a & 0xFF00FFu) * iu + (b & 0xFF00FFu) * wu;
        const std::uint32_t bot_rb = (c & 0xFF00FFu) * iu + (d & 0xFF00FFu) * wu;
        const std::uint32_t top_g = ((a >> 8) & 0xFFu) * iu + ((b >> 8) & 0xFFu) * wu;
        const std::uint32_t bot_g = ((c >> 8) & 0xFFu) * iu + ((d >> 8) & 0xFFu) * wu;
        const std::uint32_t r = (top_rb & 0xFFFFu) * iv + (bot_rb & 0xFFFFu) * wv;
        const std::uint32_t bl = (top_rb >> 16) * iv + (bot_rb >> 16) * wv;
        const std::uint32_t g = top_g * iv + bot_g * wv;
        const float k = scale * (1.0f / 65536.0f);
        return {static_cast<float>(r) * k + bias, static_cast<float>(g) * k + bias,
                static_cast<float>(bl) * k + bias};
    }
    // The nearest texel of `level`: enough where a texel is about a pixel or
    // less (the prefiltered level already did the averaging).
    Vec3f Fetch(float x_m, float y_m, int level) const {
        const int last = static_cast<int>(levels.size()) - 1;
        const Level& l = levels[static_cast<std::size_t>(level < 0 ? 0 : (level > last ? last : level))];
        const int i = (static_cast<int>(x_m * l.fixed_per_m) >> 8) & l.mask;
        const int j = (static_cast<int>(y_m * l.fixed_per_m) >> 8) & l.mask;
        const std::uint32_t w = texels[l.offset + TexelIndex(i, j, l.n)];
        const float k = scale;
        return {static_cast<float>(w & 0xFFu) * k + bias, static_cast<float>((w >> 8) & 0xFFu) * k + bias,
                static_cast<float>((w >> 16) & 0xFFu) * k + bias};
    }
};

// Packs RGB level-0 values (row-major, size x size) into t and builds the
// mip chain; t->size, texel_m, scale and bias are set by the caller.
void PackTexture(const std::vector<float>& rgb, Texture* t);

// The ground textures of the three ground types, and a macro texture of
// slow noise in about [-1, 1]: channels x and y (1.6 m and finer) roughen the
// ground-type outlines, z (1.6 m) varies the brightness.
struct GroundTextures {
    std::array<Texture, 3> detail;  // by GroundType
    Texture macro;
    // The three detail textures' texels once more, back to back (detail k
    // from detail_offset[k]): the renderer's 4-pixel path addresses any
    // lane's texture from one base.
    std::vector<std::uint32_t> detail_texels;
    std::array<std::size_t, 3> detail_offset{};
};
GroundTextures BakeGroundTextures(std::uint64_t seed);
// The textures of `seed`, baked once per process and shared (thread-safe).
std::shared_ptr<const GroundTextures> SharedGroundTextures(std::uint64_t seed);
// Luminance-like scalar of a texture sample relative to its mean (about 1).
inline float Relative(const Texture& t, const Vec3f& c) {
    return (c.x() + c.y() + c.z()) / (t.mean.x() + t.mean.y() + t.mean.z() + 1e-6f);
}

// ---------------------------------------------------------------- primitives

enum class RenderShape : std::uint8_t {
    kEllipsoid,  // semi-axes half
    kBox,        // half extents
    kCylinderZ,  // vertical: radius half.x, half height half.z
    kCylinderX,  // lying along its local x: half length half.x, radius half.y
};

enum class Material : std::uint8_t {
    kPlain,
    kGloss,    // plastic / paint: a small specular highlight
    kFoliage,  // leafy clumps
    kBark,
    kRock,
    kConcrete,
    kMetal,
    kWood,
    kPetal,
};

struct RenderPrimitive {
    RenderShape shape = RenderShape::kBox;
    Material material = Material::kPlain;
    bool casts_shadow = true;
    std::uint32_t object = 0;
    Vec3f center = Vec3f::Zero();
    Vec3f half = Vec3f::Zero();
    Vec3f inv_half = Vec3f::Zero();
    float cos_yaw = 1.0f;
    float sin_yaw = 0.0f;
    float bound_radius = 0.0f;
    bool hidden = false;  // its object was removed from the world (a collected sample)
    Vec3f albedo = Vec3f::Zero();  // DN at the reference exposure
    Vec3f sun_local = Vec3f::UnitZ();  // the sun direction in the primitive's frame

    Vec3f ToLocal(const Vec3f& v) const {
        return {cos_yaw * v.x() + sin_yaw * v.y(), -sin_yaw * v.x() + cos_yaw * v.y(), v.z()};
    }
    Vec3f ToWorld(const Vec3f& v) const {
        return {cos_yaw * v.x() - sin_yaw * v.y(), sin_yaw * v.x() + cos_yaw * v.y(), v.z()};
    }
};


// Ground patches that are not solids: glare, dry grass and sand confusers.
struct GroundPatch {
    Vec2f center = Vec2f::Zero();
    float radius_m = 0.0f;
    ConfuserClass cls = ConfuserClass::kGlare;
    Vec3f colour = Vec3f::Zero();  // DN at the reference exposure
    std::uint32_t object = 0;
    // Outline wobble: r (1 + Re(a3 z^3 + a5 z^5)) for z the unit direction
    // from the centre as a complex number; a3, a5 set its phase and size.
    float a3_re = 0.0f, a3_im = 0.0f, a5_re = 0.0f, a5_im = 0.0f;
};

// Items (indices) per square cell of a 2-D grid over the terrain.
struct BucketGrid {
    float x0 = 0.0f, y0 = 0.0f, inv_cell = 1.0f;
    int nx = 0, ny = 0;
    std::vector<std::uint32_t> first;  // nx * ny + 1
    std::vector<std::uint32_t> items;

    // [begin, end) of the items of the cell holding (x, y); empty outside.
    std::pair<const std::uint32_t*, const std::uint32_t*> At(float x, float y) const {
        const float u = (x - x0) * inv_cell;
        const float v = (y - y0) * inv_cell;
        if (!(u >= 0.0f) || !(v >= 0.0f) || u >= static_cast<float>(nx) ||
            v >= static_cast<float>(ny)) {
            return {nullptr, nullptr};
        }
        const std::size_t k =
            static_cast<std::size_t>(static_cast<int>(v)) * static_cast<std::size_t>(nx) +
            static_cast<std::size_t>(static_cast<int>(u));
        return {items.data() + first[k], items.data() + first[k + 1]};
    }
};

// ------------------------------------------------------------------- scene

struct SceneData {
    const World* world = nullptr;

    // Terrain, single precision: heights on (nx + 1) x (ny + 1) nodes.
    float x0 = 0.0f, y0 = 0.0f, cell = 1.0f, inv_cell = 1.0f;
    int nx = 0, ny = 0;
    std::vector<float> heights;
    float h_max = 0.0f;
    float max_gradient = 0.0f;  // bound on |grad h| anywhere (bilinear cells)
    std::vector<std::uint8_t> ground;  // GroundType per cell
    // Per cell: what the ground shading must look at beyond the plain texture.
    enum CellFlag : std::uint8_t {
        kNearOtherGround = 1,  // a neighbouring cell has another ground type
        kPatches = 2,          // a confuser patch may cover part of it
        kShadows = 4,          // a large caster's shadow may fall on part of it
        kSmallShadows = 8,     // a small caster's (sample, flower) shadow may
    };
    std::vector<std::uint8_t> cell_flags;
    // Per node, bilinear like the heights, interleaved (brightness, sun term):
    // the slow brightness variation of the ground (the macro texture sampled
    // once per node), and that times max(0, n . sun) for the terrain normal
    // there, so the per-pixel ground light needs no normal:
    // sky_light x brightness + sun_light x sun_term.
    std::vector<float> node_light;
    // Per node: share of the four cells around it that are sand, brown grass
    // (the rest green): bilinear, they give curved ground-type outlines.
    std::vector<float> node_sand;
    std::vector<float> node_brown;

    // Lighting (world frame); irradiance is normalised to the reference light.
    Vec3f sun = Vec3f::UnitZ();
    Vec3f sun_light = Vec3f::Ones();  // per channel, times max(0, n . sun)
    Vec3f sky_light = Vec3f::Ones();  // per channel, ambient
    Vec3f sky_horizon = Vec3f::Zero();
    Vec3f sky_zenith = Vec3f::Zero();
    float inv_haze_m = 0.0f;  // 1 / (haze distance x ln 2): half the contrast at the distance
    bool shadows = true;

    std::shared_ptr<const GroundTextures> textures;
    std::vector<RenderPrimitive> primitives;
    // Primitives whose shadow may fall in the cell: large casters (trees,
    // shrubs, buildings, rocks...) and small ones (samples, flowers), kept
    // apart so the large shadows can be interpolated over pixel blocks.
    BucketGrid shadow_grid;
    BucketGrid small_shadow_grid;
    std::vector<GroundPatch> patches;
    BucketGrid patch_grid;

    // Bilinear height, clamped to the grid like Terrain::HeightAt.
    float Height(float x, float y) const {
        float u = (x - x0) * inv_cell;
        float v = (y - y0) * inv_cell;
        const float umax = static_cast<float>(nx) - 1e-3f;
        const float vmax = static_cast<float>(ny) - 1e-3f;
        u = u < 0.0f ? 0.0f : (u > umax ? umax : u);
        v = v < 0.0f ? 0.0f : (v > vmax ? vmax : v);
        const int i = static_cast<int>(u);
        const int j = static_cast<int>(v);
        const float fu = u - static_cast<float>(i);
        const float fv = v - static_cast<float>(j);
        const float* h = heights.data() + static_cast<std::size_t>(j) * (nx + 1) + i;
        const float a = h[0] + (h[1] - h[0]) * fu;
        const float b = h[nx + 1] + (h[nx + 2] - h[nx + 1]) * fu;
        return a + (b - a) * fv;
    }
    GroundType GroundAt(float x, float y) const {
        int i = static_cast<int>(std::floor((x - x0) * inv_cell));
        int j = static_cast<int>(std::floor((y - y0) * inv_cell));
        i = i < 0 ? 0 : (i >= nx ? nx - 1 : i);
        j = j < 0 ? 0 : (j >= ny ? ny - 1 : j);
        return static_cast<GroundType>(ground[static_cast<std::size_t>(j) * nx + i]);
    }
    // Aerial perspective towards the horizon colour with distance (a
    // rational stand-in for 1 - exp(-t / L): equal at 0, both saturate).
    Vec3f Haze(const Vec3f& c, float t) const {
        const float x = t * inv_haze_m;
        if (x < 0.01f) return c;
        const float k = x / (1.0f + x);
        return c + (sky_horizon - c) * k;
    }
};

// Builds the scene data of `world`; see CameraSceneOptions.
void BuildScene(const World& world, std::uint64_t texture_seed, double ambient_fraction,
                double haze_distance_m, bool shadows,
                const std::vector<std::pair<std::uint32_t, Rgb>>& object_colours,
                SceneData* out);

}  // namespace forager::hal::sim::camera_internal

#pragma once
// The per-pixel work of the camera renderer, inline so the render loops can
// fold it in: ray tests of the primitives, terrain normals, sun visibility
// (shadows), and the shading of ground, primitives and sky. Radiance in DN at
// the reference exposure (scene_data.hpp).

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "hal/sim/camera/internal/scene_data.hpp"

namespace forager::hal::sim::camera_internal {

inline constexpr float kCanopyTransmission = 0.2f;  // sun flecks through foliage, on average
inline constexpr float kPatchEdge = 1.3f;  // a patch outline wobbles out to this x its radius
inline constexpr float kOutlineNoise = 0.3f;  // ground-type outline noise, in type shares

inline float Smoothstep01(float x) {
    x = x < 0.0f ? 0.0f : (x > 1.0f ? 1.0f : x);
    return x * x * (3.0f - 2.0f * x);
}

// log2 to about 0.09 from the float's exponent and a linear mantissa: ample
// to pick a mip level.
inline float FastLog2(float x) {
    const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
    const float exponent = static_cast<float>(static_cast<int>(bits >> 23) - 127);
    const float mantissa = std::bit_cast<float>((bits & 0x007FFFFFu) | 0x3F800000u);
    return exponent + (mantissa - 1.0f);
}

inline int LevelFor(const Texture& t, float footprint_m, float dither) {
    const float ratio = footprint_m / t.texel_m;
    if (ratio <= 1.0f) return 0;
    const float lod = FastLog2(ratio) + dither - 0.5f;
    return lod <= 0.0f ? 0 : static_cast<int>(lod);
}

// ---------------------------------------------------------------- ray tests

namespace detail {

// Slab test along one axis; narrows [t0, t1] and records entry and exit faces.
inline bool Slab(float o, float d, float h, int axis, float* t0, float* t1, int* enter_axis,
                 float* enter_sign, int* exit_axis, float* exit_sign) {
    if (std::abs(d) < 1e-12f) return std::abs(o) <= h;
    const float inv = 1.0f / d;
    float a = (-h - o) * inv, b = (h - o) * inv;
    float sa = -1.0f, sb = 1.0f;
    if (a > b) {
        std::swap(a, b);
        std::swap(sa, sb);
    }
    if (a > *t0) {
        *t0 = a;
        *enter_axis = axis;
        *enter_sign = sa;
    }
    if (b < *t1) {
        *t1 = b;
        *exit_axis = axis;
        *exit_sign = sb;
    }
    return *t0 <= *t1;
}

// Cylinder along local axis `ax` (0: x, 2: z) with radius r and half length hl.
inline bool IntersectCylinder(const Vec3f& o, const Vec3f& d, int ax, float r, float hl,
                              float t_min, float t_max, float* t_hit, Vec3f* normal) {
    const int p = ax == 2 ? 0 : 1;  // the two cross-section axes
    const int q = 3 - ax - p;
    float best = t_max;
    bool hit = false;
    const float a = d[p] * d[p] + d[q] * d[q];
    if (a > 1e-12f) {
        const float b = o[p] * d[p] + o[q] * d[q];
        const float c = o[p] * o[p] + o[q] * o[q] - r * r;
        const float disc = b * b - a * c;
        if (disc >= 0.0f) {
            const float sq = std::sqrt(disc);
            for (const float t : {(-b - sq) / a, (-b + sq) / a}) {
                if (t > t_min && t < best && std::abs(o[ax] + t * d[ax]) <= hl) {
                    best = t;
                    hit = true;
                    Vec3f n = o + t * d;
                    n[ax] = 0.0f;
                    *normal = n;
                    break;
                }
            }
        }
    }
    if (std::abs(d[ax]) > 1e-12f) {
        for (const float s : {-1.0f, 1.0f}) {
            const float t = (s * hl - o[ax]) / d[ax];
            if (t > t_min && t < best) {
                const float u = o[p] + t * d[p], v = o[q] + t * d[q];
                if (u * u + v * v <= r * r) {
                    best = t;
                    hit = true;
                    Vec3f n = Vec3f::Zero();
                    n[ax] = s;
                    *normal = n;
                }
            }
        }
    }
    if (hit) *t_hit = best;
    return hit;
}

}  // namespace detail

inline bool IntersectLocal(const RenderPrimitive& p, const Vec3f& o, const Vec3f& d, float t_min,
                           float t_max, float* t_hit, Vec3f* normal) {
    if (p.hidden) return false;
    switch (p.shape) {
        case RenderShape::kEllipsoid: {
            const Vec3f os = o.cwiseProduct(p.inv_half);
            const Vec3f ds = d.cwiseProduct(p.inv_half);
            const float a = ds.squaredNorm();
            const float b = os.dot(ds);
            const float c = os.squaredNorm() - 1.0f;
            const float disc = b * b - a * c;
            if (disc < 0.0f) return false;
            const float sq = std::sqrt(disc);
            float t = (-b - sq) / a;
            if (t <= t_min) t = (-b + sq) / a;
            if (t <= t_min || t >= t_max) return false;
            *t_hit = t;
            *normal = (os + t * ds).cwiseProduct(p.inv_half);
            return true;
        }
        case RenderShape::kBox: {
            float t0 = -std::numeric_limits<float>::infinity();
            float t1 = std::numeric_limits<float>::infinity();
            int enter_axis = -1, exit_axis = -1;
            float enter_sign = 0.0f, exit_sign = 0.0f;
            for (int k = 0; k < 3; ++k) {
                if (!detail::Slab(o[k], d[k], p.half[k], k, &t0, &t1, &enter_axis, &enter_sign,
                                  &exit_axis, &exit_sign)) {
                    return false;
                }
            }
            float t = t0;
            int axis = enter_axis;
            float sign = enter_sign;
            if (t <= t_min) {
                t = t1;
                axis = exit_axis;
                sign = exit_sign;
            }
            if (t <= t_min || t >= t_max || axis < 0) return false;
            *t_hit = t;
            Vec3f n = Vec3f::Zero();
            n[axis] = sign;
            *normal = n;
            return true;
        }
        case RenderShape::kCylinderZ:
            return detail::IntersectCylinder(o, d, 2, p.half.x(), p.half.z(), t_min, t_max, t_hit,
                                             normal);
        case RenderShape::kCylinderX:
            return detail::IntersectCylinder(o, d, 0, p.half.y(), p.half.x(), t_min, t_max, t_hit,
                                             normal);
    }
    return false;
}

// ------------------------------------------------------------------ terrain

// Height and upward unit normal of the bilinear terrain at (x, y).
inline float HeightAndNormal(const SceneData& s, float x, float y, Vec3f* normal) {
    float u = (x - s.x0) * s.inv_cell;
    float v = (y - s.y0) * s.inv_cell;
    const float umax = static_cast<float>(s.nx) - 1e-3f;
    const float vmax = static_cast<float>(s.ny) - 1e-3f;
    u = u < 0.0f ? 0.0f : (u > umax ? umax : u);
    v = v < 0.0f ? 0.0f : (v > vmax ? vmax : v);
    const int i = static_cast<int>(u);
    const int j = static_cast<int>(v);
    const float fu = u - static_cast<float>(i);
    const float fv = v - static_cast<float>(j);
    const float* h = s.heights.data() + static_cast<std::size_t>(j) * (s.nx + 1) + i;
    const float h00 = h[0], h10 = h[1], h01 = h[s.nx + 1], h11 = h[s.nx + 2];
    const float gx = ((h10 - h00) * (1.0f - fv) + (h11 - h01) * fv) * s.inv_cell;
    const float gy = ((h01 - h00) * (1.0f - fu) + (h11 - h10) * fu) * s.inv_cell;
    const float k = 1.0f / std::sqrt(1.0f + gx * gx + gy * gy);
    *normal = Vec3f(-gx * k, -gy * k, k);
    const float a = h00 + (h10 - h00) * fu;
    const float b = h01 + (h11 - h01) * fu;
    return a + (b - a) * fv;
}

// -------------------------------------------------------------------- light

// 1 in sunlight, less in the shadow of the casters in `grid` at p, other
// than those of object `self` (-1: none excluded).
inline float SunVisibilityFrom(const SceneData& s, const BucketGrid& grid, const Vec3f& p,
                               std::int64_t self) {
    const auto [begin, end] = grid.At(p.x(), p.y());
    float visibility = 1.0f;
    for (const std::uint32_t* it = begin; it != end; ++it) {
        const RenderPrimitive& prim = s.primitives[*it];
        if (static_cast<std::int64_t>(prim.object) == self) continue;
        // Cheap reject: the sun ray misses the bounding sphere.
        const Vec3f w = prim.center - p;
        const float along = w.dot(s.sun);
        if (along < -prim.bound_radius) continue;
        if (w.squaredNorm() - along * along > prim.bound_radius * prim.bound_radius) continue;
        float t = 0.0f;
        Vec3f n;
        if (IntersectLocal(prim, prim.ToLocal(-w), prim.sun_local, 1e-3f,
                           std::numeric_limits<float>::infinity(), &t, &n)) {
            if (prim.material != Material::kFoliage) return 0.0f;
            visibility = std::min(visibility, kCanopyTransmission);
        }
    }
    return visibility;
}

inline float SunVisibility(const SceneData& s, const Vec3f& p, std::int64_t self) {
    if (!s.shadows) return 1.0f;
    const float large = SunVisibilityFrom(s, s.shadow_grid, p, self);
    if (large <= 0.0f) return 0.0f;
    return std::min(large, SunVisibilityFrom(s, s.small_shadow_grid, p, self));
}

// Visibility of the sun from the ground at p past the large casters, for
// the cell flags of p's terrain cell (1 where none can shade it).
inline float LargeCasterVisibility(const SceneData& s, const Vec3f& p) {
    int i = static_cast<int>((p.x() - s.x0) * s.inv_cell);
    int j = static_cast<int>((p.y() - s.y0) * s.inv_cell);
    i = i < 0 ? 0 : (i >= s.nx ? s.nx - 1 : i);
    j = j < 0 ? 0 : (j >= s.ny ? s.ny - 1 : j);
    if (!(s.cell_flags[static_cast<std::size_t>(j) * s.nx + i] & SceneData::kShadows)) return 1.0f;
    return SunVisibilityFrom(s, s.shadow_grid, p + Vec3f(0.0f, 0.0f, 0.01f), -1);
}

inline Vec3f Irradiance(const SceneData& s, const Vec3f& n, float visibility) {
    const float c = n.dot(s.sun);
    return s.sky_light + s.sun_light * (c > 0.0f ? c * visibility : 0.0f);
}

// ------------------------------------------------------------------ shading

// The ground type at p in a cell next to another type (kNearOtherGround):
// curved, ragged outlines, the type whose smooth share, plus noise on the
// scale of the cells and a little per-pixel fraying, is largest. node: the
// cell's lower-left node; fu, fv: p's weights in the cell.
inline std::size_t OutlineType(const SceneData& s, const Vec3f& p, std::size_t node, float fu,
                               float fv, float jitter) {
    const std::size_t up = node + static_cast<std::size_t>(s.nx + 1);
    auto bilinear = [&](const std::vector<float>& f) {
        const float a = f[node] + (f[node + 1] - f[node]) * fu;
        const float b = f[up] + (f[up + 1] - f[up]) * fu;
        return a + (b - a) * fv;
    };
    const Vec3f m = s.textures->macro.Sample(p.x(), p.y(), 0);
    const float sand = bilinear(s.node_sand) + kOutlineNoise * m.x() + 0.06f * jitter;
    const float brown = bilinear(s.node_brown) + kOutlineNoise * m.y() - 0.06f * jitter;
    const float green = 1.0f - bilinear(s.node_sand) - bilinear(s.node_brown);
    std::size_t type = static_cast<std::size_t>(GroundType::kGreenGrass);
    float best = green;
    if (sand > best) {
        best = sand;
        type = static_cast<std::size_t>(GroundType::kSand);
    }
    if (brown > best) type = static_cast<std::size_t>(GroundType::kBrownGrass);
    return type;
}

// The confuser patches over the ground point p (a cell flagged kPatches):
// dry-grass and sand patches replace the type and tint the texture to their
// colour, glare patches add a sheen; *object becomes the patch's object.
// bright: the ground's slow brightness at p (it moves the outlines a little).
inline void ApplyPatches(const SceneData& s, const Vec3f& p, float bright, float jitter,
                         std::size_t* type, Vec3f* tint, float* glare, Vec3f* glare_colour,
                         std::int32_t* object) {
    const GroundTextures& tx = *s.textures;
    const auto [begin, end] = s.patch_grid.At(p.x(), p.y());
    for (const std::uint32_t* it = begin; it != end; ++it) {
        const GroundPatch& patch = s.patches[*it];
        const float dx = p.x() - patch.center.x(), dy = p.y() - patch.center.y();
        const float r2 = dx * dx + dy * dy;
        const float outer = patch.radius_m * kPatchEdge;
        if (r2 >= outer * outer) continue;
        const float r = std::sqrt(r2);
        // z = unit direction as a complex number; z^3 and z^5 by multiplication.
        const float inv_r = r > 1e-6f ? 1.0f / r : 0.0f;
        const float zr = dx * inv_r, zi = dy * inv_r;
        const float z2r = zr * zr - zi * zi, z2i = 2.0f * zr * zi;
        const float z3r = z2r * zr - z2i * zi, z3i = z2r * zi + z2i * zr;
        const float z5r = z3r * z2r - z3i * z2i, z5i = z3r * z2i + z3i * z2r;
        const float edge =
            patch.radius_m * (1.0f + patch.a3_re * z3r - patch.a3_im * z3i + patch.a5_re * z5r -
                              patch.a5_im * z5i + 0.5f * (bright - 1.0f));
        if (patch.cls == ConfuserClass::kGlare) {
            // Specular sheen: strongest in the middle, soft towards the rim.
            const float w = Smoothstep01(1.0f - r / edge) * 1.6f;
            if (w > 0.0f) {
                *glare = std::max(*glare, std::min(1.0f, w));
                *glare_colour = patch.colour;
                *object = static_cast<std::int32_t>(patch.object);
            }
            continue;
        }
        if (r + 0.04f * patch.radius_m * jitter > edge) continue;
        const std::size_t patch_type = static_cast<std::size_t>(
            patch.cls == ConfuserClass::kSand ? GroundType::kSand : GroundType::kBrownGrass);
        *type = patch_type;
        *tint = patch.colour.cwiseQuotient(tx.detail[patch_type].mean);
        *object = static_cast<std::int32_t>(patch.object);
    }
}

// Radiance of the ground at the terrain point p seen along unit d from t
// metres (pixel footprint t / f, stretched by the grazing angle); `dither`
// in [0, 1); large_visibility: the sun's visibility past large casters when
// the caller knows it, else negative. Sets *object to a ground-patch
// confuser's index when p lies on one. The common case, open ground of one type in sunlight, costs one
// texture fetch; outlines, patches and shadows only where the cell's flags
// say they can occur.
// Called once per ground pixel from a single place: inlined whole.
[[gnu::always_inline]] inline Vec3f ShadeGround(const SceneData& s, const Vec3f& p, const Vec3f& d,
                                                float t, float inv_f, float dither,
                                                float large_visibility, std::int32_t* object) {
    const GroundTextures& tx = *s.textures;
    // Cell and weights; outside the grid the edge cell (clamped) like the heights.
    const float u = (p.x() - s.x0) * s.inv_cell;
    const float v = (p.y() - s.y0) * s.inv_cell;
    int i = static_cast<int>(u);
    int j = static_cast<int>(v);
    float fu = u - static_cast<float>(i);
    float fv = v - static_cast<float>(j);
    if (i < 0 || i >= s.nx) {
        i = i < 0 ? 0 : s.nx - 1;
        fu = u < 0.0f ? 0.0f : 1.0f;
    }
    if (j < 0 || j >= s.ny) {
        j = j < 0 ? 0 : s.ny - 1;
        fv = v < 0.0f ? 0.0f : 1.0f;
    }
    const std::size_t node = static_cast<std::size_t>(j) * (s.nx + 1) + i;
    const std::size_t up = node + static_cast<std::size_t>(s.nx + 1);
    // Brightness and sun term of the four nodes, interleaved: one pass.
    const float* l0 = s.node_light.data() + 2 * node;
    const float* l1 = s.node_light.data() + 2 * up;
    const float b0 = l0[0] + (l0[2] - l0[0]) * fu, b1 = l1[0] + (l1[2] - l1[0]) * fu;
    const float s0 = l0[1] + (l0[3] - l0[1]) * fu, s1 = l1[1] + (l1[3] - l1[1]) * fu;
    const float bright = b0 + (b1 - b0) * fv;
    float sun = s0 + (s1 - s0) * fv;
    const std::size_t cell = static_cast<std::size_t>(j) * s.nx + i;
    const std::uint8_t flags = s.cell_flags[cell];
    std::size_t type = s.ground[cell];
    const float jitter = dither - 0.5f;
    if (flags & SceneData::kNearOtherGround) type = OutlineType(s, p, node, fu, fv, jitter);
    Vec3f tint = Vec3f::Ones();
    float glare = 0.0f;
    Vec3f glare_colour = Vec3f::Zero();
    if (flags & SceneData::kPatches) {
        ApplyPatches(s, p, bright, jitter, &type, &tint, &glare, &glare_colour, object);
    }
    const Texture& tex = tx.detail[type];
    // Mip level for a footprint of t / f across and t / (f |d_z|) along the
    // view: their geometric mean, in log2; the dither picks between the two
    // nearest levels (no bands where the level changes).
    const float grazing = d.z() < -0.02f ? -d.z() : 0.02f;
    const float lod = FastLog2(t * inv_f / tex.texel_m) - 0.5f * FastLog2(grazing) + jitter;
    // Bilinear only where a texel spans well over a pixel; nearest texels elsewhere.
    Vec3f c = lod < -0.8f ? tex.Sample(p.x(), p.y(), 0)
                          : tex.Fetch(p.x(), p.y(), lod <= 0.0f ? 0 : static_cast<int>(lod));
    if (flags & SceneData::kPatches) c = c.cwiseProduct(tint);
    float visibility = 1.0f;
    if (s.shadows && (flags & (SceneData::kShadows | SceneData::kSmallShadows))) {
        const Vec3f q = p + Vec3f(0.0f, 0.0f, 0.01f);
        visibility = large_visibility >= 0.0f ? large_visibility
                     : (flags & SceneData::kShadows) ? SunVisibilityFrom(s, s.shadow_grid, q, -1)
                                                     : 1.0f;
        if (visibility > 0.0f && (flags & SceneData::kSmallShadows)) {
            visibility = std::min(visibility, SunVisibilityFrom(s, s.small_shadow_grid, q, -1));
        }
        sun *= visibility;
    }
    Vec3f radiance = c.cwiseProduct(s.sky_light * bright + s.sun_light * sun);
    if (glare > 0.0f) radiance += (1.8f * visibility * glare_colour - radiance) * glare;
    return radiance;
}

// Radiance of a primitive's surface at p (world) with unit world normal n,
// viewed along unit d.
inline Vec3f ShadePrimitive(const SceneData& s, const RenderPrimitive& prim, const Vec3f& p,
                            const Vec3f& n, const Vec3f& d, float footprint_m, float dither) {
    const GroundTextures& tx = *s.textures;
    Vec3f albedo = prim.albedo;
    float wrap = 0.0f;  // soft terminator of rough, leafy surfaces
    const Texture& grass = tx.detail[static_cast<std::size_t>(GroundType::kGreenGrass)];
    const Texture& sand = tx.detail[static_cast<std::size_t>(GroundType::kSand)];
    switch (prim.material) {
        case Material::kFoliage: {
            // Leaf clumps: the grass texture, coarse, over a skewed projection.
            const float fp = std::max(footprint_m, 0.03f);
            const Vec3f c = grass.Sample(1.7f * (p.x() + 0.8f * p.z()),
                                         1.7f * (p.y() - 0.6f * p.z()), LevelFor(grass, fp, dither));
            const float rel = Relative(grass, c);
            albedo *= std::clamp(rel * rel, 0.25f, 2.0f);
            wrap = 0.35f;
            break;
        }
        case Material::kBark: {
            const Vec3f c = sand.Sample(4.0f * (p.x() + p.y()), 0.6f * p.z(),
                                        LevelFor(sand, footprint_m * 4.0f, dither));
            const float rel = Relative(sand, c);
            albedo *= std::clamp(rel * rel * rel, 0.4f, 1.6f);
            break;
        }
        case Material::kRock: {
            const Vec3f c = sand.Sample(3.0f * (p.x() + 0.7f * p.z()), 3.0f * (p.y() - 0.7f * p.z()),
                                        LevelFor(sand, footprint_m * 3.0f, dither));
            const float rel = Relative(sand, c);
            albedo *= std::clamp(rel * rel, 0.5f, 1.5f);
            break;
        }
        case Material::kConcrete: {
            const Vec3f c = sand.Sample(p.x() + p.y(), p.z(), LevelFor(sand, footprint_m, dither));
            albedo *= std::clamp(Relative(sand, c), 0.8f, 1.2f);
            break;
        }
        case Material::kWood: {
            // Grain along the local x axis.
            const Vec3f q = prim.ToLocal(p - prim.center);
            const Vec3f c = sand.Sample(0.3f * q.x(), 12.0f * (q.y() + q.z()),
                                        LevelFor(sand, footprint_m * 12.0f, dither));
            const float rel = Relative(sand, c);
            albedo *= std::clamp(rel * rel * rel, 0.6f, 1.4f);
            break;
        }
        default:
            break;
    }
    const float visibility = SunVisibility(s, p + 0.004f * n, static_cast<std::int64_t>(prim.object));
    const float c = n.dot(s.sun);
    const float lit = wrap > 0.0f ? std::max(0.0f, (c + wrap) / (1.0f + wrap)) : std::max(0.0f, c);
    Vec3f radiance = albedo.cwiseProduct(s.sky_light + s.sun_light * (lit * visibility));
    if (prim.material == Material::kGloss || prim.material == Material::kMetal) {
        const Vec3f h = (s.sun - d).normalized();
        const float nh = std::max(0.0f, n.dot(h));
        const float nh2 = nh * nh, nh4 = nh2 * nh2, nh8 = nh4 * nh4, nh16 = nh8 * nh8;
        const float strength = prim.material == Material::kGloss ? 90.0f : 40.0f;
        radiance += Vec3f::Constant(strength * nh16 * nh8 * visibility);
    }
    return radiance;
}

inline Vec3f Sky(const SceneData& s, const Vec3f& d) {
    const float e = std::max(0.0f, d.z());
    Vec3f c = s.sky_horizon + (s.sky_zenith - s.sky_horizon) * std::sqrt(e);
    const float cs = d.dot(s.sun);
    if (cs > 0.97f) {
        // The sun's glow and disc (about 0.5 degrees); both clip at any
        // exposure that shows the ground.
        const float glow = (cs - 0.97f) / 0.03f;
        c += Vec3f::Constant(400.0f * glow * glow * glow * glow);
        if (cs > 0.99996f) c += Vec3f::Constant(20000.0f);
    }
    return c;
}

}  // namespace forager::hal::sim::camera_internal

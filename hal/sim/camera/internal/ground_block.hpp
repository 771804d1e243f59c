#pragma once
// Four ground pixels of a row at once: the ground pass's blocks whose
// corners were interpolated, with their arithmetic on 4-lane vectors (SSE2,
// the x86-64 baseline). Bit for bit the scalar path's result, lane for lane:
// the same IEEE operations in the same order (packed SSE rounds like scalar
// SSE, and without -mfma nothing is contracted); the memory look-ups (node
// light, cell flags, texels, shadow casters) and the rare per-lane work
// (ground-type outlines, confuser patches, shadow tests) stay scalar, the
// last two through shading.hpp's own functions. A lane outside the terrain
// grid, with an object in front or without a finite hit is left for the
// caller's scalar path: the return value has a bit per lane written.

#include <emmintrin.h>

#include <algorithm>
#include <bit>
#include <utility>
#include <cstdint>
#include <cstring>
#include <limits>

#include "hal/sim/camera/internal/scene_data.hpp"
#include "hal/sim/camera/internal/shading.hpp"

namespace forager::hal::sim::camera_internal {

using V4f = float __attribute__((vector_size(16)));
using V4i = std::int32_t __attribute__((vector_size(16)));

inline V4f Load4(const float* p) {
    V4f v;
    std::memcpy(&v, p, sizeof(v));
    return v;
}

inline unsigned LaneBits(V4i mask) {
    return static_cast<unsigned>(_mm_movemask_ps(std::bit_cast<__m128>(mask)));
}

inline V4f Sqrt4(V4f x) { return std::bit_cast<V4f>(_mm_sqrt_ps(std::bit_cast<__m128>(x))); }

inline V4f ToFloat(V4i x) { return __builtin_convertvector(x, V4f); }
inline V4i ToInt(V4f x) { return __builtin_convertvector(x, V4i); }  // truncation, like a cast

// FastLog2 of each lane (shading.hpp), same steps.
inline V4f FastLog2x4(V4f x) {
    V4i bits;
    std::memcpy(&bits, &x, sizeof(bits));
    // The inputs are positive: the arithmetic shift is the logical one.
    const V4f exponent = __builtin_convertvector((bits >> 23) - 127, V4f);
    const V4i mantissa_bits = (bits & 0x007FFFFF) | 0x3F800000;
    V4f mantissa;
    std::memcpy(&mantissa, &mantissa_bits, sizeof(mantissa));
    return exponent + (mantissa - 1.0f);
}

// One block of four pixels along a row.
struct GroundBlockInput {
    const float* ray_x = nullptr;  // optical-frame unit rays of the four pixels
    const float* ray_y = nullptr;
    const float* ray_z = nullptr;
    const float* column_weight = nullptr;  // towards the block's right corners
    const float* dither = nullptr;
    const float* depth = nullptr;  // what the objects left (infinity: nothing)
    float q00 = 0.0f, q10 = 0.0f, q01 = 0.0f, q11 = 0.0f;  // corner 1 / (t r_z)
    float row_weight = 0.0f;  // towards the block's lower corners
    float block_visibility = -1.0f;  // large casters' sun visibility, or negative
};

namespace detail {

// Texture::TexelIndex of each lane as a row part plus a column part (the
// block's low bits and the rest are disjoint, so the sum is the index): a
// bilinear fetch needs two of each for its four texels. nq = n / 4 of the
// lane's level; (j / 4) nq stays below 2^16 for n <= 1024, so the 16-bit
// multiply is exact.
inline V4i TexelRow(V4i j, V4i nq) {
    const V4i row = std::bit_cast<V4i>(
        _mm_mullo_epi16(std::bit_cast<__m128i>(j >> 2), std::bit_cast<__m128i>(nq)));
    return (row << 4) + ((j & 3) << 2);
}
inline V4i TexelColumn(V4i i) { return ((i >> 2) << 4) + (i & 3); }
inline constexpr int kMaxTextureEdge = 1024;

// One texture level per lane: where its texels are and how to address them.
struct LaneLevels {
    const std::uint32_t* base = nullptr;
    V4i offset = {};  // of each lane's level from base, in texels
    V4f fixed_per_m = {}, scale = {}, bias = {};
    V4i nq = {}, mask = {};
};

}  // namespace detail

// The detail textures' levels as flat tables, so a lane's level is a few
// loads: entry type * kMaxLevels + level, levels past a texture's last
// repeating its last (Texture::Sample and Fetch clamp the same way).
struct GroundTextureTables {
    static constexpr int kMaxLevels = 16;
    const std::uint32_t* texels = nullptr;  // GroundTextures::detail_texels
    // Per entry, one 16-byte load: fixed_per_m, and the bits of the level
    // edge / 4, the mask and the level's offset into texels.
    alignas(16) float record[3 * kMaxLevels][4] = {};
    float scale[3] = {}, bias[3] = {}, texel_m[3] = {};
    bool one_scale = true, one_bias = true;  // the three textures' are equal ([0])
    detail::LaneLevels macro;  // level 0 of the macro texture on every lane
    bool usable = false;  // every detail texture has at most kMaxLevels levels

    explicit GroundTextureTables(const GroundTextures& tx) {
        if (tx.macro.levels.empty()) return;
        const Texture::Level& m = tx.macro.levels[0];
        macro.base = tx.macro.texels.data() + m.offset;
        macro.fixed_per_m = V4f{} + m.fixed_per_m;
        if (m.n > detail::kMaxTextureEdge) return;
        macro.nq = V4i{} + (m.n >> 2);
        macro.mask = V4i{} + m.mask;
        macro.scale = V4f{} + tx.macro.scale;
        macro.bias = V4f{} + tx.macro.bias;
        if (tx.detail_texels.size() > 0x7FFFFFFFu) return;
        texels = tx.detail_texels.data();
        usable = true;
        for (int type = 0; type < 3; ++type) {
            const Texture& t = tx.detail[static_cast<std::size_t>(type)];
            const int count = static_cast<int>(t.levels.size());
            if (count < 1 || count > kMaxLevels) {
                usable = false;
                return;
            }
            if (t.texels.size() + tx.detail_offset[static_cast<std::size_t>(type)] >
                tx.detail_texels.size()) {
                usable = false;
                return;
            }
            scale[type] = t.scale;
            bias[type] = t.bias;
            one_scale = one_scale && t.scale == scale[0];
            one_bias = one_bias && t.bias == bias[0];
            texel_m[type] = t.texel_m;
            for (int k = 0; k < kMaxLevels; ++k) {
                const Texture::Level& l =
                    t.levels[static_cast<std::size_t>(std::min(k, count - 1))];
                const int e = type * kMaxLevels + k;
                record[e][0] = l.fixed_per_m;
                if (l.n > detail::kMaxTextureEdge) {
                    usable = false;
                    return;
                }
                record[e][1] = std::bit_cast<float>(static_cast<std::int32_t>(l.n >> 2));
                record[e][2] = std::bit_cast<float>(l.mask);
                record[e][3] = std::bit_cast<float>(static_cast<std::int32_t>(
                    tx.detail_offset[static_cast<std::size_t>(type)] + l.offset));
            }
        }
    }
};

namespace detail {

// The lanes' levels: entry = type * kMaxLevels + level (already clamped).
inline void SetLanes(const GroundTextureTables& t, V4i type, V4i entry, LaneLevels* out) {
    __m128 r0 = _mm_load_ps(t.record[entry[0]]), r1 = _mm_load_ps(t.record[entry[1]]);
    __m128 r2 = _mm_load_ps(t.record[entry[2]]), r3 = _mm_load_ps(t.record[entry[3]]);
    _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
    out->fixed_per_m = std::bit_cast<V4f>(r0);
    out->nq = std::bit_cast<V4i>(r1);
    out->mask = std::bit_cast<V4i>(r2);
    out->offset = std::bit_cast<V4i>(r3);
    out->base = t.texels;
    out->scale = t.one_scale
                     ? V4f{} + t.scale[0]
                     : V4f{t.scale[type[0]], t.scale[type[1]], t.scale[type[2]], t.scale[type[3]]};
    out->bias = t.one_bias
                    ? V4f{} + t.bias[0]
                    : V4f{t.bias[type[0]], t.bias[type[1]], t.bias[type[2]], t.bias[type[3]]};
}

inline V4i LoadTexels(const LaneLevels& l, V4i index) {
    const V4i at = l.offset + index;
    return V4i{static_cast<std::int32_t>(l.base[at[0]]), static_cast<std::int32_t>(l.base[at[1]]),
               static_cast<std::int32_t>(l.base[at[2]]), static_cast<std::int32_t>(l.base[at[3]])};
}

// Texture::Fetch per lane.
inline void Fetch4(const LaneLevels& l, V4f x, V4f y, V4f* r, V4f* g, V4f* b) {
    const V4i i = (ToInt(x * l.fixed_per_m) >> 8) & l.mask;
    const V4i j = (ToInt(y * l.fixed_per_m) >> 8) & l.mask;
    const V4i w = LoadTexels(l, TexelRow(j, l.nq) + TexelColumn(i));
    *r = ToFloat(w & 0xFF) * l.scale + l.bias;
    *g = ToFloat((w >> 8) & 0xFF) * l.scale + l.bias;
    *b = ToFloat((w >> 16) & 0xFF) * l.scale + l.bias;
}

// Texture::Sample per lane. The scalar version lerps in integers; every
// intermediate here is an integer below 2^24, so the float lerps are exact
// and give the same numbers.
inline void Sample4(const LaneLevels& l, V4f x, V4f y, V4f* r, V4f* g, V4f* b) {
    const V4i uf = ToInt(x * l.fixed_per_m) - 128;
    const V4i vf = ToInt(y * l.fixed_per_m) - 128;
    const V4i i0 = (uf >> 8) & l.mask, j0 = (vf >> 8) & l.mask;
    const V4i i1 = (i0 + 1) & l.mask, j1 = (j0 + 1) & l.mask;
    const V4f wu = ToFloat(uf & 255), wv = ToFloat(vf & 255);
    const V4f iu = 256.0f - wu, iv = 256.0f - wv;
    const V4i row0 = TexelRow(j0, l.nq), row1 = TexelRow(j1, l.nq);
    const V4i column0 = TexelColumn(i0), column1 = TexelColumn(i1);
    const V4i a = LoadTexels(l, row0 + column0);
    const V4i bb = LoadTexels(l, row0 + column1);
    const V4i c = LoadTexels(l, row1 + column0);
    const V4i d = LoadTexels(l, row1 + column1);
    const V4f k = l.scale * (1.0f / 65536.0f);
    auto channel = [&](int shift) {
        const V4f top = ToFloat((a >> shift) & 0xFF) * iu + ToFloat((bb >> shift) & 0xFF) * wu;
        const V4f bot = ToFloat((c >> shift) & 0xFF) * iu + ToFloat((d >> shift) & 0xFF) * wu;
        return (top * iv + bot * wv) * k + l.bias;
    };
    *r = channel(0);
    *g = channel(8);
    *b = channel(16);
}

}  // namespace detail

// What every block of a frame shares, splatted across the lanes once.
struct GroundBlockFrame {
    V4f r[9];  // world-from-optical rotation, row-major
    V4f origin_x, origin_y, origin_z;
    V4f grid_x0, grid_y0, inv_cell;
    V4i nx, ny;
    V4f inv_f;
    V4f sky_light[3], sun_light[3], horizon[3];
    V4f inv_haze_m;

    GroundBlockFrame(const SceneData& s, const float* rotation, const Vec3f& origin, float f_inv) {
        for (int k = 0; k < 9; ++k) r[k] = V4f{} + rotation[k];
        origin_x = V4f{} + origin.x(), origin_y = V4f{} + origin.y(), origin_z = V4f{} + origin.z();
        grid_x0 = V4f{} + s.x0, grid_y0 = V4f{} + s.y0, inv_cell = V4f{} + s.inv_cell;
        nx = V4i{} + s.nx, ny = V4i{} + s.ny;
        inv_f = V4f{} + f_inv;
        for (int c = 0; c < 3; ++c) {
            sky_light[c] = V4f{} + s.sky_light[c];
            sun_light[c] = V4f{} + s.sun_light[c];
            horizon[c] = V4f{} + s.sky_horizon[c];
        }
        inv_haze_m = V4f{} + s.inv_haze_m;
    }
};

// Writes depth, ids and
// colour (3 floats a pixel) of the lanes it returns set. Inlined into the
// row loop: as a call, passing the block cost a sixth of its work.
[[gnu::always_inline]] inline unsigned ShadeGroundBlock4(
    const SceneData& s, const GroundTextureTables& tables, const GroundBlockFrame& f,
    const GroundBlockInput& in, float* depth, std::int32_t* ids, float* colour) {
    constexpr float kInf = std::numeric_limits<float>::infinity();
    const V4f rx = Load4(in.ray_x), ry = Load4(in.ray_y), rz = Load4(in.ray_z);
    const V4f dx = f.r[0] * rx + (f.r[1] * ry + f.r[2] * rz);
    const V4f dy = f.r[3] * rx + (f.r[4] * ry + f.r[5] * rz);
    const V4f dz = f.r[6] * rx + (f.r[7] * ry + f.r[8] * rz);
    const V4f wu = Load4(in.column_weight);
    const float a = in.q00, b = in.q10, c = in.q01, e = in.q11;
    const V4f top = a + (b - a) * wu;
    const V4f q = top + ((c + (e - c) * wu) - top) * in.row_weight;
    const V4f t = 1.0f / (q * rz);
    const V4f px = f.origin_x + t * dx, py = f.origin_y + t * dy, pz = f.origin_z + t * dz;

    // ShadeGround: cell and weights.
    const V4f uu = (px - f.grid_x0) * f.inv_cell;
    const V4f vv = (py - f.grid_y0) * f.inv_cell;
    const V4i ci = ToInt(uu), cj = ToInt(vv);
    const V4f fu = uu - ToFloat(ci);
    const V4f fv = vv - ToFloat(cj);
    const V4f depth_in = Load4(in.depth);
    const V4i valid = (ci >= 0) & (ci < f.nx) & (cj >= 0) & (cj < f.ny) & (depth_in == kInf) &
                      (t > 0.0f) & (t < kInf);
    if (LaneBits(valid) == 0) return 0;
    // Lanes that are not valid look at cell 0, harmlessly; they are not written.
    const V4i cell_i = valid & ci, cell_j = valid & cj;
    // Cell and node indices in float: exact for any grid below 2^24 cells.
    const V4i cell = ToInt(ToFloat(cell_j) * static_cast<float>(s.nx) + ToFloat(cell_i));
    const V4i node = cell + cell_j;  // j (nx + 1) + i
    const V4i flags = {s.cell_flags[static_cast<std::size_t>(cell[0])],
                       s.cell_flags[static_cast<std::size_t>(cell[1])],
                       s.cell_flags[static_cast<std::size_t>(cell[2])],
                       s.cell_flags[static_cast<std::size_t>(cell[3])]};
    const unsigned ok = LaneBits(valid);
    V4i type = {s.ground[static_cast<std::size_t>(cell[0])],
                s.ground[static_cast<std::size_t>(cell[1])],
                s.ground[static_cast<std::size_t>(cell[2])],
                s.ground[static_cast<std::size_t>(cell[3])]};
    // Node light: (brightness, sun term) of node i and i + 1 are four
    // consecutive floats; a transpose turns the lanes' rows into the terms.
    const std::size_t up = 2 * static_cast<std::size_t>(s.nx + 1);
    const float* nl = s.node_light.data();
    const std::size_t n0 = 2 * static_cast<std::size_t>(node[0]);
    const std::size_t n1 = 2 * static_cast<std::size_t>(node[1]);
    const std::size_t n2 = 2 * static_cast<std::size_t>(node[2]);
    const std::size_t n3 = 2 * static_cast<std::size_t>(node[3]);
    __m128 r0 = _mm_loadu_ps(nl + n0), r1 = _mm_loadu_ps(nl + n1);
    __m128 r2 = _mm_loadu_ps(nl + n2), r3 = _mm_loadu_ps(nl + n3);
    _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
    __m128 u0 = _mm_loadu_ps(nl + n0 + up), u1 = _mm_loadu_ps(nl + n1 + up);
    __m128 u2 = _mm_loadu_ps(nl + n2 + up), u3 = _mm_loadu_ps(nl + n3 + up);
    _MM_TRANSPOSE4_PS(u0, u1, u2, u3);
    const V4f l00 = std::bit_cast<V4f>(r0), m01 = std::bit_cast<V4f>(r1);
    const V4f l02 = std::bit_cast<V4f>(r2), m03 = std::bit_cast<V4f>(r3);
    const V4f l10 = std::bit_cast<V4f>(u0), m11 = std::bit_cast<V4f>(u1);
    const V4f l12 = std::bit_cast<V4f>(u2), m13 = std::bit_cast<V4f>(u3);
    const V4f b0 = l00 + (l02 - l00) * fu, b1 = l10 + (l12 - l10) * fu;
    const V4f s0 = m01 + (m03 - m01) * fu, s1 = m11 + (m13 - m11) * fu;
    const V4f bright = b0 + (b1 - b0) * fv;
    V4f sun = s0 + (s1 - s0) * fv;
    const V4f jitter = Load4(in.dither) - 0.5f;
    // Ground-type outlines (OutlineType's steps) and confuser patches (per
    // lane, by the scalar path's own function).
    const unsigned outline =
        LaneBits((flags & static_cast<int>(SceneData::kNearOtherGround)) != 0) & ok;
    if (outline != 0) {
        // OutlineType on the lanes.
        V4f mx, my, mz;
        detail::Sample4(tables.macro, px, py, &mx, &my, &mz);
        const std::size_t row = static_cast<std::size_t>(s.nx + 1);
        auto bilinear = [&](const std::vector<float>& share) {
            V4f h00, h10, h01, h11;
            for (int l = 0; l < 4; ++l) {
                const std::size_t n = static_cast<std::size_t>(node[l]);
                h00[l] = share[n], h10[l] = share[n + 1];
                h01[l] = share[n + row], h11[l] = share[n + row + 1];
            }
            const V4f lower = h00 + (h10 - h00) * fu;
            const V4f upper = h01 + (h11 - h01) * fu;
            return lower + (upper - lower) * fv;
        };
        const V4f sand_share = bilinear(s.node_sand), brown_share = bilinear(s.node_brown);
        const V4f sand = sand_share + kOutlineNoise * mx + 0.06f * jitter;
        const V4f brown = brown_share + kOutlineNoise * my - 0.06f * jitter;
        const V4f green = 1.0f - sand_share - brown_share;
        const V4i sand_wins = sand > green;
        const V4f best = sand_wins ? sand : green;
        V4i outline_type = sand_wins ? V4i{} + static_cast<int>(GroundType::kSand)
                                     : V4i{} + static_cast<int>(GroundType::kGreenGrass);
        outline_type = brown > best ? V4i{} + static_cast<int>(GroundType::kBrownGrass)
                                    : outline_type;
        type = ((flags & static_cast<int>(SceneData::kNearOtherGround)) != 0) ? outline_type : type;
    }
    const unsigned special = LaneBits((flags & static_cast<int>(SceneData::kPatches)) != 0) & ok;
    V4f tint_r = {1.0f, 1.0f, 1.0f, 1.0f}, tint_g = tint_r, tint_b = tint_r;
    V4f glare = {}, glare_r = {}, glare_g = {}, glare_b = {};
    V4i object = V4i{} - 1;
    const bool patches = (LaneBits((flags & static_cast<int>(SceneData::kPatches)) != 0) & ok) != 0;
    // The lanes' patch buckets: one for all (the usual case) runs
    // ApplyPatches' steps on the lanes, patch by patch.
    bool shared_bucket = special != 0;
    std::pair<const std::uint32_t*, const std::uint32_t*> bucket{nullptr, nullptr};
    for (int l = 0; l < 4 && shared_bucket; ++l) {
        if (!(special & (1u << l))) continue;
        const auto lane_bucket = s.patch_grid.At(px[l], py[l]);
        if (bucket.first == nullptr && bucket.second == nullptr) {
            bucket = lane_bucket;
        } else if (lane_bucket != bucket) {
            shared_bucket = false;
        }
    }
    if (shared_bucket) {
        const V4i lanes = ((flags & static_cast<int>(SceneData::kPatches)) != 0) & valid;
        for (const std::uint32_t* it = bucket.first; it != bucket.second; ++it) {
            const GroundPatch& patch = s.patches[*it];
            const V4f ex = px - patch.center.x(), ey = py - patch.center.y();
            const V4f rr = ex * ex + ey * ey;
            const float outer = patch.radius_m * kPatchEdge;
            const V4i inside = lanes & (rr < outer * outer);
            if (LaneBits(inside) == 0) continue;
            const V4f r = Sqrt4(rr);
            const V4f inv_r = r > 1e-6f ? 1.0f / r : V4f{};
            const V4f zr = ex * inv_r, zi = ey * inv_r;
            const V4f z2r = zr * zr - zi * zi, z2i = 2.0f * zr * zi;
            const V4f z3r = z2r * zr - z2i * zi, z3i = z2r * zi + z2i * zr;
            const V4f z5r = z3r * z2r - z3i * z2i, z5i = z3r * z2i + z3i * z2r;
            const V4f edge =
                patch.radius_m * (1.0f + patch.a3_re * z3r - patch.a3_im * z3i + patch.a5_re * z5r -
                                  patch.a5_im * z5i + 0.5f * (bright - 1.0f));
            const V4i id = V4i{} + static_cast<std::int32_t>(patch.object);
            if (patch.cls == ConfuserClass::kGlare) {
                // Smoothstep01, std::min and std::max as the scalar path has them.
                V4f x = 1.0f - r / edge;
                x = x < 0.0f ? V4f{} : (x > 1.0f ? V4f{} + 1.0f : x);
                const V4f w = x * x * (3.0f - 2.0f * x) * 1.6f;
                const V4i hit = inside & (w > 0.0f);
                const V4f capped = w < 1.0f ? w : V4f{} + 1.0f;
                glare = hit ? (glare < capped ? capped : glare) : glare;
                glare_r = hit ? V4f{} + patch.colour.x() : glare_r;
                glare_g = hit ? V4f{} + patch.colour.y() : glare_g;
                glare_b = hit ? V4f{} + patch.colour.z() : glare_b;
                object = hit ? id : object;
                continue;
            }
            const V4i hit = inside & !(r + 0.04f * patch.radius_m * jitter > edge);
            if (LaneBits(hit) == 0) continue;
            const GroundType patch_type =
                patch.cls == ConfuserClass::kSand ? GroundType::kSand : GroundType::kBrownGrass;
            const Texture& patch_texture =
                s.textures->detail[static_cast<std::size_t>(patch_type)];
            const Vec3f tint = patch.colour.cwiseQuotient(patch_texture.mean);
            type = hit ? V4i{} + static_cast<std::int32_t>(patch_type) : type;
            tint_r = hit ? V4f{} + tint.x() : tint_r;
            tint_g = hit ? V4f{} + tint.y() : tint_g;
            tint_b = hit ? V4f{} + tint.z() : tint_b;
            object = hit ? id : object;
        }
    } else if (special != 0) {
        for (int l = 0; l < 4; ++l) {
            if (!(special & (1u << l))) continue;
            const Vec3f p_l(px[l], py[l], pz[l]);
            std::size_t type_l = static_cast<std::size_t>(type[l]);
            Vec3f tint = Vec3f::Ones(), glare_colour = Vec3f::Zero();
            float glare_l = 0.0f;
            std::int32_t object_l = -1;
            ApplyPatches(s, p_l, bright[l], jitter[l], &type_l, &tint, &glare_l, &glare_colour,
                         &object_l);
            tint_r[l] = tint.x(), tint_g[l] = tint.y(), tint_b[l] = tint.z();
            glare[l] = glare_l;
            glare_r[l] = glare_colour.x(), glare_g[l] = glare_colour.y();
            glare_b[l] = glare_colour.z();
            object[l] = object_l;
            type[l] = static_cast<std::int32_t>(type_l);
        }
    }
    const V4f texel_m = {tables.texel_m[type[0]], tables.texel_m[type[1]],
                         tables.texel_m[type[2]], tables.texel_m[type[3]]};
    const V4f grazing = dz < -0.02f ? -dz : V4f{0.02f, 0.02f, 0.02f, 0.02f};
    const V4f lod = FastLog2x4(t * f.inv_f / texel_m) - 0.5f * FastLog2x4(grazing) + jitter;
    // Bilinear where a texel spans well over a pixel, nearest texels elsewhere.
    const V4i bilinear = lod < -0.8f;
    const unsigned bilinear_lanes = LaneBits(bilinear) & ok;
    V4f cr = {}, cg = {}, cb = {};
    const V4i first_entry = type * GroundTextureTables::kMaxLevels;
    if (bilinear_lanes != ok) {
        const V4i level = lod <= 0.0f ? V4i{} : ToInt(lod);
        const V4i last = V4i{} + (GroundTextureTables::kMaxLevels - 1);
        detail::LaneLevels levels;
        detail::SetLanes(tables, type, first_entry + (level > last ? last : level), &levels);
        detail::Fetch4(levels, px, py, &cr, &cg, &cb);
    }
    if (bilinear_lanes != 0) {
        detail::LaneLevels levels;
        detail::SetLanes(tables, type, first_entry, &levels);
        V4f sr, sg, sb;
        detail::Sample4(levels, px, py, &sr, &sg, &sb);
        cr = bilinear ? sr : cr;
        cg = bilinear ? sg : cg;
        cb = bilinear ? sb : cb;
    }
    if (patches) {
        // Times 1 where no patch tints: exact.
        cr *= tint_r;
        cg *= tint_g;
        cb *= tint_b;
    }
    V4f visibility = {1.0f, 1.0f, 1.0f, 1.0f};
    const unsigned shaded =
        s.shadows ? LaneBits((flags & (SceneData::kShadows | SceneData::kSmallShadows)) != 0) & ok
                  : 0u;
    const bool small =
        (LaneBits((flags & static_cast<int>(SceneData::kSmallShadows)) != 0) & shaded) != 0;
    if (shaded != 0 && in.block_visibility >= 0.0f && !small) {
        // The block's value on every lane whose cell a large caster can shade.
        const V4i lanes = (flags & (SceneData::kShadows | SceneData::kSmallShadows)) != 0;
        visibility = lanes ? V4f{} + in.block_visibility : visibility;
        sun *= visibility;
    } else if (shaded != 0) {
        for (int l = 0; l < 4; ++l) {
            if (!(shaded & (1u << l))) continue;
            const Vec3f q_l = Vec3f(px[l], py[l], pz[l]) + Vec3f(0.0f, 0.0f, 0.01f);
            float vis = in.block_visibility >= 0.0f ? in.block_visibility
                        : (flags[l] & SceneData::kShadows)
                            ? SunVisibilityFrom(s, s.shadow_grid, q_l, -1)
                            : 1.0f;
            if (vis > 0.0f && (flags[l] & SceneData::kSmallShadows)) {
                vis = std::min(vis, SunVisibilityFrom(s, s.small_shadow_grid, q_l, -1));
            }
            visibility[l] = vis;
        }
        // Multiplying by 1 where the scalar path does not multiply is exact.
        sun *= visibility;
    }
    V4f rad_r = cr * (f.sky_light[0] * bright + f.sun_light[0] * sun);
    V4f rad_g = cg * (f.sky_light[1] * bright + f.sun_light[1] * sun);
    V4f rad_b = cb * (f.sky_light[2] * bright + f.sun_light[2] * sun);
    if (patches) {
        const V4i sheen = glare > 0.0f;
        const V4f k_glare = 1.8f * visibility;
        rad_r = sheen ? rad_r + (k_glare * glare_r - rad_r) * glare : rad_r;
        rad_g = sheen ? rad_g + (k_glare * glare_g - rad_g) * glare : rad_g;
        rad_b = sheen ? rad_b + (k_glare * glare_b - rad_b) * glare : rad_b;
    }
    // SceneData::Haze.
    const V4f x = t * f.inv_haze_m;
    const V4f k = x / (1.0f + x);
    const V4i near = x < 0.01f;
    const V4f out_r = near ? rad_r : rad_r + (f.horizon[0] - rad_r) * k;
    const V4f out_g = near ? rad_g : rad_g + (f.horizon[1] - rad_g) * k;
    const V4f out_b = near ? rad_b : rad_b + (f.horizon[2] - rad_b) * k;
    if (ok == 0xF) {
        std::memcpy(depth, &t, sizeof(t));
        std::memcpy(ids, &object, sizeof(object));
        // Four RGB triples, interleaved.
        const V4f o0 = {out_r[0], out_g[0], out_b[0], out_r[1]};
        const V4f o1 = {out_g[1], out_b[1], out_r[2], out_g[2]};
        const V4f o2 = {out_b[2], out_r[3], out_g[3], out_b[3]};
        std::memcpy(colour, &o0, sizeof(o0));
        std::memcpy(colour + 4, &o1, sizeof(o1));
        std::memcpy(colour + 8, &o2, sizeof(o2));
        return ok;
    }
    for (int l = 0; l < 4; ++l) {
        if (!(ok & (1u << l))) continue;
        depth[l] = t[l];
        ids[l] = object[l];
        colour[3 * l + 0] = out_r[l];
        colour[3 * l + 1] = out_g[l];
        colour[3 * l + 2] = out_b[l];
    }
    return ok;
}

}  // namespace forager::hal::sim::camera_internal

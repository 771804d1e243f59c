// Procedural ground textures, baked once per scene from a seed. Grass is
// drawn the way it looks from a rover's camera height: thousands of short
// blade strokes in varied greens over darker ground showing through; sand is
// fine grain with pebbles and damp patches; patchy brown grass is straw
// strokes over soil with a few green blades. Every texture tiles (its noise
// lattices and strokes wrap) and is scaled so its mean is the ground type's
// base colour (PropertiesOf), which keeps the world's colour table the single
// source of what a surface looks like on average.

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <numbers>

#include "hal/sim/camera/internal/scene_data.hpp"
#include "hal/sim/world/random.hpp"

namespace forager::hal::sim::camera_internal {

namespace {

constexpr double kPi = std::numbers::pi;

struct Rgbd {
    double r = 0.0, g = 0.0, b = 0.0;
};

Rgbd Mix(const Rgbd& a, const Rgbd& b, double k) {
    return {a.r + (b.r - a.r) * k, a.g + (b.g - a.g) * k, a.b + (b.b - a.b) * k};
}

Rgbd Scale(const Rgbd& a, double k) { return {a.r * k, a.g * k, a.b * k}; }

int Wrap(long long i, int n) {
    const long long m = i % n;
    return static_cast<int>(m < 0 ? m + n : m);
}

// Value noise on a lattice that repeats every `period` cells; quintic fade; [-1, 1].
double PeriodicNoise(std::uint64_t seed, double x, double y, int period) {
    const double fx0 = std::floor(x), fy0 = std::floor(y);
    const double fx = x - fx0, fy = y - fy0;
    const int i0 = Wrap(static_cast<long long>(fx0), period);
    const int j0 = Wrap(static_cast<long long>(fy0), period);
    const int i1 = (i0 + 1) % period, j1 = (j0 + 1) % period;
    auto value = [&](int i, int j) {
        return 2.0 * UnitFromBits(HashDraw(seed, static_cast<std::uint64_t>(i),
                                           static_cast<std::uint64_t>(j))) -
               1.0;
    };
    const double ux = fx * fx * fx * (fx * (fx * 6.0 - 15.0) + 10.0);
    const double uy = fy * fy * fy * (fy * (fy * 6.0 - 15.0) + 10.0);
    const double a = value(i0, j0) + (value(i1, j0) - value(i0, j0)) * ux;
    const double b = value(i0, j1) + (value(i1, j1) - value(i0, j1)) * ux;
    return a + (b - a) * uy;
}

// Octaves of PeriodicNoise at (x, y) metres on a tile of tile_m, the first of
// wavelength_m; normalised to about [-1, 1].
double TileFractal(std::uint64_t seed, double x, double y, double tile_m, double wavelength_m,
                   int octaves) {
    double sum = 0.0, norm = 0.0, amplitude = 1.0, wavelength = wavelength_m;
    for (int k = 0; k < octaves; ++k) {
        const int period = std::max(1, static_cast<int>(std::lround(tile_m / wavelength)));
        const double scale = period / tile_m;
        sum += amplitude * PeriodicNoise(seed + 7919 * static_cast<std::uint64_t>(k), x * scale,
                                         y * scale, period);
        norm += amplitude;
        amplitude *= 0.5;
        wavelength *= 0.5;
    }
    return sum / norm;
}

// An RGB image of n x n texels that strokes and dots are drawn into, wrapping.
class Canvas {
  public:
    explicit Canvas(int n) : n_(n), px_(static_cast<std::size_t>(n) * n) {}
    int n() const { return n_; }
    Rgbd& At(int i, int j) { return px_[static_cast<std::size_t>(Wrap(j, n_)) * n_ + Wrap(i, n_)]; }
    void Blend(int i, int j, const Rgbd& c, double alpha) {
        Rgbd& p = At(i, j);
        p = Mix(p, c, alpha);
    }
    // A tapered stroke from (x, y) texels along `angle`, colour from root to tip.
    void Stroke(double x, double y, double angle, double length, double width, const Rgbd& root,
                const Rgbd& tip, double alpha) {
        const double c = std::cos(angle), s = std::sin(angle);
        const int steps = std::max(2, static_cast<int>(std::ceil(length * 1.5)));
        for (int k = 0; k <= steps; ++k) {
            const double f = static_cast<double>(k) / steps;
            const double w = width * (1.0 - 0.7 * f);  // blades taper to the tip
            const double px = x + c * length * f, py = y + s * length * f;
            const Rgbd col = Mix(root, tip, f);
            const int half = static_cast<int>(std::ceil(w * 0.5));
            for (int o = -half; o <= half; ++o) {
                const double ox = px - s * o, oy = py + c * o;
                const double cover = std::clamp(w * 0.5 + 0.5 - std::abs(double(o)), 0.0, 1.0);
                Blend(static_cast<int>(std::floor(ox)), static_cast<int>(std::floor(oy)), col,
                      alpha * cover);
            }
        }
    }
    void Dot(double x, double y, double radius, const Rgbd& col, double alpha) {
        const int r = static_cast<int>(std::ceil(radius));
        for (int dj = -r; dj <= r; ++dj) {
            for (int di = -r; di <= r; ++di) {
                const double d = std::hypot(double(di), double(dj));
                const double cover = std::clamp(radius + 0.5 - d, 0.0, 1.0);
                if (cover > 0.0) {
                    Blend(static_cast<int>(std::floor(x)) + di, static_cast<int>(std::floor(y)) + dj,
                          col, alpha * cover);
                }
            }
        }
    }
    // Into a texture's level 0, scaled channel-wise so the mean is `mean`.
    void ToTexture(const Rgb& mean, float texel_m, Texture* t) const {
        double sr = 0.0, sg = 0.0, sb = 0.0;
        for (const Rgbd& p : px_) {
            sr += p.r;
            sg += p.g;
            sb += p.b;
        }
        const double count = static_cast<double>(px_.size());
        const double kr = mean.r / std::max(1e-6, sr / count);
        const double kg = mean.g / std::max(1e-6, sg / count);
        const double kb = mean.b / std::max(1e-6, sb / count);
        t->size = n_;
        t->texel_m = texel_m;
        // Bytes cover 0..320 DN (glints above white), 1.25 DN a step.
        t->scale = 1.25f;
        t->bias = 0.0f;
        std::vector<float> rgb(3 * px_.size());
        for (std::size_t k = 0; k < px_.size(); ++k) {
            rgb[3 * k + 0] = static_cast<float>(px_[k].r * kr);
            rgb[3 * k + 1] = static_cast<float>(px_[k].g * kg);
            rgb[3 * k + 2] = static_cast<float>(px_[k].b * kb);
        }
        PackTexture(rgb, t);
    }

  private:
    int n_;
    std::vector<Rgbd> px_;
};

constexpr int kDetailSize = 512;
constexpr float kDetailTexel_m = 0.004f;  // 2.048 m tile
constexpr int kMacroSize = 256;
constexpr float kMacroTexel_m = 0.25f;  // 64 m tile

void BakeGreenGrass(std::uint64_t seed, Texture* t) {
    const int n = kDetailSize;
    const double tile = n * double(kDetailTexel_m);
    Canvas canvas(n);
    const Rgbd under{32, 52, 22};  // shaded lower layer between the blades
    for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
            const double x = (i + 0.5) * kDetailTexel_m, y = (j + 0.5) * kDetailTexel_m;
            const double v = TileFractal(seed + 1, x, y, tile, 0.08, 3);
            canvas.At(i, j) = Scale(under, 1.0 + 0.35 * v);
        }
    }
    const Rgbd dark{42, 86, 28}, mid{72, 130, 44}, light{112, 150, 56}, straw{150, 150, 80};
    Rng rng(seed + 2);
    const int strokes = 42000;
    for (int k = 0; k < strokes; ++k) {
        const double x = rng.Uniform(0.0, n), y = rng.Uniform(0.0, n);
        // Clumps: a slow field decides how lush and how yellow the blades are.
        const double clump = TileFractal(seed + 3, x * kDetailTexel_m, y * kDetailTexel_m, tile,
                                         0.25, 2);
        double hue = rng.Uniform() + 0.35 * clump;
        Rgbd col = hue < 0.35 ? Mix(dark, mid, hue / 0.35) : Mix(mid, light, (hue - 0.35) / 0.65);
        if (rng.Chance(0.03)) col = straw;
        const double length = rng.Uniform(6.0, 22.0);
        const double width = rng.Chance(0.3) ? 2.0 : 1.2;
        canvas.Stroke(x, y, rng.Uniform(-kPi, kPi), length, width, Scale(col, 0.55),
                      Scale(col, 1.12), 0.92);
    }
    canvas.ToTexture(PropertiesOf(Surface::kGreenGrass).colour, kDetailTexel_m, t);
}

void BakeSand(std::uint64_t seed, Texture* t) {
    const int n = kDetailSize;
    const double tile = n * double(kDetailTexel_m);
    Canvas canvas(n);
    const Rgbd base{205, 185, 140};
    for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
            const double x = (i + 0.5) * kDetailTexel_m, y = (j + 0.5) * kDetailTexel_m;
            const double grain =
                2.0 * UnitFromBits(HashDraw(seed + 11, static_cast<std::uint64_t>(i),
                                            static_cast<std::uint64_t>(j))) -
                1.0;
            const double small = TileFractal(seed + 12, x, y, tile, 0.03, 2);
            const double damp = TileFractal(seed + 13, x, y, tile, 0.5, 3);
            Rgbd c = Scale(base, 1.0 + 0.07 * grain + 0.05 * small + 0.06 * damp);
            // Damp sand is darker and a little more saturated.
            if (damp < -0.3) c = Mix(c, Rgbd{175, 150, 105}, std::min(1.0, (-0.3 - damp) * 2.0));
            canvas.At(i, j) = c;
        }
    }
    Rng rng(seed + 14);
    for (int k = 0; k < 900; ++k) {
        const double shade = rng.Uniform();
        const Rgbd pebble = shade < 0.5 ? Mix(Rgbd{110, 100, 85}, Rgbd{160, 145, 120}, shade * 2)
                                        : Mix(Rgbd{215, 205, 185}, Rgbd{235, 225, 205}, shade - 0.5);
        canvas.Dot(rng.Uniform(0.0, n), rng.Uniform(0.0, n), rng.Uniform(0.4, 2.2), pebble, 0.9);
    }
    canvas.ToTexture(PropertiesOf(Surface::kSand).colour, kDetailTexel_m, t);
}

void BakeBrownGrass(std::uint64_t seed, Texture* t) {
    const int n = kDetailSize;
    const double tile = n * double(kDetailTexel_m);
    Canvas canvas(n);
    const Rgbd soil{105, 85, 58};
    for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
            const double x = (i + 0.5) * kDetailTexel_m, y = (j + 0.5) * kDetailTexel_m;
            const double v = TileFractal(seed + 21, x, y, tile, 0.06, 3);
            canvas.At(i, j) = Scale(soil, 1.0 + 0.25 * v);
        }
    }
    const Rgbd straw_dark{125, 100, 60}, straw{170, 145, 88}, straw_light{200, 178, 118};
    const Rgbd green{88, 112, 52};
    Rng rng(seed + 22);
    for (int k = 0; k < 30000; ++k) {
        const double x = rng.Uniform(0.0, n), y = rng.Uniform(0.0, n);
        const double h = rng.Uniform();
        Rgbd col = h < 0.5 ? Mix(straw_dark, straw, h * 2.0) : Mix(straw, straw_light, h - 0.5);
        if (rng.Chance(0.1)) col = green;
        const double length = rng.Uniform(8.0, 30.0);
        canvas.Stroke(x, y, rng.Uniform(-kPi, kPi), length, rng.Chance(0.3) ? 2.0 : 1.2,
                      Scale(col, 0.7), Scale(col, 1.1), 0.9);
    }
    canvas.ToTexture(PropertiesOf(Surface::kBrownGrass).colour, kDetailTexel_m, t);
}

void BakeMacro(std::uint64_t seed, Texture* t) {
    const int n = kMacroSize;
    const double tile = n * double(kMacroTexel_m);
    t->size = n;
    t->texel_m = kMacroTexel_m;
    t->scale = 2.0f / 255.0f;  // bytes to [-1, 1]
    t->bias = -1.0f;
    std::vector<float> v(static_cast<std::size_t>(3) * n * n);
    for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
            const double x = (i + 0.5) * kMacroTexel_m, y = (j + 0.5) * kMacroTexel_m;
            float* p = v.data() + 3 * (static_cast<std::size_t>(j) * n + i);
            p[0] = static_cast<float>(TileFractal(seed + 31, x, y, tile, 1.6, 3));
            p[1] = static_cast<float>(TileFractal(seed + 32, x, y, tile, 1.6, 3));
            p[2] = static_cast<float>(TileFractal(seed + 33, x, y, tile, 1.6, 3));
        }
    }
    PackTexture(v, t);
}

}  // namespace

void PackTexture(const std::vector<float>& rgb, Texture* t) {
    int count = 1;
    for (int n = t->size; n > 4; n >>= 1) ++count;
    t->levels.assign(static_cast<std::size_t>(count), {});
    std::size_t total = 0;
    for (int k = 0; k < count; ++k) {
        Texture::Level& l = t->levels[static_cast<std::size_t>(k)];
        l.n = t->size >> k;
        l.mask = l.n - 1;
        l.fixed_per_m = 256.0f / (t->texel_m * static_cast<float>(1 << k));
        l.offset = total;
        total += static_cast<std::size_t>(l.n) * static_cast<std::size_t>(l.n);
    }
    t->texels.assign(total, 0u);
    // Average in floats level by level, quantise each level once.
    std::vector<float> level = rgb;
    const float inv_scale = 1.0f / t->scale;
    for (int k = 0; k < count; ++k) {
        const Texture::Level& l = t->levels[static_cast<std::size_t>(k)];
        const int n = l.n;
        if (k > 0) {
            std::vector<float> next(static_cast<std::size_t>(3) * n * n);
            const int m = 2 * n;
            for (int j = 0; j < n; ++j) {
                for (int i = 0; i < n; ++i) {
                    for (int c = 0; c < 3; ++c) {
                        auto at = [&](int ii, int jj) {
                            return level[3 * (static_cast<std::size_t>(jj) * m + ii) + c];
                        };
                        next[3 * (static_cast<std::size_t>(j) * n + i) + c] =
                            0.25f * (at(2 * i, 2 * j) + at(2 * i + 1, 2 * j) + at(2 * i, 2 * j + 1) +
                                     at(2 * i + 1, 2 * j + 1));
                    }
                }
            }
            level = std::move(next);
        }
        Vec3f sum = Vec3f::Zero();
        for (int j = 0; j < n; ++j) {
            for (int i = 0; i < n; ++i) {
                std::uint32_t word = 0;
                for (int c = 0; c < 3; ++c) {
                    const float value = level[3 * (static_cast<std::size_t>(j) * n + i) + c];
                    sum[c] += value;
                    const float q = std::clamp(std::round((value - t->bias) * inv_scale), 0.0f, 255.0f);
                    word |= static_cast<std::uint32_t>(q) << (8 * c);
                }
                t->texels[l.offset + Texture::TexelIndex(i, j, n)] = word;
            }
        }
        if (k == 0) t->mean = sum / static_cast<float>(n * n);
    }
}

GroundTextures BakeGroundTextures(std::uint64_t seed) {
    GroundTextures out;
    const std::uint64_t s = SplitMix64(seed ^ 0x7E47u);
    BakeGreenGrass(s + 100, &out.detail[static_cast<std::size_t>(GroundType::kGreenGrass)]);
    BakeSand(s + 200, &out.detail[static_cast<std::size_t>(GroundType::kSand)]);
    BakeBrownGrass(s + 300, &out.detail[static_cast<std::size_t>(GroundType::kBrownGrass)]);
    BakeMacro(s + 400, &out.macro);
    for (std::size_t k = 0; k < out.detail.size(); ++k) {
        out.detail_offset[k] = out.detail_texels.size();
        out.detail_texels.insert(out.detail_texels.end(), out.detail[k].texels.begin(),
                                 out.detail[k].texels.end());
    }
    return out;
}

std::shared_ptr<const GroundTextures> SharedGroundTextures(std::uint64_t seed) {
    // Baking takes a good fraction of a second; every scene of a process
    // (three cameras, many test worlds, data-set worlds) shares one bake per seed.
    static std::mutex mutex;
    static std::map<std::uint64_t, std::shared_ptr<const GroundTextures>> cache;
    const std::lock_guard<std::mutex> lock(mutex);
    auto& entry = cache[seed];
    if (!entry) entry = std::make_shared<const GroundTextures>(BakeGroundTextures(seed));
    return entry;
}

}  // namespace forager::hal::sim::camera_internal

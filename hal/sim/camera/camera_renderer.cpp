#include "hal/sim/camera/camera_renderer.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

#include "hal/sim/camera/internal/ground_block.hpp"
#include "hal/sim/camera/internal/row_pool.hpp"
#include "hal/sim/camera/internal/scene_data.hpp"
#include "hal/sim/camera/internal/shading.hpp"
#include "hal/sim/world/random.hpp"

namespace forager::hal::sim {

using camera_internal::RenderPrimitive;
using camera_internal::SceneData;
using camera_internal::Sqrt4;
using camera_internal::ToFloat;
using camera_internal::ToInt;
using camera_internal::V4f;
using camera_internal::V4i;
using camera_internal::Vec3f;

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNear_m = 0.02f;
constexpr float kMarchFraction = 0.03f;  // terrain march step as a share of the distance
constexpr float kMarchMinStep_m = 0.02f;
constexpr int kNodeStep = 4;              // pixels between exactly marched ground hits
constexpr float kNodeDepthRatio = 1.25f;  // corner depths this far apart: march every pixel

// Pixel coordinate of node k along an axis of n pixels (the last node on the last pixel).
int NodePos(int k, int n) { return std::min(k * kNodeStep, n - 1); }

// Optical frame (z forward, x right, y down) in the camera body frame (x forward, y left, z up).
Eigen::Matrix3d BodyFromOptical() {
    Eigen::Matrix3d r;
    r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    return r;
}

std::uint64_t NameStream(const std::string& name) {
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a
    for (const char c : name) {
        h ^= static_cast<unsigned char>(c);
        h *= 1099511628211ull;
    }
    return h;
}

// Standard normal-ish from 64 random bits: the sum of four 16-bit uniforms
// (Irwin-Hall), ample for sensor noise and branch-free.
inline float GaussianFrom(std::uint64_t bits) {
    const std::uint32_t s = static_cast<std::uint32_t>(bits & 0xFFFF) +
                            static_cast<std::uint32_t>((bits >> 16) & 0xFFFF) +
                            static_cast<std::uint32_t>((bits >> 32) & 0xFFFF) +
                            static_cast<std::uint32_t>(bits >> 48);
    return (static_cast<float>(s) - 131070.0f) * (1.0f / 37837.2f);
}

// The sum of GaussianFrom's four 16-bit uniforms.
inline std::int32_t NoiseSum(std::uint64_t bits) {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(bits & 0xFFFF) +
                                     static_cast<std::uint32_t>((bits >> 16) & 0xFFFF) +
                                     static_cast<std::uint32_t>((bits >> 32) & 0xFFFF) +
                                     static_cast<std::uint32_t>(bits >> 48));
}

// Quantise of each lane, the four bytes in lane order.
inline std::uint32_t Quantise4(V4f v) {
    const V4i rounded = ToInt(v + 0.5f);
    const V4i q = v > 0.0f ? (v >= 254.5f ? V4i{} + 255 : rounded) : V4i{};
    const __m128i words = std::bit_cast<__m128i>(q);
    const __m128i shorts = _mm_packs_epi32(words, words);
    return static_cast<std::uint32_t>(_mm_cvtsi128_si32(_mm_packus_epi16(shorts, shorts)));
}

inline std::uint8_t Quantise(float v) {
    if (!(v > 0.0f)) return 0;
    if (v >= 254.5f) return 255;
    return static_cast<std::uint8_t>(v + 0.5f);
}

// First terrain crossing of the ray origin + t d after t_start (a point
// believed to lie before it); false when none before t_max. Steps are the
// larger of a share of the distance and the step the terrain's slope bound
// allows without passing through a ridge; the crossing inside the
// bracketing step is interpolated linearly (exact on planar ground; the step
// is a few centimetres where the terrain is near, so the error is far below
// a pixel).
bool MarchTerrain(const SceneData& s, const Vec3f& o, const Vec3f& d, float dh, float t_start,
                  float t_max, float* t_hit) {
    auto above = [&](float t) { return o.z() + t * d.z() - s.Height(o.x() + t * d.x(), o.y() + t * d.y()); };
    float ta = t_start;
    float fa = above(ta);
    for (int k = 0; k < 12 && fa < 0.0f && ta > kNear_m; ++k) {
        ta *= 0.5f;
        fa = above(ta);
    }
    if (fa < 0.0f) {
        *t_hit = ta;
        return true;
    }
    const float fall = std::max(0.0f, -d.z()) + s.max_gradient * dh;
    const float inv_fall = fall > 1e-6f ? 1.0f / fall : 0.0f;
    while (ta < t_max) {
        if (d.z() >= 0.0f && o.z() + ta * d.z() > s.h_max) return false;
        float step = std::max(kMarchMinStep_m, kMarchFraction * ta);
        step = std::max(step, fa * inv_fall);
        const float tb = std::min(ta + step, t_max);
        const float fb = above(tb);
        if (fb < 0.0f) {
            *t_hit = ta + (tb - ta) * fa / (fa - fb);
            return true;
        }
        ta = tb;
        fa = fb;
    }
    return false;
}

}  // namespace

// ------------------------------------------------------------------ scene

CameraScene::CameraScene(const World& world, const CameraSceneOptions& options)
    : data_(std::make_unique<camera_internal::SceneData>()) {
    const std::uint64_t seed =
        options.texture_seed != 0 ? options.texture_seed : SplitMix64(world.config().seed + 0xCA3u);
    camera_internal::BuildScene(world, seed, options.ambient_fraction, options.haze_distance_m,
                                options.shadows, options.object_colours, data_.get());
}

CameraScene::~CameraScene() = default;

const World& CameraScene::world() const { return *data_->world; }

void CameraScene::SetObjectHidden(std::uint32_t object, bool hidden) {
    const std::unique_lock<std::shared_mutex> lock(mutex_);
    bool changed = false;
    for (camera_internal::RenderPrimitive& p : data_->primitives) {
        if (p.object == object && p.hidden != hidden) {
            p.hidden = hidden;
            changed = true;
        }
    }
    if (changed) version_.fetch_add(1, std::memory_order_acq_rel);
}

// --------------------------------------------------------------- renderer

namespace {
// Rows of an image in parallel on the simulated cameras' own pool. Every
// pixel's value depends only on its own inputs (noise is hashed from the
// pixel index), so the bytes are the same whatever the split.
template <typename RowBody>
void ForRows(int rows, RowBody&& body) {
    const std::function<void(int)> each = [&](int v) { body(v); };
    camera_internal::RowPool::Shared().For(rows, each);
}
}  // namespace

CameraRenderer::CameraRenderer(std::shared_ptr<const CameraScene> scene, const SimCameraSpec& spec,
                               const CameraRenderOptions& options)
    : scene_(std::move(scene)), spec_(spec), options_(options), camera_stream_(NameStream(spec.device)) {}

CameraRenderer::~CameraRenderer() = default;

Eigen::Isometry3d CameraRenderer::WorldFromCamera(const Eigen::Isometry3d& world_from_base) const {
    Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();
    base_from_camera.linear() =
        RotationFromRpy(spec_.mount.roll_rad, spec_.mount.pitch_rad, spec_.mount.yaw_rad);
    base_from_camera.translation() = Eigen::Vector3d(spec_.mount.x_m, spec_.mount.y_m, spec_.mount.z_m);
    return world_from_base * base_from_camera;
}

bool CameraRenderer::Project(const Eigen::Isometry3d& world_from_camera,
                             const Eigen::Vector3d& point_world, Eigen::Vector2d* pixel) const {
    const Eigen::Vector3d body = world_from_camera.inverse() * point_world;
    const Eigen::Vector3d optical = BodyFromOptical().transpose() * body;
    if (optical.z() <= 1e-9) return false;
    *pixel = Eigen::Vector2d(spec_.focal_length_px * optical.x() / optical.z() + spec_.principal_x_px,
                             spec_.focal_length_px * optical.y() / optical.z() + spec_.principal_y_px);
    return true;
}

bool CameraRenderer::Render(const Eigen::Isometry3d& world_from_base, CameraFrame* frame,
                            FrameTruth* truth) {
    return RenderFromCamera(WorldFromCamera(world_from_base), frame, truth);
}

bool CameraRenderer::RenderFromCamera(const Eigen::Isometry3d& world_from_camera,
                                      CameraFrame* frame, FrameTruth* truth) {
    if (frame->width < 2 || frame->height < 2) return false;
    const std::size_t bpp = BytesPerPixel(frame->format);
    const std::size_t row_bytes = static_cast<std::size_t>(frame->width) * bpp;
    if (bpp == 0 || frame->stride < row_bytes ||
        frame->pixels.size() < frame->stride * static_cast<std::size_t>(frame->height - 1) + row_bytes) {
        return false;
    }
    if (frame->format == PixelFormat::kYuv422 && frame->width % 2 != 0) return false;
    if (!world_from_camera.matrix().allFinite()) return false;
    const auto scene_lock = scene_->LockForRendering();
    rendered_scene_version_ = scene_->version();
    if (frame->width != width_ || frame->height != height_) {
        width_ = frame->width;
        height_ = frame->height;
        const std::size_t n = static_cast<std::size_t>(width_) * height_;
        rays_.resize(3 * n);
        ray_x_.resize(n);
        ray_y_.resize(n);
        ray_z_.resize(n);
        dither_.resize(n);
        depth_.resize(n);
        ids_.resize(n);
        colour_.resize(3 * n);
        node_cols_ = (width_ - 1 + kNodeStep - 1) / kNodeStep + 1;
        node_rows_ = (height_ - 1 + kNodeStep - 1) / kNodeStep + 1;
        node_q_.resize(static_cast<std::size_t>(node_cols_) * node_rows_);
        node_sun_.resize(node_q_.size());
        column_weight_.resize(static_cast<std::size_t>(width_));
        for (int u = 0; u < width_; ++u) {
            const int ku = std::min(u / kNodeStep, node_cols_ - 2);
            const int u0 = NodePos(ku, width_), u1 = NodePos(ku + 1, width_);
            column_weight_[static_cast<std::size_t>(u)] =
                static_cast<float>(u - u0) / static_cast<float>(u1 - u0);
        }
        const double f = spec_.focal_length_px;
        for (int v = 0; v < height_; ++v) {
            for (int u = 0; u < width_; ++u) {
                const std::size_t i = static_cast<std::size_t>(v) * width_ + u;
                const Eigen::Vector3d r =
                    Eigen::Vector3d((u - spec_.principal_x_px) / f, (v - spec_.principal_y_px) / f, 1.0)
                        .normalized();
                rays_[3 * i + 0] = static_cast<float>(r.x());
                rays_[3 * i + 1] = static_cast<float>(r.y());
                rays_[3 * i + 2] = static_cast<float>(r.z());
                ray_x_[i] = rays_[3 * i + 0];
                ray_y_[i] = rays_[3 * i + 1];
                ray_z_[i] = rays_[3 * i + 2];
                dither_[i] = static_cast<float>(UnitFromBits(HashDraw(0xD17E5u, camera_stream_, i)));
            }
        }
    }
    const Eigen::Matrix3d r_wo = world_from_camera.linear() * BodyFromOptical();
    const Eigen::Matrix3f r = r_wo.cast<float>();
    const Vec3f origin = world_from_camera.translation().cast<float>();
    {
        // std::fill went element by element here.
        const V4f far = V4f{} + kInf;
        const std::size_t n = depth_.size();
        std::size_t i = 0;
        for (; i + 4 <= n; i += 4) std::memcpy(depth_.data() + i, &far, sizeof(far));
        for (; i < n; ++i) depth_[i] = kInf;
    }
    std::fill(ids_.begin(), ids_.end(), -1);
    RenderObjects(r, origin);
    RenderGroundAndSky(r, origin);
    WriteSensor(frame);
    if (truth != nullptr) {
        truth->time = frame->time;
        truth->world_from_optical = Eigen::Isometry3d::Identity();
        truth->world_from_optical.linear() = r_wo;
        truth->world_from_optical.translation() = world_from_camera.translation();
        CollectTruth(origin, truth);
    }
    return true;
}

void CameraRenderer::RenderObjects(const Eigen::Matrix3f& r, const Vec3f& origin) {
    const SceneData& s = scene_->data();
    const float f = static_cast<float>(spec_.focal_length_px);
    const float cx = static_cast<float>(spec_.principal_x_px);
    const float cy = static_cast<float>(spec_.principal_y_px);
    const float inv_f = 1.0f / f;
    // Frustum side planes in the optical frame (inward normals), through the image edges.
    const float xl = (-0.5f - cx) * inv_f, xr = (static_cast<float>(width_) - 0.5f - cx) * inv_f;
    const float yt = (-0.5f - cy) * inv_f, yb = (static_cast<float>(height_) - 0.5f - cy) * inv_f;
    const Vec3f planes[4] = {Vec3f(1.0f, 0.0f, -xl).normalized(), Vec3f(-1.0f, 0.0f, xr).normalized(),
                             Vec3f(0.0f, 1.0f, -yt).normalized(), Vec3f(0.0f, -1.0f, yb).normalized()};
    const Eigen::Matrix3f rt = r.transpose();
    // The pixels of row v whose rays can meet the bounding sphere (centre c
    // in the optical frame, radius bound): the rays of a row span the plane
    // through the camera with normal (0, -1, yn), yn = (v - cy) / f; the
    // sphere cuts it in a disc, seen from the camera within an angle either
    // side of the disc centre's direction. Narrows [*u_min, *u_max] to those
    // columns, with a pixel to spare for rounding; false when none. A big
    // primitive's screen box (a tree's crown, any primitive reaching behind
    // the camera, whose box is the whole image) is mostly empty, and a ray
    // test per pixel of it was a good part of a frame.
    const double fd = spec_.focal_length_px, cxd = spec_.principal_x_px;
    auto row_span_of_sphere = [&](const Vec3f& cf, float bound, double yn, int* u_min, int* u_max) {
        const Eigen::Vector3d cc = cf.cast<double>();
        const double big_r = 1.001 * static_cast<double>(bound) + 1e-4;
        if (cc.squaredNorm() <= big_r * big_r) return true;  // the camera inside: keep the box
        const double l = std::sqrt(1.0 + yn * yn);
        const double dist = (yn * cc.z() - cc.y()) / l;
        if (std::abs(dist) >= big_r) return false;
        const double rho = std::sqrt(big_r * big_r - dist * dist);
        const double x = cc.x(), w = (yn * cc.y() + cc.z()) / l;  // disc centre in the plane
        const double dd = std::sqrt(x * x + w * w);
        if (dd <= rho) return true;
        const double centre = std::atan2(x, w), half = std::asin(rho / dd);
        const double lo = centre - half, hi = centre + half;
        constexpr double kQuarter = 0.5 * 3.14159265358979323846;
        if (lo >= kQuarter || hi <= -kQuarter) return false;
        if (lo > -kQuarter) {
            const double u = fd * l * std::tan(lo) + cxd - 1.0;
            if (u > static_cast<double>(*u_max)) return false;
            if (u > static_cast<double>(*u_min)) *u_min = static_cast<int>(std::floor(u));
        }
        if (hi < kQuarter) {
            const double u = fd * l * std::tan(hi) + cxd + 1.0;
            if (u < static_cast<double>(*u_min)) return false;
            if (u < static_cast<double>(*u_max)) *u_max = static_cast<int>(std::ceil(u));
        }
        return *u_min <= *u_max;
    };
    for (const RenderPrimitive& p : s.primitives) {
        if (p.hidden) continue;
        const Vec3f c = rt * (p.center - origin);
        const float radius = p.bound_radius;
        if (c.z() + radius < kNear_m) continue;
        bool outside = false;
        for (const Vec3f& n : planes) outside = outside || n.dot(c) < -radius;
        if (outside) continue;
        // Screen box: the projected corners of the oriented box, or the
        // whole image when the primitive reaches behind the camera.
        int u0 = 0, v0 = 0, u1 = width_ - 1, v1 = height_ - 1;
        bool clipped = false;
        float umin = kInf, vmin = kInf, umax = -kInf, vmax = -kInf;
        for (int k = 0; k < 8 && !clipped; ++k) {
            const Vec3f corner((k & 1 ? 1.0f : -1.0f) * p.half.x(), (k & 2 ? 1.0f : -1.0f) * p.half.y(),
                               (k & 4 ? 1.0f : -1.0f) * p.half.z());
            const Vec3f q = rt * (p.center + p.ToWorld(corner) - origin);
            if (q.z() < kNear_m) {
                clipped = true;
                break;
            }
            const float u = f * q.x() / q.z() + cx, v = f * q.y() / q.z() + cy;
            umin = std::min(umin, u);
            umax = std::max(umax, u);
            vmin = std::min(vmin, v);
            vmax = std::max(vmax, v);
        }
        if (!clipped) {
            if (umax < -0.5f || vmax < -0.5f || umin > static_cast<float>(width_) - 0.5f ||
                vmin > static_cast<float>(height_) - 0.5f) {
                continue;
            }
            // Clamped in float first: a corner just in front of the camera
            // projects far outside the image.
            const float wf = static_cast<float>(width_), hf = static_cast<float>(height_);
            u0 = static_cast<int>(std::floor(std::max(umin, 0.0f)));
            v0 = static_cast<int>(std::floor(std::max(vmin, 0.0f)));
            u1 = static_cast<int>(std::ceil(std::min(umax, wf - 1.0f)));
            v1 = static_cast<int>(std::ceil(std::min(vmax, hf - 1.0f)));
        }
        // Rays go to the primitive's frame in one step: local = yaw^T r ray.
        Eigen::Matrix3f yaw_t;
        yaw_t << p.cos_yaw, p.sin_yaw, 0.0f, -p.sin_yaw, p.cos_yaw, 0.0f, 0.0f, 0.0f, 1.0f;
        const Eigen::Matrix3f m = yaw_t * r;
        const Vec3f o_local = p.ToLocal(origin - p.center);
        for (int v = v0; v <= v1; ++v) {
            int row_u0 = u0, row_u1 = u1;
            const double yn = (static_cast<double>(v) - spec_.principal_y_px) * inv_f;
            if (!row_span_of_sphere(c, radius, yn, &row_u0, &row_u1)) {
                continue;
            }
            for (int u = row_u0; u <= row_u1; ++u) {
                const std::size_t i = static_cast<std::size_t>(v) * width_ + u;
                const Vec3f ray(rays_[3 * i], rays_[3 * i + 1], rays_[3 * i + 2]);
                const Vec3f d_local = m * ray;
                float t = 0.0f;
                Vec3f n_local;
                if (!camera_internal::IntersectLocal(p, o_local, d_local, kNear_m, depth_[i], &t,
                                                     &n_local)) {
                    continue;
                }
                depth_[i] = t;
                ids_[i] = static_cast<std::int32_t>(p.object);
                const Vec3f d = r * ray;
                const Vec3f point = origin + t * d;
                Vec3f n = p.ToWorld(n_local).normalized();
                if (n.dot(d) > 0.0f) n = -n;  // seen from inside (the camera in a canopy)
                const float footprint = t * inv_f / std::sqrt(std::max(std::abs(n.dot(d)), 0.05f));
                const Vec3f c_out = s.Haze(camera_internal::ShadePrimitive(s, p, point, n, d, footprint, dither_[i]), t);
                colour_[3 * i + 0] = c_out.x();
                colour_[3 * i + 1] = c_out.y();
                colour_[3 * i + 2] = c_out.z();
            }
        }
    }
}

void CameraRenderer::RenderGroundAndSky(const Eigen::Matrix3f& r, const Vec3f& origin) {
    const SceneData& s = scene_->data();
    const float inv_f = static_cast<float>(1.0 / spec_.focal_length_px);
    const float t_max = static_cast<float>(options_.max_range_m);
    // r times the pixel's ray, written out in the order Eigen sums it (the
    // product was a function call per node).
    auto direction = [&](std::size_t i) {
        const float rx = rays_[3 * i], ry = rays_[3 * i + 1], rz = rays_[3 * i + 2];
        return Vec3f(r(0, 0) * rx + (r(0, 1) * ry + r(0, 2) * rz),
                     r(1, 0) * rx + (r(1, 1) * ry + r(1, 2) * rz),
                     r(2, 0) * rx + (r(2, 1) * ry + r(2, 2) * rz));
    };
    // March from `start` (a distance believed short of the hit); 0 for none.
    auto march = [&](const Vec3f& d, float start) {
        const float dh = std::sqrt(d.x() * d.x() + d.y() * d.y());
        float t = 0.0f;
        if (start < t_max && MarchTerrain(s, origin, d, dh, start, t_max, &t)) return t;
        return 0.0f;
    };

    // 1. Exact hits on the node grid, each node column bottom-up: the rays
    // of a column rise monotonically, so the hit below bounds this one's
    // horizontal reach from below (exactly for a level camera, nearly so
    // when rolled) and the march starts just short of it.
    const int nu = node_cols_, nv = node_rows_;
    // Node columns are independent of one another: split over the pool too.
    ForRows(nu, [&](int ku) {
        float reach = 0.0f;
        const int u = NodePos(ku, width_);
        for (int jv = nv - 1; jv >= 0; --jv) {
            const int v = NodePos(jv, height_);
            const std::size_t i = static_cast<std::size_t>(v) * width_ + u;
            const Vec3f d = direction(i);
            const float dh = std::sqrt(d.x() * d.x() + d.y() * d.y());
            const float start = reach > 0.0f && dh > 1e-4f ? std::max(kNear_m, 0.99f * reach / dh) : kNear_m;
            const float t = march(d, start);
            reach = t > 0.0f ? t * dh : t_max * dh;
            // q = 1 / (t r_z) is exactly bilinear in the pixel coordinates for planar ground.
            const std::size_t n = static_cast<std::size_t>(jv) * nu + ku;
            node_q_[n] = t > 0.0f ? 1.0f / (t * rays_[3 * i + 2]) : -1.0f;
            node_sun_[n] = t > 0.0f && s.shadows ? camera_internal::LargeCasterVisibility(s, origin + t * d) : 1.0f;
        }
    });

    // 2. Every pixel: inside a block whose four corners hit ground at
    // similar depth, the hit is interpolated; elsewhere (horizon, hill
    // crests, sky) and wherever an object is in front (the depth test must
    // be exact there) it is marched from the nearest corner's depth. Pixels
    // go block by block along the row, so a block's corner tests are made
    // once for its pixels, and the rotation of the rays is written out (an
    // Eigen 3 x 3 product here was a function call per pixel), its sums in
    // the order Eigen evaluates them, so the values are bit for bit the same.
    const float r00 = r(0, 0), r01 = r(0, 1), r02 = r(0, 2);
    const float r10 = r(1, 0), r11 = r(1, 1), r12 = r(1, 2);
    const float r20 = r(2, 0), r21 = r(2, 1), r22 = r(2, 2);
    const float rm[9] = {r00, r01, r02, r10, r11, r12, r20, r21, r22};
    const camera_internal::GroundTextureTables tables(*s.textures);
    const camera_internal::GroundBlockFrame frame_constants(s, rm, origin, inv_f);
    ForRows(height_, [&](int v) {
        const int jv = std::min(v / kNodeStep, nv - 2);
        const int v0 = NodePos(jv, height_), v1 = NodePos(jv + 1, height_);
        const float wv = static_cast<float>(v - v0) / static_cast<float>(v1 - v0);
        const float* q0 = node_q_.data() + static_cast<std::size_t>(jv) * nu;
        const float* q1 = q0 + nu;
        const float* sun0 = node_sun_.data() + static_cast<std::size_t>(jv) * nu;
        const float* sun1 = sun0 + nu;
        const std::size_t row = static_cast<std::size_t>(v) * width_;
        const float* ray = rays_.data() + 3 * row;
        float* depth = depth_.data() + row;
        std::int32_t* ids = ids_.data() + row;
        float* colour = colour_.data() + 3 * row;
        const float* dither = dither_.data() + row;
        for (int ku = 0; ku + 1 < nu; ++ku) {
            const int u_begin = ku * kNodeStep;
            const int u_end = ku + 2 == nu ? width_ : std::min(width_, u_begin + kNodeStep);
            const float a = q0[ku], b = q0[ku + 1], c = q1[ku], e = q1[ku + 1];
            const float qmin = std::min(std::min(a, b), std::min(c, e));
            const float qmax = std::max(std::max(a, b), std::max(c, e));
            const bool interpolated = qmin > 0.0f && qmax < kNodeDepthRatio * qmin;
            // Large casters' shadows: the corners' value where all four agree
            // (inside or outside a shadow), else tested at the pixel.
            const float s00 = sun0[ku];
            const float block_visibility =
                interpolated && s00 == sun0[ku + 1] && s00 == sun1[ku] && s00 == sun1[ku + 1]
                    ? s00
                    : -1.0f;
            auto pixel = [&](int u) {
                const std::size_t k = static_cast<std::size_t>(u);
                const float rx = ray[3 * k], ry = ray[3 * k + 1], rz = ray[3 * k + 2];
                const Vec3f d(r00 * rx + (r01 * ry + r02 * rz), r10 * rx + (r11 * ry + r12 * rz),
                              r20 * rx + (r21 * ry + r22 * rz));
                float t = 0.0f;
                if (interpolated) {
                    const float wu = column_weight_[k];
                    const float q = (a + (b - a) * wu) + ((c + (e - c) * wu) - (a + (b - a) * wu)) * wv;
                    t = 1.0f / (q * rz);
                    if (depth[k] < kInf) t = march(d, 0.9f * t);
                } else {
                    // Nearest corner hit (largest q) is the start; none: from the camera.
                    const float start = qmax > 0.0f ? 0.8f / (qmax * rz) : kNear_m;
                    t = march(d, start);
                }
                if (t > 0.0f && t < depth[k]) {
                    std::int32_t object = -1;
                    const Vec3f col = s.Haze(
                        camera_internal::ShadeGround(s, origin + t * d, d, t, inv_f, dither[k],
                                                     block_visibility, &object),
                        t);
                    depth[k] = t;
                    ids[k] = object;
                    colour[3 * k + 0] = col.x();
                    colour[3 * k + 1] = col.y();
                    colour[3 * k + 2] = col.z();
                } else if (t <= 0.0f && depth[k] == kInf) {
                    const Vec3f col = camera_internal::Sky(s, d);
                    colour[3 * k + 0] = col.x();
                    colour[3 * k + 1] = col.y();
                    colour[3 * k + 2] = col.z();
                }
            };
            if (interpolated && u_end - u_begin == 4 && tables.usable) {
                camera_internal::GroundBlockInput block;
                const std::size_t at = row + static_cast<std::size_t>(u_begin);
                block.ray_x = ray_x_.data() + at;
                block.ray_y = ray_y_.data() + at;
                block.ray_z = ray_z_.data() + at;
                block.column_weight = column_weight_.data() + u_begin;
                block.dither = dither + u_begin;
                block.depth = depth + u_begin;
                block.q00 = a, block.q10 = b, block.q01 = c, block.q11 = e;
                block.row_weight = wv;
                block.block_visibility = block_visibility;
                const unsigned done = camera_internal::ShadeGroundBlock4(
                    s, tables, frame_constants, block, depth + u_begin, ids + u_begin,
                    colour + 3 * static_cast<std::size_t>(u_begin));
                if (done != 0xF) {
                    for (int l = 0; l < 4; ++l) {
                        if (!(done & (1u << l))) pixel(u_begin + l);
                    }
                }
            } else {
                for (int u = u_begin; u < u_end; ++u) pixel(u);
            }
        }
    });
}

void CameraRenderer::WriteSensor(CameraFrame* frame) const {
    const float exposure = static_cast<float>(
        frame->exposure_s / options_.reference_exposure_s * std::pow(10.0, frame->gain_db / 20.0));
    const float gain = static_cast<float>(std::pow(10.0, frame->gain_db / 20.0));
    // Variance in DN^2 = signal x DN per electron (times the analogue gain) + read noise^2.
    const float dn_per_e = static_cast<float>(255.0 / options_.full_well_electrons) * gain;
    const float read_dn = static_cast<float>(options_.read_noise_electrons) * dn_per_e;
    const float read_var = read_dn * read_dn;
    const bool noise = options_.noise;
    const std::uint64_t frame_seed =
        HashDraw(options_.noise_seed, camera_stream_,
                 static_cast<std::uint64_t>(frame->time.time_since_epoch().count()));
    const float cx = static_cast<float>(spec_.principal_x_px);
    const float cy = static_cast<float>(spec_.principal_y_px);
    const float corner2 = std::max(cx * cx, (static_cast<float>(width_) - cx) * (static_cast<float>(width_) - cx)) +
                          std::max(cy * cy, (static_cast<float>(height_) - cy) * (static_cast<float>(height_) - cy));
    const float vignette = static_cast<float>(options_.vignetting) / corner2;

    auto sample = [&](float value, std::uint64_t counter) {
        if (!noise) return Quantise(value);
        const float var = std::max(0.0f, value) * dn_per_e + read_var;
        return Quantise(value + std::sqrt(var) * GaussianFrom(SplitMix64(frame_seed + counter)));
    };
    // Channel of each Bayer site, by (row parity, column parity).
    int tile[4] = {0, 1, 1, 2};
    switch (frame->format) {
        case PixelFormat::kBayerGR8:
            tile[0] = 1, tile[1] = 0, tile[2] = 2, tile[3] = 1;
            break;
        case PixelFormat::kBayerGB8:
            tile[0] = 1, tile[1] = 2, tile[2] = 0, tile[3] = 1;
            break;
        case PixelFormat::kBayerBG8:
            tile[0] = 2, tile[1] = 1, tile[2] = 1, tile[3] = 0;
            break;
        default:
            break;
    }
    // One loop per format, so the per-pixel work has no format switch. The
    // lens and sensor blur every image a little (point spread: half the
    // light on the pixel, an eighth on each of its four neighbours); without
    // it single-pixel details at range would mosaic into coloured zips.
    const std::size_t w3 = 3 * static_cast<std::size_t>(width_);
    auto rows = [&](auto&& pixel) {
        ForRows(height_, [&](int v) {
            std::uint8_t* row = frame->pixels.data() + static_cast<std::size_t>(v) * frame->stride;
            const float dy = static_cast<float>(v) - cy;
            const float row_k = exposure * (1.0f - vignette * dy * dy);
            const float du = exposure * vignette;
            const float* c = colour_.data() + 3 * static_cast<std::size_t>(v) * width_;
            const std::size_t first = static_cast<std::size_t>(v) * width_;
            const std::ptrdiff_t up = v > 0 ? -static_cast<std::ptrdiff_t>(w3) : 0;
            const std::ptrdiff_t down = v + 1 < height_ ? static_cast<std::ptrdiff_t>(w3) : 0;
            for (int u = 0; u < width_; ++u, c += 3) {
                const float dx = static_cast<float>(u) - cx;
                const std::ptrdiff_t left = u > 0 ? -3 : 0, right = u + 1 < width_ ? 3 : 0;
                auto blurred = [&](int ch) {
                    return 0.5f * c[ch] +
                           0.125f * (c[up + ch] + c[down + ch] + c[left + ch] + c[right + ch]);
                };
                pixel(row, u, v, row_k - du * dx * dx, blurred, first + static_cast<std::size_t>(u));
            }
        });
    };
    // Raw Bayer, the cameras' own format and the one every frame of a run
    // takes: a loop of its own over pixel pairs (the two sites of a row's
    // pattern) with the image's edge columns apart, so the inner loop has
    // no per-pixel edge or site tests. Same arithmetic as `rows`.
    auto bayer_rows = [&]() {
        ForRows(height_, [&](int v) {
            std::uint8_t* row = frame->pixels.data() + static_cast<std::size_t>(v) * frame->stride;
            const float dy = static_cast<float>(v) - cy;
            const float row_k = exposure * (1.0f - vignette * dy * dy);
            const float du = exposure * vignette;
            const float* c = colour_.data() + 3 * static_cast<std::size_t>(v) * width_;
            const float* c_up = v > 0 ? c - w3 : c;
            const float* c_down = v + 1 < height_ ? c + w3 : c;
            const std::size_t first = static_cast<std::size_t>(v) * width_;
            const int ch_even = tile[(v & 1) << 1], ch_odd = tile[((v & 1) << 1) | 1];
            auto site = [&](int u, int ch, std::ptrdiff_t left, std::ptrdiff_t right) {
                const std::size_t at = 3 * static_cast<std::size_t>(u) + static_cast<std::size_t>(ch);
                const float blurred =
                    0.5f * c[at] + 0.125f * (c_up[at] + c_down[at] + c[at + left] + c[at + right]);
                const float dx = static_cast<float>(u) - cx;
                row[u] = sample((row_k - du * dx * dx) * blurred, first + static_cast<std::size_t>(u));
            };
            // Four interior sites (odd, even, odd, even) on 4-lane vectors,
            // the same operations in the same order as `site`; the hash of
            // the noise stays scalar (64-bit products).
            auto sites4 = [&](int u) {
                const std::size_t base = 3 * static_cast<std::size_t>(u);
                const std::size_t a0 = base + static_cast<std::size_t>(ch_odd);
                const std::size_t a1 = base + 3 + static_cast<std::size_t>(ch_even);
                const std::size_t a2 = base + 6 + static_cast<std::size_t>(ch_odd);
                const std::size_t a3 = base + 9 + static_cast<std::size_t>(ch_even);
                auto tap = [&](const float* p) { return V4f{p[a0], p[a1], p[a2], p[a3]}; };
                const V4f blurred =
                    0.5f * tap(c) + 0.125f * (tap(c_up) + tap(c_down) + tap(c - 3) + tap(c + 3));
                const float uf = static_cast<float>(u);
                const V4f dx = V4f{uf, uf + 1.0f, uf + 2.0f, uf + 3.0f} - cx;
                const V4f value = (row_k - du * dx * dx) * blurred;
                V4f signal = value;
                if (noise) {
                    const std::uint64_t at = frame_seed + (first + static_cast<std::size_t>(u));
                    const V4i sum = {NoiseSum(SplitMix64(at)), NoiseSum(SplitMix64(at + 1)),
                                     NoiseSum(SplitMix64(at + 2)), NoiseSum(SplitMix64(at + 3))};
                    const V4f gaussian = (ToFloat(sum) - 131070.0f) * (1.0f / 37837.2f);
                    const V4f var = (value > 0.0f ? value : V4f{}) * dn_per_e + read_var;
                    signal = value + Sqrt4(var) * gaussian;
                }
                const std::uint32_t bytes = Quantise4(signal);
                std::memcpy(row + u, &bytes, sizeof(bytes));
            };
            const int last = width_ - 1;
            site(0, ch_even, 0, last > 0 ? 3 : 0);
            int u = 1;
            for (; u + 4 <= last; u += 4) sites4(u);
            // Interior pairs (odd site, even site) while both have a right neighbour.
            for (; u + 2 <= last; u += 2) {
                site(u, ch_odd, -3, 3);
                site(u + 1, ch_even, -3, 3);
            }
            for (; u <= last; ++u) site(u, (u & 1) ? ch_odd : ch_even, -3, u < last ? 3 : 0);
        });
    };
    switch (frame->format) {
        case PixelFormat::kBayerRG8:
        case PixelFormat::kBayerGR8:
        case PixelFormat::kBayerGB8:
        case PixelFormat::kBayerBG8:
            bayer_rows();
            break;
        case PixelFormat::kMono8:
            rows([&](std::uint8_t* row, int u, int, float k, auto&& c, std::size_t i) {
                row[u] = sample(k * (0.299f * c(0) + 0.587f * c(1) + 0.114f * c(2)), i);
            });
            break;
        case PixelFormat::kRgb8:
            rows([&](std::uint8_t* row, int u, int, float k, auto&& c, std::size_t i) {
                for (int ch = 0; ch < 3; ++ch) row[3 * u + ch] = sample(k * c(ch), 3 * i + ch);
            });
            break;
        case PixelFormat::kBgr8:
            rows([&](std::uint8_t* row, int u, int, float k, auto&& c, std::size_t i) {
                for (int ch = 0; ch < 3; ++ch) row[3 * u + ch] = sample(k * c(2 - ch), 3 * i + ch);
            });
            break;
        case PixelFormat::kYuv422:
            // YUYV, BT.601 limited range (what a UVC camera sends); U and V from the pair.
            rows([&](std::uint8_t* row, int u, int, float k, auto&& c, std::size_t i) {
                const float y = 16.0f + k * (0.2568f * c(0) + 0.5041f * c(1) + 0.0979f * c(2));
                row[2 * u] = sample(y, 2 * i);
                if ((u & 1) == 0 && u + 1 < width_) {
                    // Chroma from this pixel and the next (YUYV subsampling).
                    const float* c2 = colour_.data() + 3 * (i + 1);
                    const float r2 = 0.5f * k * (c(0) + c2[0]);
                    const float g2 = 0.5f * k * (c(1) + c2[1]);
                    const float b2 = 0.5f * k * (c(2) + c2[2]);
                    row[2 * u + 1] = Quantise(128.0f - 0.1482f * r2 - 0.2910f * g2 + 0.4392f * b2);
                    row[2 * u + 3] = Quantise(128.0f + 0.4392f * r2 - 0.3678f * g2 - 0.0714f * b2);
                }
            });
            break;
    }
}

void CameraRenderer::CollectTruth(const Vec3f& origin, FrameTruth* truth) {
    const World& world = scene_->world();
    const auto& objects = world.objects();
    truth->objects.clear();
    truth_slot_.assign(objects.size(), -1);
    truth_acc_.clear();
    for (int v = 0; v < height_; ++v) {
        const std::int32_t* row = ids_.data() + static_cast<std::size_t>(v) * width_;
        for (int u = 0; u < width_; ++u) {
            // Most of a frame is ground and sky: skip four of them at a time.
            if ((u & 3) == 0 && u + 4 <= width_) {
                __m128i four;
                std::memcpy(&four, row + u, sizeof(four));
                if (_mm_movemask_ps(_mm_castsi128_ps(four)) == 0xF) {
                    u += 3;
                    continue;
                }
            }
            const std::int32_t id = row[u];
            if (id < 0) continue;
            // A run of the same object along the row, counted at once (the
            // sums are of integers, exact in a double in any order).
            int last = u;
            while (last + 1 < width_ && row[last + 1] == id) ++last;
            const int first = u;
            u = last;
            const ObjectKind kind = objects[static_cast<std::size_t>(id)].kind;
            if (kind != ObjectKind::kSample && kind != ObjectKind::kConfuser) continue;
            std::int32_t& slot = truth_slot_[static_cast<std::size_t>(id)];
            if (slot < 0) {
                slot = static_cast<std::int32_t>(truth_acc_.size());
                TruthAccumulator a;
                a.object = static_cast<std::uint32_t>(id);
                a.x_min = a.x_max = first;
                a.y_min = a.y_max = v;
                truth_acc_.push_back(a);
            }
            TruthAccumulator& a = truth_acc_[static_cast<std::size_t>(slot)];
            const int n = last - first + 1;
            a.x_min = std::min(a.x_min, first);
            a.x_max = std::max(a.x_max, last);
            a.y_min = std::min(a.y_min, v);
            a.y_max = std::max(a.y_max, v);
            a.sum_x += 0.5 * static_cast<double>(first + last) * n;
            a.sum_y += static_cast<double>(v) * n;
            a.count += n;
        }
    }
    for (const TruthAccumulator& a : truth_acc_) {
        const WorldObject& o = objects[a.object];
        VisibleObject vis;
        vis.object = a.object;
        vis.kind = o.kind;
        vis.sample_class = o.sample_class;
        vis.confuser_class = o.confuser_class;
        vis.x_min = a.x_min;
        vis.y_min = a.y_min;
        vis.x_max = a.x_max;
        vis.y_max = a.y_max;
        vis.centroid_x_px = a.sum_x / a.count;
        vis.centroid_y_px = a.sum_y / a.count;
        vis.pixel_count = a.count;
        const Eigen::Vector3d centre = o.position + Eigen::Vector3d(0.0, 0.0, 0.5 * o.size_m.z());
        vis.range_m = (centre - origin.cast<double>()).norm();
        truth->objects.push_back(vis);
    }
    std::sort(truth->objects.begin(), truth->objects.end(),
              [](const VisibleObject& a, const VisibleObject& b) {
                  const bool sa = a.kind == ObjectKind::kSample, sb = b.kind == ObjectKind::kSample;
                  if (sa != sb) return sa;
                  return a.object < b.object;
              });
}

}  // namespace forager::hal::sim

#pragma once
// A rover held by something it cannot climb, told by the accelerometer.
//
// Driven into a rock the rover stops within a few centimetres while its wheels
// spin on: on grass at full speed, so that all of the wheel odometry is then
// false (a simulated nsrrc mission held for 70 s at a rock on open ground ran
// its pose 57 m on, where the lidar slip check had nothing to register). The
// accelerometer feels it: over window_s the wheels gain, or keep, a speed the
// rover loses, or never gets (wheels spun up against the rock). When the
// speed the wheels gained and the rover did not exceeds speed_mismatch_fraction
// of the wheels' speed, the rover is held. Braking and driving off are not
// (the rover's speed follows the wheels'), nor is a bump or the ground's slip
// (a small part of the speed). Held lasts until
//   - the wheels stop, or turn the other way (the rover backs off: a held rover
//     is free once the wheels leave the obstacle), or
//   - the accelerometer feels the rover lurch free: it gains, within the
//     window, that much speed the wheels did not (the rover's own gain: wheels
//     spinning down while the rover stands lose speed it did not, which is the
//     same difference; in a simulated nsrrc mission that released the hold
//     about 0.5 s after the wheels were told to stop, and the odometry then
//     drove on with them, 0.46 m into the rock where it was traced).
// A window never spans a reversal of the wheels: a back-off judged against
// the forward speed the wheels had just lost is a rover "held" going
// backwards, and the back-off was lost from the odometry (in that mission a
// hold began within 6 s of 11 of the 12 back-offs, each 1 m or more).
// The accelerometer's speed is an integral, already smooth for a real rover,
// whose speed cannot jump; smoothing_time_constant_s > 0 low-passes it (and the
// wheels' alike) for a vehicle that can: the simulator's rover scraping along
// a rock stops and goes from one physics step to the next. It costs the
// detection that much delay, and the odometry the distance driven meanwhile.
// Only short windows are compared, so the accelerometer's bias and the error of
// the gravity removed (0.02 m/s^2 and 0.15 deg of pitch: 0.05 m/s^2) add up to
// a few centimetres per second of speed, against a stop of the whole speed.
//
// No allocation, no clock: the caller gives every sample its time.

#include <array>
#include <cstddef>
#include <cstdint>

#include "common/time.hpp"

namespace forager::estimation {

struct HeldDetectorParams {
    bool enabled = true;
    double window_s = 0.5;
    double min_wheel_speed_m_s = 0.3;  // slower stops are the lidar slip check's
    double speed_mismatch_fraction = 0.6;
    double smoothing_time_constant_s = 0.0;  // of the accelerometer's speed; 0: none
    double release_wheel_speed_m_s = 0.1;  // wheels slower than this: stopped
};

class HeldDetector {
  public:
    explicit HeldDetector(const HeldDetectorParams& params = {}) : params_(params) {}

    void Reset();
    // The forward acceleration of the rover (specific force with gravity taken out), m/s^2.
    void AddAcceleration(double forward_m_s2, MonotonicTime t);
    // The wheels' forward speed (m/s, mean of both sides).
    void AddWheelSpeed(double speed_m_s);

    bool held() const { return held_; }
    std::uint64_t holds() const { return holds_; }
    std::uint64_t lurches_free() const { return lurches_free_; }

  private:
    struct Sample {
        MonotonicTime time{};
        double smoothed_speed_m_s = 0.0;  // integral of the acceleration, smoothed (drifts;
                                          // differences only)
        double smoothed_wheels_m_s = 0.0;  // the wheels' speed, smoothed alike
    };
    static constexpr std::size_t kCapacity = 128;  // 0.5 s at up to 250 Hz

    void Push(const Sample& s);
    const Sample& Oldest() const { return ring_[(head_ + kCapacity - count_) % kCapacity]; }
    void DropOlderThan(MonotonicTime t);

    HeldDetectorParams params_;
    std::array<Sample, kCapacity> ring_{};
    std::size_t head_ = 0;  // next slot to write
    std::size_t count_ = 0;
    bool have_time_ = false;
    MonotonicTime last_time_{};
    double inertial_speed_m_s_ = 0.0;
    double smoothed_speed_m_s_ = 0.0;  // low-passed: what the window compares
    double smoothed_wheels_m_s_ = 0.0;
    double wheel_speed_m_s_ = 0.0;
    bool held_ = false;
    double held_direction_ = 0.0;  // sign of the wheels' speed when the rover was stopped
    double window_direction_ = 0.0;  // sign of the wheels' last speed above the release speed
    std::uint64_t holds_ = 0;
    std::uint64_t lurches_free_ = 0;
};

}  // namespace forager::estimation

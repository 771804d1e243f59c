#pragma once
// Worker threads for the simulated cameras' rendering. The rover's OpenCV pool
// is off (the static schedule owns the cores, mission/run_command.cpp), but
// rendering is the simulated camera's work, the hardware's on the rover: on a
// spare core it shortens a simulated mission's wall time and no rover task's
// measured CPU time (the calling thread's share is ScopedSimWork).
//
// Indices are handed out one at a time from an atomic counter, so rows of
// sky and rows of ground balance across threads. The caller works too and
// returns when every index is done. Bodies must not depend on which thread
// runs them; the renderer's pixels depend only on their own inputs, so the
// image is the same bytes for any number of threads.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace forager::hal::sim::camera_internal {

class RowPool {
public:
    // `helpers` threads besides the caller; 0 runs every body on the caller.
    explicit RowPool(unsigned helpers);
    ~RowPool();
    RowPool(const RowPool&) = delete;
    RowPool& operator=(const RowPool&) = delete;

    // The process's pool: one helper per hardware thread beyond the first.
    static RowPool& Shared();

    // body(i) for every i in [0, count), on the caller and the helpers.
    // One call at a time: a second caller waits for the first to finish.
    void For(int count, const std::function<void(int)>& body);

    unsigned helpers() const { return static_cast<unsigned>(threads_.size()); }

private:
    void HelperLoop();
    void Drain();

    std::mutex call_mutex_;  // serialises For()
    std::mutex mutex_;
    std::condition_variable wake_;
    std::condition_variable finished_;
    std::vector<std::thread> threads_;
    const std::function<void(int)>* body_ = nullptr;
    int count_ = 0;
    std::atomic<int> next_{0};
    unsigned running_ = 0;         // helpers still inside this generation
    std::uint64_t generation_ = 0; // one per For() call
    bool stopping_ = false;
};

}  // namespace forager::hal::sim::camera_internal

#include "hal/sim/camera/internal/row_pool.hpp"

#include <algorithm>

namespace forager::hal::sim::camera_internal {

RowPool::RowPool(unsigned helpers) {
    threads_.reserve(helpers);
    for (unsigned i = 0; i < helpers; ++i) threads_.emplace_back([this] { HelperLoop(); });
}

RowPool::~RowPool() {
    {
        const std::lock_guard<std::mutex> lock(mutex_);
        stopping_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
}

RowPool& RowPool::Shared() {
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    static RowPool pool(cores - 1);
    return pool;
}

void RowPool::Drain() {
    for (int i = next_.fetch_add(1, std::memory_order_relaxed); i < count_;
         i = next_.fetch_add(1, std::memory_order_relaxed)) {
        (*body_)(i);
    }
}

void RowPool::For(int count, const std::function<void(int)>& body) {
    if (count <= 0) return;
    if (threads_.empty() || count == 1) {
        for (int i = 0; i < count; ++i) body(i);
        return;
    }
    const std::lock_guard<std::mutex> call(call_mutex_);
    {
        const std::lock_guard<std::mutex> lock(mutex_);
        body_ = &body;
        count_ = count;
        next_.store(0, std::memory_order_relaxed);
        running_ = static_cast<unsigned>(threads_.size());
        ++generation_;
    }
    wake_.notify_all();
    Drain();
    std::unique_lock<std::mutex> lock(mutex_);
    finished_.wait(lock, [this] { return running_ == 0; });
    body_ = nullptr;
}

void RowPool::HelperLoop() {
    std::uint64_t seen = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
        wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
        if (stopping_) return;
        seen = generation_;
        lock.unlock();
        Drain();
        lock.lock();
        if (--running_ == 0) finished_.notify_one();
    }
}

}  // namespace forager::hal::sim::camera_internal

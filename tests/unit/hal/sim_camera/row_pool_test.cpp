// The simulated cameras' rendering pool: every row is rendered exactly once
// whatever the number of helper threads, call after call, and the rendered
// frame does not depend on how the rows were split.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <vector>

#include "hal/sim/camera/internal/row_pool.hpp"

namespace {

using forager::hal::sim::camera_internal::RowPool;

class RowPoolSizes : public ::testing::TestWithParam<unsigned> {};

TEST_P(RowPoolSizes, EveryIndexRunsExactlyOnceInEveryCall) {
    RowPool pool(GetParam());
    EXPECT_EQ(pool.helpers(), GetParam());
    for (int call = 0; call < 200; ++call) {
        const int count = 1 + (call * 37) % 700;  // 1 to 700 rows, a new size each call
        std::vector<std::atomic<int>> runs(static_cast<std::size_t>(count));
        pool.For(count, [&](int i) { runs[static_cast<std::size_t>(i)].fetch_add(1); });
        for (int i = 0; i < count; ++i) {
            ASSERT_EQ(runs[static_cast<std::size_t>(i)].load(), 1) << "call " << call << ", index " << i;
        }
    }
}

TEST_P(RowPoolSizes, RowsComputedInParallelEqualRowsComputedInOrder) {
    // A stand-in for a frame: each row's value depends only on its index.
    auto row_value = [](int v) {
        std::uint64_t h = 1469598103934665603ull ^ static_cast<std::uint64_t>(v);
        for (int k = 0; k < 2000; ++k) h = (h ^ (h >> 29)) * 1099511628211ull;
        return h;
    };
    std::vector<std::uint64_t> in_order(480), pooled(480);
    for (int v = 0; v < 480; ++v) in_order[static_cast<std::size_t>(v)] = row_value(v);
    RowPool pool(GetParam());
    pool.For(480, [&](int v) { pooled[static_cast<std::size_t>(v)] = row_value(v); });
    EXPECT_EQ(pooled, in_order);
}

INSTANTIATE_TEST_SUITE_P(Helpers, RowPoolSizes, ::testing::Values(0u, 1u, 3u));

TEST(RowPool, AnEmptyRangeRunsNothing) {
    RowPool pool(2);
    int runs = 0;
    pool.For(0, [&](int) { ++runs; });
    pool.For(-3, [&](int) { ++runs; });
    EXPECT_EQ(runs, 0);
}

TEST(RowPool, TheSharedPoolLeavesOneCoreToTheCaller) {
    const unsigned cores = std::thread::hardware_concurrency();
    if (cores == 0) GTEST_SKIP() << "the number of cores is unknown here";
    EXPECT_EQ(RowPool::Shared().helpers(), cores - 1);
}

}  // namespace

#include "core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace refold {
namespace {

// Every index runs exactly once, whatever the number of threads (more threads than work too).
TEST(ParallelFor, RunsEveryIndexOnce) {
  for (int jobs : {1, 3, 20}) {
    std::vector<std::atomic<int>> hits(17);
    ParallelFor(17, jobs, [&](int i) { hits[i]++; });
    for (int i = 0; i < 17; ++i) EXPECT_EQ(hits[i].load(), 1) << "jobs " << jobs << ", i " << i;
  }
}

// An exception in one iteration reaches the caller, and no iteration starts after it on a
// single thread.
TEST(ParallelFor, RethrowsTheFirstError) {
  std::atomic<int> ran{0};
  EXPECT_THROW(ParallelFor(10, 1,
                           [&](int i) {
                             ran++;
                             if (i == 3) throw std::runtime_error("run 3 failed");
                           }),
               std::runtime_error);
  EXPECT_EQ(ran.load(), 4);
  EXPECT_THROW(ParallelFor(10, 4, [](int i) { if (i == 7) throw std::runtime_error("x"); }),
               std::runtime_error);
}

}  // namespace
}  // namespace refold

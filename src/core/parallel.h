#pragma once
// A loop whose iterations run on several threads: the experiments' runs (eval/), which are
// independent and each single-threaded.

#include <functional>

namespace refold {

/// Calls run(i) for every i in [0, n) on `jobs` threads (the calling thread one of them), each
/// thread taking the next i as it finishes one. The first exception is rethrown once every
/// thread has stopped; after it no new i is started.
void ParallelFor(int n, int jobs, const std::function<void(int)>& run);

}  // namespace refold

#pragma once
// The program-wide threading policy of LibTorch and OpenBLAS (docs/threading.md). Without it,
// LibTorch's OpenMP pool and OpenBLAS's pthread pool each start one thread per core and
// oversubscribe a small machine.

#include <string>

namespace refold::nn {

/// What ApplyThreadingPolicy() set.
struct ThreadingPlan {
  int torch_threads = 1;     ///< at::set_num_threads (OpenMP intra-op pool)
  int interop_threads = 1;   ///< at::set_num_interop_threads (only settable once per process)
  int blas_threads = 1;      ///< openblas_set_num_threads in every loaded OpenBLAS
  int blas_libraries = 0;    ///< how many loaded OpenBLAS copies were found and set
  std::string ToString() const;
};

/// Applies the measured plan (docs/threading.md): one LibTorch intra-op thread and one OpenBLAS
/// thread, so the process uses one core and concurrent jobs do not fight for cores.
/// REFOLD_TORCH_THREADS and REFOLD_BLAS_THREADS (positive integers) override the two counts.
/// Every torch-using command calls this first; calling it again is harmless.
ThreadingPlan ApplyThreadingPolicy();

/// glibc's allocator keeps tensors of up to 32 MiB on the heap and does not hand freed memory
/// back at once (M_MMAP_THRESHOLD 32 MiB, M_TRIM_THRESHOLD 256 MiB, M_TOP_PAD 64 MiB): by
/// default every temporary over 128 kB is a fresh mmap whose pages fault in again, which made
/// VtM training 2.4x slower (docs/threading.md). Left alone when MALLOC_MMAP_THRESHOLD_ or
/// MALLOC_TRIM_THRESHOLD_ is set. Called by ApplyThreadingPolicy; returns whether it was set.
bool ApplyAllocationPolicy();

/// Sets explicit counts (benchmarks, docs/threading.md measurements). `blas_threads` <= 0
/// leaves OpenBLAS alone. Returns the number of OpenBLAS copies set.
int SetThreads(int torch_threads, int blas_threads);

}  // namespace refold::nn

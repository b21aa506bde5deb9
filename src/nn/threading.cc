#include "nn/threading.h"

#include <dlfcn.h>
#include <malloc.h>

#include <ATen/Parallel.h>
#include <cstdlib>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace refold::nn {
namespace {

using SetFn = void (*)(int);

// LibTorch links OpenBLAS twice on Debian (libopenblas.so.0 directly and libblas.so.3 through the
// alternatives link, which is OpenBLAS too): set every copy that is loaded.
int SetOpenBlasThreads(int n) {
  int found = 0;
  SetFn seen[4] = {nullptr, nullptr, nullptr, nullptr};
  const char* libs[] = {"libopenblas.so.0", "libblas.so.3", "libopenblasp.so.0"};
  for (const char* name : libs) {
    void* h = dlopen(name, RTLD_LAZY | RTLD_NOLOAD);
    if (!h) continue;
    auto fn = reinterpret_cast<SetFn>(dlsym(h, "openblas_set_num_threads"));
    bool dup = false;
    for (SetFn s : seen) dup |= (s == fn);
    if (fn && !dup && found < 4) {
      fn(n);
      seen[found++] = fn;
    }
    dlclose(h);
  }
  if (found == 0) {
    if (auto fn = reinterpret_cast<SetFn>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
      fn(n);
      found = 1;
    }
  }
  return found;
}

int EnvCount(const char* name, int fallback) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  char* end = nullptr;
  long n = std::strtol(v, &end, 10);
  if (*end != '\0' || n < 1 || n > 256) {
    throw std::invalid_argument(std::string(name) + " must be a positive integer, got '" + v + "'");
  }
  return static_cast<int>(n);
}

}  // namespace

bool ApplyAllocationPolicy() {
  static bool applied = [] {
    if (std::getenv("MALLOC_MMAP_THRESHOLD_") || std::getenv("MALLOC_TRIM_THRESHOLD_")) return false;
    // Tensors up to 32 MiB (glibc's ceiling for this threshold on 64-bit) come from the heap and
    // freed memory stays mapped, instead of an mmap, fresh page faults and munmap per temporary.
    return mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 && mallopt(M_TRIM_THRESHOLD, 256 << 20) == 1 &&
           mallopt(M_TOP_PAD, 64 << 20) == 1;
  }();
  return applied;
}

std::string ThreadingPlan::ToString() const {
  std::ostringstream s;
  s << "torch " << torch_threads << " thread(s), interop " << interop_threads << ", OpenBLAS "
    << blas_threads << " thread(s) in " << blas_libraries << " loaded copy(ies)";
  return s.str();
}

int SetThreads(int torch_threads, int blas_threads) {
  if (torch_threads > 0) at::set_num_threads(torch_threads);
  return blas_threads > 0 ? SetOpenBlasThreads(blas_threads) : 0;
}

ThreadingPlan ApplyThreadingPolicy() {
  ApplyAllocationPolicy();
  ThreadingPlan plan;
  plan.torch_threads = EnvCount("REFOLD_TORCH_THREADS", 1);
  plan.blas_threads = EnvCount("REFOLD_BLAS_THREADS", 1);
  static std::once_flag interop_once;
  std::call_once(interop_once, [&] {
    try {
      at::set_num_interop_threads(plan.interop_threads);
    } catch (const std::exception&) {
      // already started by an earlier parallel call: keep its size
    }
  });
  plan.interop_threads = at::get_num_interop_threads();
  plan.blas_libraries = SetThreads(plan.torch_threads, plan.blas_threads);
  return plan;
}

}  // namespace refold::nn

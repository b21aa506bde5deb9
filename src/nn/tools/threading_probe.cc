// Measures the threading plans of docs/threading.md: a batched LSTM (10 x 256, 100 steps) and
// an MLP forward, forward and forward+backward, under torch::set_num_threads and
// openblas_set_num_threads choices. Usage: nn_threading_probe [reps]
#include <torch/torch.h>

#include <cstdio>
#include <cstdlib>
#include <functional>

#include "core/clock.h"
#include "nn/threading.h"

namespace {

double TimeMs(const std::function<void()>& f, int reps) {
  f();  // warm-up
  double best = 1e30;
  for (int r = 0; r < reps; ++r) {
    const refold::Stopwatch t0;
    f();
    double ms = t0.Milliseconds();
    best = std::min(best, ms);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  int reps = argc > 1 ? std::atoi(argv[1]) : 5;
  torch::manual_seed(0);
  torch::nn::LSTM lstm(torch::nn::LSTMOptions(6, 256).num_layers(10));
  torch::nn::Sequential mlp(torch::nn::Linear(32768, 1024), torch::nn::ReLU(),
                            torch::nn::Linear(1024, 1024), torch::nn::ReLU(),
                            torch::nn::Linear(1024, 1024 * 6));
  const char* env = std::getenv("OPENBLAS_NUM_THREADS");
  std::printf("# OPENBLAS_NUM_THREADS=%s\n", env ? env : "(unset)");
  std::printf("torch blas | lstm100 b1 fwd | lstm100 b32 fwd | lstm100 b32 fwd+bwd | mlp b1 fwd | "
              "mlp b64 fwd+bwd   (ms, best of %d)\n", reps);
  for (int tt : {1, 2}) {
    for (int bt : {1, 2}) {
      refold::nn::SetThreads(tt, bt);
      auto x1 = torch::randn({100, 1, 6});
      auto x32 = torch::randn({100, 32, 6});
      double a, b, c, d, e;
      {
        torch::NoGradGuard ng;
        a = TimeMs([&] { lstm->forward(x1); }, reps);
        b = TimeMs([&] { lstm->forward(x32); }, reps);
        auto v1 = torch::randn({1, 32768});
        d = TimeMs([&] { mlp->forward(v1); }, reps * 4);
      }
      c = TimeMs([&] {
        auto y = std::get<0>(lstm->forward(x32));
        y.sum().backward();
      }, reps);
      auto v64 = torch::randn({64, 32768});
      e = TimeMs([&] { mlp->forward(v64).sum().backward(); }, reps);
      std::printf("%5d %4d | %13.1f | %15.1f | %19.1f | %10.2f | %14.1f\n", tt, bt, a, b, c, d, e);
      std::fflush(stdout);
    }
  }
  return 0;
}

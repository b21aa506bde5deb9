#pragma once
// Training-sample loaders over a Dataset (data/store.h), plain C++ (no LibTorch):
//  - FrameLoader: random frames with their grasp state (shape estimation, §IV);
//  - WindowLoader: prediction windows inside one manipulation (§V-C training protocol: a random
//    start frame i to the manipulation's last frame; §VII-E evaluation protocol: a fixed horizon
//    from a random start in [0, n - horizon], or the whole manipulation when n < horizon).
// Windows never cross manipulations. Samples are produced by a pool of threads, at most
// `prefetch` ahead of the consumer (memory bounded), and sample i depends only on (seed, i), so
// the stream is the same for any thread count.
//
// Frame indices: manipulation k spans frames [first, last] (core/sequence.h); n = last - first.
// A window starting at frame s (first <= s < last) of length T has start positions = frame s,
// grasp state = grasped[s], motions = motions[s .. s+T-1] and targets = frames s+1 .. s+T.

#include <array>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/grid.h"
#include "core/rng.h"
#include "data/store.h"

namespace refold::data {

struct FrameSample {
  int sequence = -1, frame = -1;
  int manipulation = -1;              ///< the manipulation whose span holds the frame
  Points positions;                   ///< 1024 x 3, world frame, m
  std::array<int, 2> grasped = {-1, -1};  ///< vertex held by hand 0 / hand 1 at this frame
};

/// Where a prediction window lies.
struct WindowSpec {
  int sequence = -1, manipulation = -1;
  int start = 0;   ///< absolute frame of the start state s_i
  int length = 0;  ///< T: motions and target frames
};

struct WindowSample {
  WindowSpec spec;
  std::array<int, 2> span = {0, 0};       ///< the manipulation's first and last frame
  Points start_positions;                 ///< frame `start`, 1024 x 3
  std::array<int, 2> grasped = {-1, -1};  ///< grasp flags at the start frame (vertex per hand)
  std::vector<float> motions;             ///< [T][2][3], m
  std::vector<float> targets;             ///< [T][1024][3], frames start+1 .. start+T
};

enum class WindowProtocol {
  kTraining,    ///< start uniform in [first, last), to the manipulation's last frame
  kEvaluation,  ///< fixed horizon (or the whole manipulation when shorter)
};

/// Window of the training protocol for manipulation `k` with span [first, last].
WindowSpec TrainingWindow(int sequence, int k, std::array<int, 2> span, Rng* rng);
/// Window of the evaluation protocol with horizon `horizon` (>= 1).
WindowSpec EvaluationWindow(int sequence, int k, std::array<int, 2> span, int horizon, Rng* rng);

/// Reads one window / one frame (positions read frame by frame from the part, not whole
/// sequences).
WindowSample LoadWindow(const Dataset& dataset, const WindowSpec& spec);
FrameSample LoadFrame(const Dataset& dataset, int sequence, int frame);

struct LoaderOptions {
  std::string split = "train";   ///< train, val, test or all
  uint64_t seed = 0;             ///< sample i draws from Rng(seed, i)
  int threads = 2;               ///< reader threads
  int prefetch = 8;              ///< samples read ahead at most (memory bound)
  WindowProtocol protocol = WindowProtocol::kTraining;
  int horizon = 50;              ///< evaluation protocol horizon, frames
  bool first_only = false;       ///< only first-in-sequence manipulations ("first step" sets)
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// The manipulations of a split: (sequence, k, span), in id order. Reads only the spans.
struct ManipulationRef {
  int sequence = -1, k = -1;
  std::array<int, 2> span = {0, 0};
};
std::vector<ManipulationRef> SplitManipulations(const Dataset& dataset, const std::string& split,
                                                bool first_only = false);

/// Every manipulation of the split once with its evaluation window (Table III), deterministic
/// by seed (manipulation j draws from Rng(seed, j)).
std::vector<WindowSpec> EvaluationWindows(const Dataset& dataset, const std::string& split,
                                          int horizon, uint64_t seed, bool first_only = false);

/// Ordered parallel production of samples: Next() returns make(0), make(1), ... while up to
/// `threads` workers compute at most `capacity` samples ahead. make must be thread-safe.
template <typename T>
class Prefetcher {
 public:
  Prefetcher(std::function<T(uint64_t)> make, int threads, int capacity)
      : make_(std::move(make)), capacity_(static_cast<uint64_t>(std::max(1, capacity))) {
    for (int t = 0; t < std::max(1, threads); ++t) workers_.emplace_back([this] { Work(); });
  }
  ~Prefetcher() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    for (auto& w : workers_) w.join();
  }
  Prefetcher(const Prefetcher&) = delete;
  Prefetcher& operator=(const Prefetcher&) = delete;

  /// The next sample in order; rethrows an exception its production threw.
  T Next() {
    std::unique_lock<std::mutex> lock(mu_);
    uint64_t i = consumed_;
    cv_.wait(lock, [&] { return ready_.count(i) || errors_.count(i); });
    if (errors_.count(i)) std::rethrow_exception(errors_[i]);
    T out = std::move(ready_[i]);
    ready_.erase(i);
    ++consumed_;
    lock.unlock();
    cv_.notify_all();
    return out;
  }

 private:
  void Work() {
    while (true) {
      uint64_t i;
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [&] { return stop_ || claimed_ < consumed_ + capacity_; });
        if (stop_) return;
        i = claimed_++;
      }
      try {
        T v = make_(i);
        std::lock_guard<std::mutex> lock(mu_);
        ready_.emplace(i, std::move(v));
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu_);
        errors_.emplace(i, std::current_exception());
      }
      cv_.notify_all();
    }
  }

  std::function<T(uint64_t)> make_;
  uint64_t capacity_;
  std::mutex mu_;
  std::condition_variable cv_;
  uint64_t claimed_ = 0, consumed_ = 0;
  bool stop_ = false;
  std::map<uint64_t, T> ready_;
  std::map<uint64_t, std::exception_ptr> errors_;
  std::vector<std::thread> workers_;
};

/// Random frames of a split, uniform over all its frames.
class FrameLoader {
 public:
  FrameLoader(std::shared_ptr<const Dataset> dataset, const LoaderOptions& options);
  FrameSample Next() { return prefetch_->Next(); }
  long frames() const { return total_; }  ///< frames in the split

 private:
  FrameSample Make(uint64_t i) const;
  std::shared_ptr<const Dataset> dataset_;
  LoaderOptions options_;
  std::vector<int> ids_;
  std::vector<long> cumulative_;  // frames before ids_[j]
  long total_ = 0;
  std::unique_ptr<Prefetcher<FrameSample>> prefetch_;
};

/// Random prediction windows of a split: a manipulation uniform over the split's
/// manipulations, then a window per the protocol.
class WindowLoader {
 public:
  WindowLoader(std::shared_ptr<const Dataset> dataset, const LoaderOptions& options);
  WindowSample Next() { return prefetch_->Next(); }
  size_t manipulations() const { return manips_.size(); }

 private:
  WindowSample Make(uint64_t i) const;
  std::shared_ptr<const Dataset> dataset_;
  LoaderOptions options_;
  std::vector<ManipulationRef> manips_;
  std::unique_ptr<Prefetcher<WindowSample>> prefetch_;
};

}  // namespace refold::data

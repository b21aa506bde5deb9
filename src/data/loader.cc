#include "data/loader.h"

#include <algorithm>
#include <stdexcept>

#include "core/error.h"

namespace refold::data {

void LoaderOptions::Validate() const {
  if (threads < 1) throw std::invalid_argument("LoaderOptions.threads must be >= 1");
  if (prefetch < 1) throw std::invalid_argument("LoaderOptions.prefetch must be >= 1");
  if (horizon < 1) throw std::invalid_argument("LoaderOptions.horizon must be >= 1");
}

WindowSpec TrainingWindow(int sequence, int k, std::array<int, 2> span, Rng* rng) {
  int n = span[1] - span[0];
  WindowSpec w;
  w.sequence = sequence;
  w.manipulation = k;
  w.start = span[0] + static_cast<int>(rng->Below(static_cast<uint64_t>(std::max(1, n))));
  w.length = span[1] - w.start;
  return w;
}

WindowSpec EvaluationWindow(int sequence, int k, std::array<int, 2> span, int horizon, Rng* rng) {
  int n = span[1] - span[0];
  WindowSpec w;
  w.sequence = sequence;
  w.manipulation = k;
  if (n < horizon) {
    w.start = span[0];
    w.length = n;
  } else {
    w.start = span[0] + static_cast<int>(rng->Below(static_cast<uint64_t>(n - horizon + 1)));
    w.length = horizon;
  }
  return w;
}

WindowSample LoadWindow(const Dataset& dataset, const WindowSpec& spec) {
  auto h = dataset.Header(spec.sequence);
  if (spec.manipulation < 0 || spec.manipulation >= h->manipulation_count()) {
    throw InputError("sequence " + std::to_string(spec.sequence) + " has no manipulation " +
                     std::to_string(spec.manipulation));
  }
  WindowSample s;
  s.spec = spec;
  s.span = h->spans[static_cast<size_t>(spec.manipulation)];
  if (spec.start < s.span[0] || spec.length < 0 || spec.start + spec.length > s.span[1]) {
    throw InputError("window [" + std::to_string(spec.start) + ", +" +
                     std::to_string(spec.length) + "] leaves manipulation " +
                     std::to_string(spec.manipulation) + " of sequence " +
                     std::to_string(spec.sequence));
  }
  std::vector<float> frames(static_cast<size_t>(spec.length + 1) * kVertices * 3);
  dataset.ReadPositions(spec.sequence, spec.start, spec.length + 1, frames.data());
  s.start_positions.resize(kVertices, 3);
  std::copy_n(frames.data(), kVertices * 3, s.start_positions.data());
  s.targets.assign(frames.begin() + kVertices * 3, frames.end());
  for (int k = 0; k < 2; ++k) s.grasped[k] = h->grasped[2 * static_cast<size_t>(spec.start) + k];
  s.motions.assign(h->motions.begin() + 6 * static_cast<size_t>(spec.start),
                   h->motions.begin() + 6 * static_cast<size_t>(spec.start + spec.length));
  return s;
}

FrameSample LoadFrame(const Dataset& dataset, int sequence, int frame) {
  auto h = dataset.Header(sequence);
  if (frame < 0 || frame >= h->frames()) {
    throw InputError("sequence " + std::to_string(sequence) + " has no frame " +
                     std::to_string(frame));
  }
  FrameSample s;
  s.sequence = sequence;
  s.frame = frame;
  s.positions = dataset.Frame(sequence, frame);
  for (int k = 0; k < 2; ++k) s.grasped[k] = h->grasped[2 * static_cast<size_t>(frame) + k];
  for (int k = 0; k < h->manipulation_count(); ++k) {
    // the shared frame `last` of k is frame `first` of k+1 and belongs to k+1
    if (h->spans[k][0] <= frame) s.manipulation = k;
  }
  return s;
}

std::vector<ManipulationRef> SplitManipulations(const Dataset& dataset, const std::string& split,
                                                bool first_only) {
  std::vector<ManipulationRef> out;
  for (int id : dataset.Split(split)) {
    std::vector<std::array<int32_t, 2>> spans = dataset.Spans(id);
    for (size_t k = 0; k < spans.size() && (!first_only || k == 0); ++k) {
      out.push_back({id, static_cast<int>(k), spans[k]});
    }
  }
  return out;
}

std::vector<WindowSpec> EvaluationWindows(const Dataset& dataset, const std::string& split,
                                          int horizon, uint64_t seed, bool first_only) {
  if (horizon < 1) throw std::invalid_argument("EvaluationWindows: horizon must be >= 1");
  std::vector<WindowSpec> out;
  std::vector<ManipulationRef> m = SplitManipulations(dataset, split, first_only);
  for (size_t j = 0; j < m.size(); ++j) {
    Rng rng(seed, j);
    out.push_back(EvaluationWindow(m[j].sequence, m[j].k, m[j].span, horizon, &rng));
  }
  return out;
}

FrameLoader::FrameLoader(std::shared_ptr<const Dataset> dataset, const LoaderOptions& options)
    : dataset_(std::move(dataset)), options_(options) {
  options_.Validate();
  for (int id : dataset_->Split(options_.split)) {
    std::vector<std::array<int32_t, 2>> spans = dataset_->Spans(id);
    if (spans.empty()) continue;
    long frames = options_.first_only ? spans[0][1] + 1 : spans.back()[1] + 1;
    ids_.push_back(id);
    cumulative_.push_back(total_);
    total_ += frames;
  }
  if (total_ == 0) throw InputError(dataset_->dir() + ": split " + options_.split + " has no frames");
  prefetch_ = std::make_unique<Prefetcher<FrameSample>>(
      [this](uint64_t i) { return Make(i); }, options_.threads, options_.prefetch);
}

FrameSample FrameLoader::Make(uint64_t i) const {
  Rng rng(options_.seed, i);
  long f = static_cast<long>(rng.Below(static_cast<uint64_t>(total_)));
  size_t j = static_cast<size_t>(std::upper_bound(cumulative_.begin(), cumulative_.end(), f) -
                                 cumulative_.begin()) - 1;
  return LoadFrame(*dataset_, ids_[j], static_cast<int>(f - cumulative_[j]));
}

WindowLoader::WindowLoader(std::shared_ptr<const Dataset> dataset, const LoaderOptions& options)
    : dataset_(std::move(dataset)), options_(options) {
  options_.Validate();
  manips_ = SplitManipulations(*dataset_, options_.split, options_.first_only);
  if (manips_.empty()) {
    throw InputError(dataset_->dir() + ": split " + options_.split + " has no manipulations");
  }
  prefetch_ = std::make_unique<Prefetcher<WindowSample>>(
      [this](uint64_t i) { return Make(i); }, options_.threads, options_.prefetch);
}

WindowSample WindowLoader::Make(uint64_t i) const {
  Rng rng(options_.seed, i);
  const ManipulationRef& m = manips_[rng.Below(manips_.size())];
  WindowSpec w = options_.protocol == WindowProtocol::kTraining
                     ? TrainingWindow(m.sequence, m.k, m.span, &rng)
                     : EvaluationWindow(m.sequence, m.k, m.span, options_.horizon, &rng);
  return LoadWindow(*dataset_, w);
}

}  // namespace refold::data

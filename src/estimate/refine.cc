#include "estimate/refine.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>

#include "core/clock.h"
#include "core/error.h"
#include "core/normalize.h"
#include "core/springs.h"

namespace refold::estimate {

void RefineOptions::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("RefineOptions." + m); };
  if (!(step > 0.0) || !std::isfinite(step)) fail("step must be finite and > 0");
  if (!(spring_weight >= 0.0) || !std::isfinite(spring_weight))
    fail("spring_weight must be finite and >= 0");
  if (!(up_weight >= 0.0) || !std::isfinite(up_weight)) fail("up_weight must be finite and >= 0");
  if (max_iterations < 0) fail("max_iterations must be >= 0");
  if (window < 1) fail("window must be >= 1");
  if (!(rel_tolerance >= 0.0) || !std::isfinite(rel_tolerance))
    fail("rel_tolerance must be finite and >= 0");
  if (!(abs_tolerance >= 0.0) || !std::isfinite(abs_tolerance))
    fail("abs_tolerance must be finite and >= 0");
  if (!(cloth_side > 0.0) || !std::isfinite(cloth_side)) fail("cloth_side must be finite and > 0");
}

// Structure-of-arrays state of one refinement: coordinate c of vertex v at [c * kVertices + v].
struct Refiner::Workspace {
  alignas(64) float s[3 * kVertices];
  alignas(64) float mu[3 * kVertices];
  alignas(64) float inv_sigma[3 * kVertices];
  alignas(64) float g[3 * kVertices];
  alignas(64) float best[3 * kVertices];
  alignas(64) float t[3 * kVertices];  // per-spring force scratch of one band
  float up_weight = 0.0f, spring_weight = 0.0f;

  void Load(const GaussianMesh& e, const Points& mesh) {
    for (int v = 0; v < kVertices; ++v) {
      for (int c = 0; c < 3; ++c) {
        s[c * kVertices + v] = mesh(v, c);
        mu[c * kVertices + v] = e.mu(v, c);
        inv_sigma[c * kVertices + v] = 1.0f / e.sigma(v, c);
      }
    }
  }
  void Store(const float* from, Points* mesh) const {
    mesh->resize(kVertices, 3);
    for (int v = 0; v < kVertices; ++v) {
      for (int c = 0; c < 3; ++c) (*mesh)(v, c) = from[c * kVertices + v];
    }
  }
};

Refiner::Refiner(const RefineOptions& options) : options_(options) {
  options_.Validate();
  const std::vector<Spring> springs = GridSprings(FlatCloth(options_.cloth_side));
  std::map<int, Band> by_offset;
  for (const Spring& sp : springs) {
    const int off = sp.b - sp.a;
    Band& band = by_offset[off];
    if (band.rest.empty()) {
      band.offset = off;
      band.rest.assign(kVertices - off, 0.0f);
      band.weight.assign(kVertices - off, 0.0f);
    }
    band.rest[sp.a] = static_cast<float>(sp.rest * kNormScale);
    band.weight[sp.a] = 1.0f;
    pairs_.push_back({sp.a, sp.b});
    rests_.push_back(static_cast<float>(sp.rest * kNormScale));
  }
  for (auto& [off, band] : by_offset) bands_.push_back(std::move(band));
}

// The hot loop: plain loops over contiguous arrays that the compiler vectorizes (this file is
// built with -O3 and reassociation allowed, see CMakeLists.txt).
RefineLoss Refiner::Evaluate(Workspace& w, bool want_gradient) const {
  constexpr int n = kVertices;
  float* __restrict g = w.g;
  const float* __restrict s = w.s;
  const float* __restrict mu = w.mu;
  const float* __restrict is = w.inv_sigma;
  RefineLoss loss;

  float nll = 0.0f;
  for (int k = 0; k < 3 * n; ++k) {
    const float d = s[k] - mu[k];
    const float gd = d * is[k];
    nll += d * gd;
    g[k] = gd;
  }
  loss.nll = 0.5 * nll;

  float up = 0.0f;
  const float up_grad = -w.up_weight / n;
  for (int v = 0; v < n; ++v) {
    const float t = mu[2 * n + v] - s[2 * n + v];
    const bool on = t > 0.0f;
    up += on ? t : 0.0f;
    g[2 * n + v] += on ? up_grad : 0.0f;
  }
  loss.up = up / n;

  double spring = 0.0;
  const float two_w = 2.0f * w.spring_weight;
  for (const Band& band : bands_) {
    const int off = band.offset, m = n - off;
    const float* __restrict rest = band.rest.data();
    const float* __restrict wt = band.weight.data();
    float* __restrict tx = w.t;
    float* __restrict ty = w.t + n;
    float* __restrict tz = w.t + 2 * n;
    const float* __restrict x = s;
    const float* __restrict y = s + n;
    const float* __restrict z = s + 2 * n;
    float e2 = 0.0f;
    for (int k = 0; k < m; ++k) {
      const float dx = x[k + off] - x[k], dy = y[k + off] - y[k], dz = z[k + off] - z[k];
      const float l = std::sqrt(dx * dx + dy * dy + dz * dz);
      const float e = wt[k] * (l - rest[k]);
      e2 += e * e;
      const float c = two_w * e / std::max(l, 1e-20f);
      tx[k] = c * dx;
      ty[k] = c * dy;
      tz[k] = c * dz;
    }
    spring += e2;
    if (want_gradient) {
      for (int c = 0; c < 3; ++c) {
        float* __restrict gc = g + c * n;
        const float* __restrict tc = w.t + c * n;
        for (int k = 0; k < m; ++k) gc[k] -= tc[k];
        for (int k = 0; k < m; ++k) gc[k + off] += tc[k];
      }
    }
  }
  loss.spring = spring;
  loss.total = loss.nll + options_.spring_weight * loss.spring + options_.up_weight * loss.up;
  return loss;
}

RefineLoss Refiner::Loss(const GaussianMesh& estimate, const Points& mesh,
                         Points* gradient) const {
  estimate.Check("refinement estimate");
  CheckGridMesh(mesh, "refinement mesh");
  auto w = std::make_unique<Workspace>();
  w->up_weight = static_cast<float>(options_.up_weight);
  w->spring_weight = static_cast<float>(options_.spring_weight);
  w->Load(estimate, mesh);
  RefineLoss loss = Evaluate(*w, true);
  if (gradient) w->Store(w->g, gradient);
  return loss;
}

RefineLoss Refiner::ReferenceLoss(const GaussianMesh& e, const Eigen::MatrixXd& s,
                                  Eigen::MatrixXd* gradient) const {
  e.Check("refinement estimate");
  if (s.rows() != kVertices || s.cols() != 3 || !s.allFinite())
    throw InputError("refinement mesh: expected 1024 x 3 finite values");
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(kVertices, 3);
  RefineLoss loss;
  for (int v = 0; v < kVertices; ++v) {
    for (int c = 0; c < 3; ++c) {
      const double d = s(v, c) - e.mu(v, c);
      loss.nll += 0.5 * d * d / e.sigma(v, c);
      g(v, c) += d / e.sigma(v, c);
    }
    const double t = e.mu(v, 2) - s(v, 2);
    if (t > 0.0) {
      loss.up += t / kVertices;
      g(v, 2) -= options_.up_weight / kVertices;
    }
  }
  for (size_t i = 0; i < pairs_.size(); ++i) {
    const auto [a, b] = pairs_[i];
    const Eigen::Vector3d d = s.row(b) - s.row(a);
    const double l = d.norm(), err = l - rests_[i];
    loss.spring += err * err;
    if (l > 0.0) {
      const Eigen::Vector3d f = 2.0 * options_.spring_weight * err / l * d;
      g.row(a) -= f.transpose();
      g.row(b) += f.transpose();
    }
  }
  loss.total = loss.nll + options_.spring_weight * loss.spring + options_.up_weight * loss.up;
  if (gradient) *gradient = g;
  return loss;
}

RefineSummary Refiner::Refine(const GaussianMesh& estimate, Points* mesh) const {
  Stopwatch start;
  if (mesh == nullptr) throw std::invalid_argument("Refine: mesh must not be null");
  estimate.Check("refinement estimate");
  CheckGridMesh(*mesh, "refinement initial mesh");
  auto w = std::make_unique<Workspace>();
  w->up_weight = static_cast<float>(options_.up_weight);
  w->spring_weight = static_cast<float>(options_.spring_weight);
  w->Load(estimate, *mesh);
  constexpr int n = kVertices;
  float* __restrict s = w->s;
  for (int v = 0; v < n; ++v) s[2 * n + v] = std::max(s[2 * n + v], 0.0f);

  const int window = options_.window;
  std::vector<double> best_hist(window + 1);  // ring buffer of b_t
  const float step = static_cast<float>(options_.step);
  RefineSummary summary;
  RefineLoss best_loss;
  best_loss.total = INFINITY;
  int t = 0;
  for (;; ++t) {
    const RefineLoss loss = Evaluate(*w, true);
    if (t == 0) summary.initial_loss = loss.total;
    if (loss.total < best_loss.total) {
      best_loss = loss;
      std::copy(s, s + 3 * n, w->best);
    }
    best_hist[t % (window + 1)] = best_loss.total;
    if (t >= window) {
      const double before = best_hist[(t - window) % (window + 1)];
      if (before - best_loss.total <=
          options_.rel_tolerance * best_loss.total + options_.abs_tolerance) {
        summary.converged = true;
        break;
      }
    }
    if (t >= options_.max_iterations) break;
    const float* __restrict g = w->g;
    for (int k = 0; k < 3 * n; ++k) {
      s[k] -= step * static_cast<float>((g[k] > 0.0f) - (g[k] < 0.0f));
    }
    for (int v = 0; v < n; ++v) s[2 * n + v] = std::max(s[2 * n + v], 0.0f);
  }
  w->Store(w->best, mesh);
  summary.iterations = t;
  summary.final_loss = best_loss.total;
  summary.final_terms = best_loss;
  summary.time_ms =
      start.Milliseconds();
  char buf[200];
  std::snprintf(buf, sizeof buf, "%s after %d iterations: loss %.4g -> %.4g (%.2f ms)",
                summary.converged ? "stabilized" : "stopped at the iteration limit",
                summary.iterations, summary.initial_loss, summary.final_loss, summary.time_ms);
  summary.message = buf;
  return summary;
}

}  // namespace refold::estimate

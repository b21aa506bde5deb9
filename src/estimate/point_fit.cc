#include "estimate/point_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>

#include "core/clock.h"
#include "core/error.h"
#include "core/springs.h"
#include "estimate/point_grid.h"

namespace refold::estimate {

void PointFitOptions::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("PointFitOptions." + m); };
  auto positive = [](double v) { return v > 0 && std::isfinite(v); };
  if (rounds < 1) fail("rounds must be >= 1");
  if (iterations < 1) fail("iterations must be >= 1");
  if (!(data_step > 0 && data_step <= 1)) fail("data_step must be in (0, 1]");
  if (!positive(spacing)) fail("spacing must be finite and > 0");
  if (!positive(max_match_distance)) fail("max_match_distance must be finite and > 0");
  if (!positive(visible_distance)) fail("visible_distance must be finite and > 0");
  if (!(accept_ratio > 0 && accept_ratio <= 1)) fail("accept_ratio must be in (0, 1]");
}

namespace {

// The centroids of the points in each cube of a world-fixed grid of side `spacing`: two clouds
// of the same surface thin out to the same pattern, wherever they came from. Cubes in the
// lexicographic order of their (x, y, z) indices, each point summed in its cloud's order (by
// sorting packed cube keys, which allocates once where a map of cubes allocated per cube).
Points Thinned(const Points& points, double spacing) {
  // cube indices offset by 2^20 and packed 21 bits each: the clouds FitToPoints thins lie
  // within metres of the origin (an index stays far below 2^20 at any spacing over 1 um)
  std::vector<std::pair<uint64_t, int>> keys(points.rows());
  for (int q = 0; q < points.rows(); ++q) {
    uint64_t key = 0;
    for (int c = 0; c < 3; ++c) {
      const double cube = std::clamp(std::floor(points(q, c) / spacing), -1048576.0, 1048575.0);
      key = (key << 21) | static_cast<uint64_t>(static_cast<int64_t>(cube) + 1048576);
    }
    keys[q] = {key, q};
  }
  std::sort(keys.begin(), keys.end());
  Points thinned(points.rows(), 3);  // at most one centroid per point
  int cubes = 0;
  for (size_t k = 0; k < keys.size();) {
    Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
    size_t end = k;
    for (; end < keys.size() && keys[end].first == keys[k].first; ++end) {
      sum += points.row(keys[end].second).cast<double>();
    }
    thinned.row(cubes++) = (sum / static_cast<double>(end - k)).cast<float>();
    k = end;
  }
  thinned.conservativeResize(cubes, 3);
  return thinned;
}

// The vertices of a mesh in view, and a grid over their positions for the clouds' points to
// find their nearest one (built once per round, shared by both clouds' anchors).
struct InView {
  std::vector<bool> visible;
  std::vector<int> index;  // the vertices in view, ascending
  Points points;           // their positions, in that order
  PointGrid grid;          // over `points` (which it refers to: InView is not copied)

  InView(const Points& mesh, std::vector<bool> in_view, double radius)
      : visible(std::move(in_view)), index(Visible(visible)), points(Rows(mesh, index)),
        grid(points, radius) {}
  InView(const InView&) = delete;
  InView& operator=(const InView&) = delete;

 private:
  static std::vector<int> Visible(const std::vector<bool>& visible) {
    std::vector<int> index;
    for (int v = 0; v < kVertices; ++v) {
      if (visible[v]) index.push_back(v);
    }
    return index;
  }
  static Points Rows(const Points& mesh, const std::vector<int>& index) {
    Points p(index.size(), 3);
    for (size_t k = 0; k < index.size(); ++k) p.row(k) = mesh.row(index[k]);
    return p;
  }
};

// Per vertex of `mesh` in view: the sum and count of its matches in `cloud` (points whose
// nearest vertex in view it is, and its own nearest point), outliers left out. A vertex out of
// view takes no point: where the flap hangs close over the base, the flap's points would
// otherwise pull the hidden base up.
struct Anchors {
  Points sum = Points::Zero(kVertices, 3);
  std::vector<int> count = std::vector<int>(kVertices, 0);
  double mean_distance = 0;  // of the cloud's points to their nearest vertex in view (inliers)

  /// `cloud_grid` indexes `cloud` with a radius of at least the outlier distance (`max_d2` its
  /// square); `view` is of `mesh`, its grid of the same radius. `nearest_point`: each vertex's
  /// nearest point of `cloud` (index, squared distance), when the caller has it already.
  Anchors(const Points& mesh, const Points& cloud, const PointGrid& cloud_grid, const InView& view,
          float max_d2, const std::vector<std::pair<int, float>>* nearest_point = nullptr) {
    int inliers = 0;
    for (int q = 0; q < cloud.rows() && !view.index.empty(); ++q) {
      const auto [k, d2] = view.grid.Nearest(cloud.row(q));
      if (k < 0 || d2 > max_d2) continue;
      const int v = view.index[k];
      sum.row(v) += cloud.row(q);
      ++count[v];
      mean_distance += std::sqrt(d2);
      ++inliers;
    }
    if (inliers > 0) mean_distance /= inliers;
    for (int v = 0; v < kVertices; ++v) {
      if (!view.visible[v]) continue;
      const auto [q, d2] = nearest_point ? (*nearest_point)[v] : cloud_grid.Nearest(mesh.row(v));
      if (q < 0 || d2 > max_d2) continue;
      sum.row(v) += cloud.row(q);
      ++count[v];
    }
  }
  Eigen::RowVector3f Mean(int v) const { return sum.row(v) / static_cast<float>(count[v]); }
};

// Where each vertex with observed matches should go: by the difference of its anchors (towards
// its observed anchor when it has no synthetic one). In the interior of what is in view only
// along the surface normal (in its plane a vertex's anchors do not see it move), at the
// silhouette (the grid's edge, or where the view ends) in full. Held vertices do not move.
struct Targets {
  enum Pull { kNone, kAlongNormal, kFull };
  std::vector<Eigen::RowVector3f> target = std::vector<Eigen::RowVector3f>(kVertices);
  std::vector<Pull> pull = std::vector<Pull>(kVertices, kNone);
  std::vector<Eigen::RowVector3f> normal =
      std::vector<Eigen::RowVector3f>(kVertices, Eigen::RowVector3f::Zero());
  double residual = 0;  // the mean length of those moves (0: none)

  Targets(const Points& mesh, const Anchors& obs, const Anchors& syn,
          const std::vector<bool>& visible, const std::vector<bool>& pinned) {
    int moving = 0;
    for (int v = 0; v < kVertices; ++v) {
      if (pinned[v] || obs.count[v] == 0) continue;
      const Eigen::RowVector3f move = syn.count[v] > 0
                                          ? Eigen::RowVector3f(obs.Mean(v) - syn.Mean(v))
                                          : Eigen::RowVector3f(obs.Mean(v) - mesh.row(v));
      target[v] = mesh.row(v) + move;
      const int i = VertexRow(v), j = VertexCol(v);
      bool silhouette = i == 0 || j == 0 || i == kGrid - 1 || j == kGrid - 1;
      for (int k = 0; k < 4 && !silhouette; ++k) {
        const int n = VertexIndex(i + (k == 0) - (k == 1), j + (k == 2) - (k == 3));
        silhouette = visible[n] != visible[v];
      }
      pull[v] = silhouette ? kFull : kAlongNormal;
      if (!silhouette) {
        const Eigen::Vector3f du =
            (mesh.row(VertexIndex(i + 1, j)) - mesh.row(VertexIndex(i - 1, j))).transpose();
        const Eigen::Vector3f dv =
            (mesh.row(VertexIndex(i, j + 1)) - mesh.row(VertexIndex(i, j - 1))).transpose();
        normal[v] = du.cross(dv).normalized().transpose();
      }
      residual += silhouette ? move.norm() : std::abs(move.dot(normal[v]));
      ++moving;
    }
    residual = moving > 0 ? residual / moving : 0.0;
  }
};

// One Gauss-Seidel sweep over the springs in `order` (core/springs.h SweepOrder: the list order,
// forwards or backwards, in waves that need not wait for each other): each back to its rest length,
// bend springs at half strength; a pinned end does not move.
void ProjectSprings(const std::vector<Spring>& springs, const std::vector<int>& order,
                    const std::vector<bool>& pinned, Points* mesh) {
  Points& m = *mesh;
  for (const int k : order) {
    const Spring& sp = springs[k];
    const bool fa = pinned[sp.a], fb = pinned[sp.b];
    if (fa && fb) continue;
    const Eigen::RowVector3f d = m.row(sp.b) - m.row(sp.a);
    const float len = d.norm();
    if (len < 1e-9f) continue;
    const float strength = sp.type == SpringType::kBend ? 0.5f : 1.0f;
    const Eigen::RowVector3f fix = strength * (len - sp.rest) / len * d;
    if (fa) m.row(sp.b) -= fix;
    else if (fb) m.row(sp.a) += fix;
    else m.row(sp.a) += 0.5f * fix, m.row(sp.b) -= 0.5f * fix;
  }
}

void CheckInput(const Points& prior, const Points& observed, const std::vector<Pin>& pins) {
  if (prior.rows() != kVertices || !prior.allFinite()) {
    throw InputError("point fit: the prior must be a finite mesh of " + std::to_string(kVertices) +
                     " vertices, got " + std::to_string(prior.rows()));
  }
  if (observed.rows() == 0) throw InputError("point fit: the observed point cloud is empty");
  if (!observed.allFinite()) throw InputError("point fit: the observed point cloud has NaN or inf");
  for (const auto& [v, p] : pins) {
    if (v < 0 || v >= kVertices) {
      throw InputError("point fit: pinned vertex " + std::to_string(v) + " is not in [0, " +
                       std::to_string(kVertices) + ")");
    }
    if (!p.allFinite()) throw InputError("point fit: a pin's position is not finite");
  }
}

}  // namespace

PointFitResult FitToPoints(const Points& prior, const Points& observed, const std::vector<Pin>& pins,
                           const SyntheticView& synthetic, const PointFitOptions& options) {
  Stopwatch t0;
  options.Validate();
  CheckInput(prior, observed, pins);
  if (!synthetic) throw std::invalid_argument("FitToPoints: no synthetic view");
  const Points cloud = Thinned(observed, options.spacing);
  // every spring keeps its length in the prior: the prior's local shape, folds included
  const std::vector<Spring> springs = GridSprings(prior);
  const std::vector<int> sweeps[2] = {SweepOrder(springs, true), SweepOrder(springs, false)};
  std::vector<bool> pinned(kVertices, false);
  for (const auto& pin : pins) pinned[pin.first] = true;
  const double max_d = options.max_match_distance;
  const float max_d2 = static_cast<float>(std::pow(max_d, 2));
  const PointGrid cloud_grid(cloud, max_d);
  const float vis_d2 = static_cast<float>(std::pow(options.visible_distance, 2));
  const float step = static_cast<float>(options.data_step);

  PointFitResult r;
  const std::vector<bool> all(kVertices, true);
  r.distance_before =
      Anchors(prior, cloud, cloud_grid, InView(prior, all, max_d), max_d2).mean_distance;
  Points mesh = prior, best = prior;
  double best_residual = std::numeric_limits<double>::infinity();
  for (int round = 0;; ++round) {
    const Points seen = Thinned(synthetic(mesh), options.spacing);
    const PointGrid seen_grid(seen, std::max(max_d, options.visible_distance));
    // a vertex is in view when a synthetic point lies near it; that nearest point is also its
    // own match in the synthetic anchors
    std::vector<std::pair<int, float>> to_seen(kVertices);
    std::vector<bool> visible(kVertices, false);
    for (int v = 0; v < kVertices; ++v) {
      to_seen[v] = seen_grid.Nearest(mesh.row(v));
      visible[v] = to_seen[v].second <= vis_d2;
    }
    const InView view(mesh, std::move(visible), max_d);
    const Anchors obs(mesh, cloud, cloud_grid, view, max_d2),
        syn(mesh, seen, seen_grid, view, max_d2, &to_seen);
    const Targets t(mesh, obs, syn, view.visible, pinned);
    // the mesh that looks most like the observation is returned (the prior when no round helped)
    if (round == 0) r.residual_before = t.residual;
    if (t.residual < best_residual) best_residual = t.residual, best = mesh;
    if (round == options.rounds) break;
    ++r.rounds;
    for (int it = 0; it < options.iterations; ++it) {
      for (int v = 0; v < kVertices; ++v) {
        if (t.pull[v] == Targets::kNone) continue;
        Eigen::RowVector3f to = t.target[v] - mesh.row(v);
        if (t.pull[v] == Targets::kAlongNormal) to = to.dot(t.normal[v]) * t.normal[v];
        mesh.row(v) += step * to;
      }
      // forwards and backwards in turn, so that a move at one edge reaches the other
      ProjectSprings(springs, sweeps[it % 2], pinned, &mesh);
      for (const auto& [v, p] : pins) mesh.row(v) = p.cast<float>().transpose();
      for (int v = 0; v < kVertices; ++v) mesh(v, 2) = std::max(mesh(v, 2), 0.0f);
    }
  }
  r.kept_prior = !(best_residual < options.accept_ratio * r.residual_before);
  if (r.kept_prior) {  // no round explains the points clearly better than the prior
    best = prior;
    best_residual = r.residual_before;
  }
  r.residual_after = best_residual;
  r.distance_after =
      Anchors(best, cloud, cloud_grid, InView(best, all, max_d), max_d2).mean_distance;
  r.mesh = std::move(best);
  r.time_ms = t0.Milliseconds();
  return r;
}

}  // namespace refold::estimate

#include "predict/examples.h"

#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/normalize.h"
#include "core/progress.h"
#include "data/store.h"
#include "predict/net.h"

namespace refold::predict {

ManipulationExample ExampleFromSequence(const Sequence& seq, int k, int sequence_id) {
  if (k < 0 || k >= seq.manipulation_count()) {
    throw InputError("sequence " + std::to_string(sequence_id) + ": no manipulation " +
                     std::to_string(k));
  }
  const int first = seq.spans[k][0], last = seq.spans[k][1];
  const int frames = seq.frames();
  if (first < 0 || last <= first || last >= frames ||
      seq.positions.size() != static_cast<size_t>(frames) * kVertices * 3 ||
      seq.motions.size() != static_cast<size_t>(frames) * 6) {
    throw InputError("sequence " + std::to_string(sequence_id) + ": manipulation " +
                     std::to_string(k) + " has an inconsistent span or array sizes");
  }
  const int n = last - first;
  Points first_mesh = seq.Frame(first);
  CheckGridMesh(first_mesh, "sequence " + std::to_string(sequence_id) + " frame " +
                                std::to_string(first));
  NormFrame nf = ManipulationFrame(first_mesh);
  ManipulationExample ex;
  ex.sequence = sequence_id;
  ex.manipulation = k;
  auto pos = torch::from_blob(const_cast<float*>(seq.positions.data()) +
                                  static_cast<size_t>(first) * kVertices * 3,
                              {n + 1, kVertices, 3}, torch::kFloat32)
                 .clone();
  auto offset = torch::tensor({static_cast<float>(nf.centre.x()),
                               static_cast<float>(nf.centre.y()), 0.0f});
  ex.positions = ((pos - offset) * static_cast<float>(kNormScale)).contiguous();
  if (!torch::isfinite(ex.positions).all().item<bool>()) {
    throw InputError("sequence " + std::to_string(sequence_id) + ": NaN positions");
  }
  ex.motions = torch::from_blob(const_cast<float*>(seq.motions.data()) +
                                    static_cast<size_t>(first) * 6,
                                {n, 6}, torch::kFloat32)
                   .clone() *
               static_cast<float>(kNormScale);
  ex.motions = torch::nan_to_num(ex.motions, 0.0);  // a hand that holds nothing: zero
  auto g = torch::from_blob(const_cast<int16_t*>(seq.grasped.data()) +
                                static_cast<size_t>(first) * 2,
                            {n + 1, 2}, torch::kInt16);
  ex.grasped = g.to(torch::kLong).clone();
  return ex;
}

std::string DatasetId(const std::string& dir) {
  auto meta = data::ReadMeta(dir);
  std::string base = std::filesystem::path(dir).lexically_normal().filename().string();
  if (base.empty()) base = std::filesystem::path(dir).lexically_normal().parent_path().filename();
  std::string seed = meta.contains("seed") ? meta["seed"].dump() : "?";
  std::string n = meta.contains("sequences") ? meta["sequences"].dump() : "?";
  return base + ":seed=" + seed + ":sequences=" + n;
}

std::vector<ManipulationExample> LoadExamples(const std::string& dir, const std::string& split,
                                              int max_sequences, bool progress) {
  data::Dataset ds(dir);
  std::vector<int> ids = ds.Split(split);
  if (max_sequences > 0 && static_cast<int>(ids.size()) > max_sequences) ids.resize(max_sequences);
  std::vector<ManipulationExample> out;
  Progress bar("loading " + split, static_cast<long>(ids.size()), "sequences");
  for (size_t s = 0; s < ids.size(); ++s) {
    Sequence seq = ds.ReadSequence(ids[s]);
    for (int k = 0; k < seq.manipulation_count(); ++k) {
      out.push_back(ExampleFromSequence(seq, k, ids[s]));
    }
    if (progress) bar.Update(static_cast<long>(s + 1));
  }
  if (progress) bar.Finish(std::to_string(out.size()) + " manipulations");
  return out;
}

std::vector<ManipulationExample> SyntheticExamples(int count, int frames, int settle,
                                                   uint64_t seed) {
  if (frames < 2 || settle < 0 || settle >= frames - 1) {
    throw std::invalid_argument("SyntheticExamples: need frames >= 2 and 0 <= settle < frames-1");
  }
  std::vector<ManipulationExample> out;
  const int n = frames - 1, moving = n - settle;
  const int corners[4] = {VertexIndex(0, 0), VertexIndex(0, 31), VertexIndex(31, 0),
                          VertexIndex(31, 31)};
  for (int e = 0; e < count; ++e) {
    Rng rng(seed, e);
    int hands = rng.Uniform() < 1.0 / 3.0 ? 1 : 2;
    int c0 = static_cast<int>(rng.Below(4)), c1 = (c0 + 1 + static_cast<int>(rng.Below(3))) % 4;
    std::array<int, 2> g = {corners[c0], hands == 2 ? corners[c1] : -1};
    double dx = rng.Uniform(-1.0, 1.0), dy = rng.Uniform(-1.0, 1.0);
    auto flat = torch::zeros({kVertices, 3});
    for (int v = 0; v < kVertices; ++v) {
      flat[v][0] = 0.7 * GeodesicCoord(VertexRow(v));
      flat[v][1] = 0.7 * GeodesicCoord(VertexCol(v));
    }
    // weight of each vertex for each hand: falls off with geodesic distance to the grasp
    auto w = torch::zeros({2, kVertices});
    for (int h = 0; h < hands; ++h) {
      auto gu = Geodesic(g[h]);
      for (int v = 0; v < kVertices; ++v) {
        double d = (Geodesic(v) - gu).norm();
        w[h][v] = std::exp(-2.0 * d * d);
      }
    }
    ManipulationExample ex;
    ex.positions = torch::zeros({n + 1, kVertices, 3});
    ex.motions = torch::zeros({n, 6});
    ex.grasped = torch::full({n + 1, 2}, -1, torch::kLong);
    auto disp = torch::zeros({2, 3});  // accumulated hand displacement
    auto cur = flat.clone();
    ex.positions[0] = cur;
    for (int f = 0; f < n; ++f) {
      if (f <= moving) {
        ex.grasped[f][0] = g[0];
        ex.grasped[f][1] = g[1];
      }
      if (f < moving) {
        double s = M_PI * (f + 0.5) / moving;
        for (int h = 0; h < hands; ++h) {
          ex.motions[f][3 * h + 0] = dx / moving;
          ex.motions[f][3 * h + 1] = dy / moving;
          ex.motions[f][3 * h + 2] = 0.4 * std::cos(s) * M_PI / (2.0 * moving);
        }
      }
      disp += ex.motions[f].reshape({2, 3});
      // target: flat + weighted hand displacement; the cloth relaxes toward it
      auto target = flat + torch::matmul(w.t(), disp);
      if (f >= moving) target.select(1, 2).mul_(0.0);  // released: falls back onto the table
      cur = cur + 0.3 * (target - cur);
      ex.positions[f + 1] = cur;
    }
    out.push_back(std::move(ex));
  }
  return out;
}

torch::Tensor RotateZ(const torch::Tensor& xyz, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  auto r = torch::tensor({c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0}, xyz.options()).reshape({3, 3});
  return torch::matmul(xyz, r.t());
}

Batch MakeBatch(const std::vector<const ManipulationExample*>& examples, Rng* rng, bool rotate,
                int max_frames, int fixed_start) {
  const int64_t b = static_cast<int64_t>(examples.size());
  std::vector<int64_t> start(b);
  for (int64_t k = 0; k < b; ++k) {
    const int64_t n = examples[k]->steps();
    if (n < 1) throw InputError("a manipulation example has no motion frames");
    start[k] = fixed_start >= 0 ? std::min<int64_t>(fixed_start, n - 1)
                                : static_cast<int64_t>(rng->Below(n));
  }
  return MakeBatchAt(examples, start, rng, rotate, max_frames);
}

Batch MakeBatchAt(const std::vector<const ManipulationExample*>& examples,
                  const std::vector<int64_t>& start, Rng* rng, bool rotate, int max_frames) {
  const int64_t b = static_cast<int64_t>(examples.size());
  if (static_cast<int64_t>(start.size()) != b) {
    throw std::invalid_argument("MakeBatchAt: one start per example");
  }
  std::vector<int64_t> len(b);
  int64_t t = 0;
  for (int64_t k = 0; k < b; ++k) {
    const int64_t n = examples[k]->steps();
    if (n < 1) throw InputError("a manipulation example has no motion frames");
    if (start[k] < 0 || start[k] >= n) {
      throw std::invalid_argument("MakeBatchAt: start outside the example");
    }
    len[k] = n - start[k];
    if (max_frames > 0) len[k] = std::min<int64_t>(len[k], max_frames);
    t = std::max(t, len[k]);
  }
  Batch batch;
  batch.shape = torch::zeros({b, kVertices, kShapeChannels});
  batch.motions = torch::zeros({b, t, kMotionInputs});
  batch.target = torch::zeros({b, t, kVertices, 3});
  batch.mask = torch::zeros({b, t});
  for (int64_t k = 0; k < b; ++k) {
    const auto& ex = *examples[k];
    const int64_t i = start[k], l = len[k];
    auto pos = ex.positions.slice(0, i, i + l + 1);   // s_i .. s_{i+l}
    auto mot = ex.motions.slice(0, i, i + l).reshape({l, 2, 3});
    if (rotate) {
      double a = rng->Uniform(0.0, 2.0 * M_PI);
      pos = RotateZ(pos, a);
      mot = RotateZ(mot, a);
    }
    batch.shape[k].slice(1, 0, 3).copy_(pos[0]);
    for (int h = 0; h < 2; ++h) {
      int64_t v = ex.grasped[i][h].item<int64_t>();
      if (v >= 0) batch.shape[k][v][3 + h] = 1.0f;
    }
    batch.motions[k].slice(0, 0, l).copy_(mot.reshape({l, 6}));
    batch.target[k].slice(0, 0, l).copy_(pos.slice(0, 1, l + 1));
    batch.mask[k].slice(0, 0, l).fill_(1.0f);
  }
  return batch;
}

torch::Tensor MaskedMse(const torch::Tensor& prediction, const Batch& batch) {
  auto d = (prediction - batch.target).pow(2).mean({2, 3});  // [B, T]
  return (d * batch.mask).sum() / batch.mask.sum().clamp_min(1.0);
}

}  // namespace refold::predict

#include "correct/optimize.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "core/clock.h"
#include "core/enum_names.h"
#include "core/error.h"

namespace refold::correct {
namespace {

void CheckProblem(const TrajectoryProblem& p) {
  predict::CheckShapeTensor(p.shape, "current shape");
  predict::CheckMotionTensor(p.motions, "remaining motions");
  if (p.shape.size(0) != 1 || p.motions.size(0) != 1) {
    throw InputError("trajectory problem: expected one shape and one trajectory (batch 1)");
  }
  if (p.goal.dim() != 2 || p.goal.size(0) != kVertices || p.goal.size(1) != 3) {
    std::ostringstream s;
    s << "goal: expected [1024, 3], got " << p.goal.sizes();
    throw InputError(s.str());
  }
  if (!torch::isfinite(p.goal).all().item<bool>()) throw InputError("goal: not finite (NaN)");
  if (p.free_frames < 0 || p.free_frames > p.motions.size(1)) {
    throw InputError("trajectory problem: free_frames " + std::to_string(p.free_frames) +
                     " outside [0, " + std::to_string(p.motions.size(1)) + "]");
  }
}

int Hands(const TrajectoryProblem& p) {
  return std::max(1, static_cast<int>(p.hand_active[0]) + static_cast<int>(p.hand_active[1]));
}

constexpr EnumNames<Method, 2> kMethodNames = {{{Method::kAdam, "adam"}, {Method::kCem, "cem"}}};

}  // namespace

Method ParseMethod(const std::string& name) { return ParseEnum(kMethodNames, name, "optimizer"); }

std::string ToString(Method m) { return EnumName(kMethodNames, m); }

namespace {

// std::invalid_argument "STRUCT.FIELD must be ..." unless `ok`.
void Require(bool ok, const char* owner, const char* field, const char* must) {
  if (!ok) throw std::invalid_argument(std::string(owner) + "." + field + " must be " + must);
}

bool Positive(double v) { return v > 0 && std::isfinite(v); }
bool NonNegative(double v) { return v >= 0 && std::isfinite(v); }

}  // namespace

void AdamOptions::Validate() const {
  Require(max_iterations >= 0, "AdamOptions", "max_iterations", ">= 0");
  Require(Positive(learning_rate), "AdamOptions", "learning_rate", "finite and > 0");
  Require(beta1 >= 0 && beta1 < 1, "AdamOptions", "beta1", "in [0, 1)");
  Require(beta2 >= 0 && beta2 < 1, "AdamOptions", "beta2", "in [0, 1)");
  Require(Positive(epsilon), "AdamOptions", "epsilon", "finite and > 0");
}

void CemOptions::Validate() const {
  Require(population >= 2, "CemOptions", "population", ">= 2");
  Require(elites >= 1 && elites <= population, "CemOptions", "elites", "in [1, population]");
  Require(iterations >= 0, "CemOptions", "iterations", ">= 0");
  Require(Positive(sigma_end), "CemOptions", "sigma_end", "finite and > 0");
  Require(NonNegative(sigma_mid), "CemOptions", "sigma_mid", "finite and >= 0");
  Require(smoothing >= 0 && smoothing < 1, "CemOptions", "smoothing", "in [0, 1)");
}

void GaussNewtonOptions::Validate() const {
  Require(max_iterations >= 0, "GaussNewtonOptions", "max_iterations", ">= 0");
  Require(rollout_threads >= 1 && rollout_threads <= 64, "GaussNewtonOptions", "rollout_threads",
          "in [1, 64]");
}

void OptimizerOptions::Validate() const {
  Require(NonNegative(length_weight), "OptimizerOptions", "length_weight", "finite and >= 0");
  Require(Positive(loss_threshold), "OptimizerOptions", "loss_threshold", "finite and > 0");
  Require(NonNegative(max_release_shift), "OptimizerOptions", "max_release_shift",
          "finite and >= 0");
  Require(NonNegative(max_total_release_shift), "OptimizerOptions", "max_total_release_shift",
          "finite and >= 0");
  Require(NonNegative(time_limit_s), "OptimizerOptions", "time_limit_s", "finite and >= 0");
  adam.Validate();
  cem.Validate();
  gauss_newton.Validate();
}

torch::Tensor OutcomeInGoalFrame(const torch::Tensor& outcome, const torch::Tensor& goal,
                                 GoalFrame frame) {
  if (frame == GoalFrame::kWorld) return outcome;
  auto g = goal.to(outcome.scalar_type());
  auto centre = [](const torch::Tensor& t, int64_t dim) { return (t.amax(dim) + t.amin(dim)) / 2; };
  auto xy = torch::tensor({1.0, 1.0, 0.0}, outcome.options());
  auto shift = (centre(g, 0).unsqueeze(0) - centre(outcome, 1)) * xy;  // [B, 3], no z
  return outcome + shift.unsqueeze(1);
}

namespace {
// the MSE part of eq. 4 per candidate: [B]
torch::Tensor GoalMse(const torch::Tensor& outcome, const torch::Tensor& goal, GoalFrame frame) {
  auto g = goal.to(outcome.scalar_type()).unsqueeze(0);
  return (OutcomeInGoalFrame(outcome, goal, frame) - g).pow(2).mean({1, 2});
}
}  // namespace

torch::Tensor TrajectoryLoss(const torch::Tensor& outcome, const torch::Tensor& motions,
                             const torch::Tensor& goal, double length_weight, int hands,
                             GoalFrame frame) {
  auto mse = GoalMse(outcome, goal, frame);
  if (length_weight == 0) return mse;
  const int64_t b = motions.size(0), t = motions.size(1);
  auto per_hand = motions.reshape({b, t, 2, 3});
  auto norms = (per_hand.pow(2).sum(-1) + 1e-12).sqrt();  // [B, T, 2]
  auto len = norms.sum({1, 2}) / static_cast<double>(std::max(1, hands));
  return mse + length_weight * len;
}

torch::Tensor FreeMask(const TrajectoryProblem& p) {
  auto mask = torch::zeros({1, p.motions.size(1), 6}, p.motions.options());
  for (int h = 0; h < 2; ++h) {
    if (!p.hand_active[h] || p.free_frames == 0) continue;
    mask.index({0, torch::indexing::Slice(0, p.free_frames),
                torch::indexing::Slice(3 * h, 3 * h + 3)})
        .fill_(1.0);
  }
  return mask;
}

namespace {

// The two trust regions on release-point shifts `shift` [B, 3] of one hand: each row is scaled
// onto the ball of radius r (this correction; r = 0: none), then prior + row is projected onto
// the ball of radius total (the whole manipulation; 0: none). The projection is onto a convex
// set that holds `prior`, so it never lengthens the row: both bounds hold afterwards.
torch::Tensor BoundShift(torch::Tensor shift, const std::array<double, 3>& prior, double r,
                         double total) {
  if (r > 0) shift = shift * (r / (shift.norm(2, 1, true) + 1e-30)).clamp_max(1.0);
  if (total > 0) {
    auto p = torch::tensor({prior[0], prior[1], prior[2]}, shift.options()).unsqueeze(0);
    auto sum = p + shift;
    shift = sum * (total / (sum.norm(2, 1, true) + 1e-30)).clamp_max(1.0) - p;
  }
  return shift;
}

// Applies BoundShift to the release-point shift (sum over the free frames of x - x0, per hand),
// spreading the excess evenly over the free frames.
torch::Tensor LimitReleaseShift(const torch::Tensor& x, const torch::Tensor& x0,
                                const TrajectoryProblem& p, const OptimizerOptions& o) {
  if ((o.max_release_shift <= 0 && o.max_total_release_shift <= 0) || p.free_frames == 0) {
    return x;
  }
  auto out = x.clone();
  const auto free = torch::indexing::Slice(0, p.free_frames);
  for (int h = 0; h < 2; ++h) {
    if (!p.hand_active[h]) continue;
    const auto cols = torch::indexing::Slice(3 * h, 3 * h + 3);
    auto shift = (x - x0).index({0, free, cols}).sum(0).unsqueeze(0);  // [1, 3]
    auto bounded = BoundShift(shift, p.prior_release_shift[h], o.max_release_shift,
                              o.max_total_release_shift);
    auto excess = (shift - bounded)[0] / static_cast<double>(p.free_frames);
    out.index({0, free, cols}).sub_(excess.unsqueeze(0));
  }
  return out;
}

CorrectionSummary RunAdam(const predict::Predictor& predictor, TrajectoryProblem* p,
                          const OptimizerOptions& o, const Stopwatch& start) {
  CorrectionSummary s;
  const int hands = Hands(*p);
  const auto dtype = predictor.dtype();
  auto mask = FreeMask(*p).to(dtype);
  auto goal = p->goal.to(dtype);
  auto shape = p->shape.to(dtype);
  auto x = (p->motions.to(dtype) * mask).detach().clone();
  const auto x0 = x.clone();
  auto fixed = (p->motions.to(dtype) * (1 - mask)).detach();  // non-free rows as given
  auto loss_fn = [&](const torch::Tensor& out, const torch::Tensor& m) {
    return TrajectoryLoss(out, m, goal, o.length_weight, hands, o.goal_frame);
  };
  auto m1 = torch::zeros_like(x), m2 = torch::zeros_like(x);
  torch::Tensor best = x + fixed;
  double best_loss = 0;
  for (int it = 0;; ++it) {
    auto g = predictor.FinalGradient(shape, x + fixed, loss_fn);
    ++s.rollouts;
    const double loss = g.loss[0].item<double>();
    if (it == 0) {
      s.initial_loss = loss;
      s.initial_mse = GoalMse(g.outcome, goal, o.goal_frame)[0].item<double>();
      best_loss = loss;
      s.final_mse = s.initial_mse;
    }
    if (loss < best_loss || it == 0) {
      best_loss = loss;
      best = (x + fixed).detach().clone();
      s.final_mse = GoalMse(g.outcome, goal, o.goal_frame)[0].item<double>();
    }
    if (loss < o.loss_threshold || it >= o.adam.max_iterations ||
        o.OutOfTime(start)) {
      break;
    }
    auto grad = g.grad * mask;
    m1 = o.adam.beta1 * m1 + (1 - o.adam.beta1) * grad;
    m2 = o.adam.beta2 * m2 + (1 - o.adam.beta2) * grad * grad;
    const double c1 = 1 - std::pow(o.adam.beta1, it + 1), c2 = 1 - std::pow(o.adam.beta2, it + 1);
    x = (x - o.adam.learning_rate * (m1 / c1) / ((m2 / c2).sqrt() + o.adam.epsilon)) * mask;
    x = LimitReleaseShift(x, x0, *p, o);
    ++s.iterations;
  }
  s.final_loss = best_loss;
  p->motions = best.to(p->motions.scalar_type());
  return s;
}

// The CEM basis: per active hand, 3 release-point shift columns and 3 mid-course offset columns,
// each a [T] per-frame motion profile.
struct CemBasis {
  std::vector<int> hand, axis, kind;    // per parameter; kind 0 = release shift, 1 = mid-course
  std::vector<double> sigma0;
  torch::Tensor profiles;               // [P, T] per-frame motion per unit parameter
};

CemBasis MakeBasis(const TrajectoryProblem& p, const OptimizerOptions& o, torch::Dtype dtype) {
  CemBasis b;
  const int64_t t = p.motions.size(1);
  const int f = p.free_frames;
  auto ramp = torch::zeros({t}, torch::kFloat64);
  auto bump = torch::zeros({t}, torch::kFloat64);
  for (int k = 0; k < f; ++k) {
    ramp[k] = 1.0 / f;
    bump[k] = std::sin(M_PI * (k + 1) / f) - std::sin(M_PI * k / f);
  }
  std::vector<torch::Tensor> rows;
  for (int h = 0; h < 2; ++h) {
    if (!p.hand_active[h]) continue;
    const int kinds = o.cem.sigma_mid > 0 ? 2 : 1;  // sigma 0: release shifts only
    for (int kind = 0; kind < kinds; ++kind) {
      for (int a = 0; a < 3; ++a) {
        b.hand.push_back(h);
        b.axis.push_back(a);
        b.kind.push_back(kind);
        b.sigma0.push_back(kind == 0 ? o.cem.sigma_end : o.cem.sigma_mid);
        rows.push_back(kind == 0 ? ramp : bump);
      }
    }
  }
  b.profiles = rows.empty() ? torch::zeros({0, t}, dtype) : torch::stack(rows).to(dtype);
  return b;
}

// The release-shift parameters of each hand held to both trust regions (BoundShift; a ramp
// profile sums to 1 over the free frames, so those parameters are the shift itself).
torch::Tensor LimitShiftParams(torch::Tensor params, const CemBasis& b, const TrajectoryProblem& p,
                               const OptimizerOptions& o) {
  if (o.max_release_shift <= 0 && o.max_total_release_shift <= 0) return params;
  for (int h = 0; h < 2; ++h) {
    std::vector<int64_t> cols;
    for (size_t k = 0; k < b.hand.size(); ++k) {
      if (b.hand[k] == h && b.kind[k] == 0) cols.push_back(static_cast<int64_t>(k));
    }
    if (cols.empty()) continue;
    auto idx = torch::tensor(cols, torch::kLong);
    auto shift = params.index_select(1, idx);  // [B, 3]: the ramp profile sums to 1
    params.index_copy_(1, idx, BoundShift(shift, p.prior_release_shift[h], o.max_release_shift,
                                          o.max_total_release_shift));
  }
  return params;
}

// motions [B, T, 6] = base + sum_p params[:, p] * profile_p on (hand_p, axis_p).
torch::Tensor CandidateMotions(const torch::Tensor& base, const CemBasis& b,
                               const torch::Tensor& params) {
  const int64_t n = params.size(0);
  auto m = base.expand({n, base.size(1), 6}).clone();
  for (size_t k = 0; k < b.hand.size(); ++k) {
    const int col = 3 * b.hand[k] + b.axis[k];
    auto add = params.index({torch::indexing::Slice(), static_cast<int64_t>(k)}).unsqueeze(1) *
               b.profiles[k].unsqueeze(0);  // [B, T]
    m.select(2, col).add_(add);
  }
  return m;
}

CorrectionSummary RunCem(const predict::Predictor& predictor, TrajectoryProblem* p,
                         const OptimizerOptions& o, const Stopwatch& start) {
  CorrectionSummary s;
  const int hands = Hands(*p);
  const auto dtype = predictor.dtype();
  auto goal = p->goal.to(dtype);
  auto shape = p->shape.to(dtype);
  auto base = p->motions.to(dtype);
  CemBasis basis = MakeBasis(*p, o, dtype);
  const int64_t np = static_cast<int64_t>(basis.hand.size());
  auto eval = [&](const torch::Tensor& params, torch::Tensor* mse) {
    auto m = CandidateMotions(base, basis, params);
    auto out = predictor.Final(shape, m);
    s.rollouts += static_cast<int>(params.size(0));
    if (mse) *mse = GoalMse(out, goal, o.goal_frame);
    return TrajectoryLoss(out, m, goal, o.length_weight, hands, o.goal_frame);
  };
  torch::Tensor mse0;
  auto zero = torch::zeros({1, np}, dtype);
  s.initial_loss = eval(zero, &mse0)[0].item<double>();
  s.initial_mse = mse0[0].item<double>();
  double best_loss = s.initial_loss;
  s.final_mse = s.initial_mse;
  auto best = zero[0].clone();
  auto mean = torch::zeros({np}, dtype);
  auto sigma = torch::tensor(basis.sigma0, torch::kFloat64).to(dtype);
  torch::manual_seed(12345);  // candidates are seeded: the same problem gives the same answer
  for (int it = 0; np > 0 && best_loss >= o.loss_threshold && it < o.cem.iterations; ++it) {
    if (o.OutOfTime(start)) break;
    auto params = LimitShiftParams(
        mean.unsqueeze(0) + torch::randn({o.cem.population, np}, dtype) * sigma, basis, *p, o);
    params[0] = best;  // the incumbent competes again, so the result never gets worse
    torch::Tensor mse;
    auto loss = eval(params, &mse);
    auto order = std::get<1>(loss.sort());
    const int64_t top = order[0].item<int64_t>();
    const double top_loss = loss[top].item<double>();
    if (top_loss < best_loss) {
      best_loss = top_loss;
      best = params[top].clone();
      s.final_mse = mse[top].item<double>();
    }
    auto elite = params.index_select(0, order.slice(0, 0, o.cem.elites));
    mean = o.cem.smoothing * mean + (1 - o.cem.smoothing) * elite.mean(0);
    sigma = o.cem.smoothing * sigma + (1 - o.cem.smoothing) * ((elite - elite.mean(0)).pow(2).mean(0).sqrt() + 1e-4);
    ++s.iterations;
  }
  s.final_loss = best_loss;
  p->motions = CandidateMotions(base, basis, best.unsqueeze(0)).to(p->motions.scalar_type());
  return s;
}

}  // namespace

CorrectionSummary OptimizeTrajectory(const predict::Predictor& predictor, TrajectoryProblem* p,
                                     const OptimizerOptions& options) {
  options.Validate();
  CheckProblem(*p);
  const Stopwatch start;
  const double cpu0 = ThreadCpuSeconds();
  CorrectionSummary s = options.method == Method::kAdam ? RunAdam(predictor, p, options, start)
                                                        : RunCem(predictor, p, options, start);
  s.method = ToString(options.method);
  s.time_s = start.Seconds();
  s.cpu_s = ThreadCpuSeconds() - cpu0;
  s.converged = s.final_loss < options.loss_threshold;
  std::ostringstream msg;
  msg << s.method << ": loss " << s.initial_loss << " -> " << s.final_loss << " in "
      << s.iterations << " iterations (" << s.rollouts << " rollouts, " << s.time_s << " s)"
      << (s.converged ? ", converged" : "");
  s.message = msg.str();
  return s;
}

}  // namespace refold::correct

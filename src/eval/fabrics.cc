#include "eval/fabrics.h"

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/grid.h"
#include "core/metrics.h"
#include "core/parallel.h"
#include "core/stats.h"
#include "eval/report_text.h"
#include "render/render.h"

namespace refold::eval {
namespace {

// The paper's mean IoU over its six goals on three real cloths (§VII-G, Fig. 9).
constexpr double kPaperIou = 0.904;

// A report's number with `digits` decimals.
std::string Num(const nlohmann::json& x, int digits) { return Fixed(x.get<double>(), digits); }

// The fold options of one attempt: the world's fabric, and the robot's model of it.
FoldOptions AttemptOptions(const FabricsEvalOptions& o, const std::string& fabric, bool correct) {
  FoldOptions f = o.fold;
  f.material = sim::Material::Named(fabric);
  f.robot_material = sim::Material::Named(o.robot_knows_fabric ? fabric : o.goal_fabric);
  f.controller.correct = correct;
  return f;
}

// One cell of the picture: the goal (red) and the outcome (blue) filled from above, purple
// where they overlap, `side_m` meters across around the goal's XY box centre.
cv::Mat Overlay(const Points& goal, const Points& outcome, int pixels, double side_m) {
  const Eigen::Vector2f lo = goal.leftCols<2>().colwise().minCoeff();
  const Eigen::Vector2f hi = goal.leftCols<2>().colwise().maxCoeff();
  const Eigen::Vector2f centre = (lo + hi) / 2;
  const double scale = pixels / side_m;
  auto fill = [&](const Points& mesh) {
    cv::Mat mask(pixels, pixels, CV_8U, cv::Scalar(0));
    for (const auto& f : GridFaces()) {
      cv::Point p[3];
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2f q = mesh.row(f[k]).head<2>().transpose() - centre;
        // image rows grow downwards, y upwards
        p[k] = cv::Point(static_cast<int>(std::lround(pixels / 2.0 + q.x() * scale)),
                         static_cast<int>(std::lround(pixels / 2.0 - q.y() * scale)));
      }
      cv::fillConvexPoly(mask, p, 3, cv::Scalar(255));
    }
    return mask;
  };
  const cv::Mat g = fill(goal), s = fill(outcome);
  cv::Mat image(pixels, pixels, CV_8UC3, cv::Scalar(255, 255, 255));
  image.setTo(cv::Scalar(90, 90, 230), g);               // goal only: red (BGR)
  image.setTo(cv::Scalar(230, 150, 60), s);              // outcome only: blue
  cv::Mat both;
  cv::bitwise_and(g, s, both);
  image.setTo(cv::Scalar(170, 90, 150), both);           // both: purple
  return image;
}

}  // namespace

std::vector<FabricGoal> DefaultFabricGoals() {
  auto m = [](const char* text) { return manip::Manipulation::Parse(text); };
  return {{"half", m("-1 -1 -1 1 1.4 0")},      {"quarter", m("-1 -1 -1 1 0.7 0")},
          {"diagonal", m("-1 -1 nan nan 1.4 1.4")}, {"corner", m("-1 -1 nan nan 0.7 0.7")},
          {"top edge", m("-1 1 1 1 0 -1")},     {"across", m("1 -1 nan nan -1.2 0.5")}};
}

void FabricsEvalOptions::Validate() const {
  fold.Validate();
  perturbation.Validate();
  if (goals.empty()) throw InputError("eval fabrics: no goals");
  if (fabrics.empty()) throw InputError("eval fabrics: no fabrics");
  std::set<std::string> seen;
  for (const auto& f : fabrics) {
    sim::Material::Named(f);  // InputError naming the known fabrics
    if (!seen.insert(f).second) throw InputError("eval fabrics: fabric '" + f + "' given twice");
  }
  sim::Material::Named(goal_fabric);
  seen.clear();
  for (const auto& g : goals) {
    if (!seen.insert(g.name).second) {
      throw InputError("eval fabrics: goal '" + g.name + "' given twice");
    }
  }
  if (jobs < 1 || jobs > 256) {
    throw InputError("eval fabrics: --jobs must be in [1, 256], got " + std::to_string(jobs));
  }
}

namespace {

// One fabric's attempt at one goal, without (0) and with (1) correction.
struct Attempt {
  OutcomeScore score[2];
  int corrections = 0;
  std::string belief;  // the planner's at the last check, with correction
  Points outcome;      // with correction, in the goal frame
};

// The goals (the goal fabric's undisturbed folds of the flat cloth) and each fabric's own
// undisturbed fold of them, [fabric * goals + goal]: no robot, no perturbation.
void FoldGoals(const FabricsEvalOptions& o, std::vector<Points>* goals, std::vector<Points>* own) {
  const int ng = static_cast<int>(o.goals.size()), nf = static_cast<int>(o.fabrics.size());
  goals->assign(ng, Points());
  own->assign(static_cast<size_t>(ng) * nf, Points());
  ParallelFor(ng * (nf + 1), o.jobs, [&](int k) {
    const int g = k % ng, f = k / ng - 1;  // f = -1: the goal itself
    FoldOptions fo = o.fold;
    fo.material = sim::Material::Named(f < 0 ? o.goal_fabric : o.fabrics[f]);
    const Points out = UndisturbedOutcome(FlatCloth(), o.goals[g].manipulation, fo);
    (f < 0 ? (*goals)[g] : (*own)[static_cast<size_t>(f) * ng + g]) = out;
  });
}

// Every fabric's attempt at every goal from its seeded perturbed start, [fabric * goals + goal].
std::vector<Attempt> RunAttempts(const Models& models, const FabricsEvalOptions& o,
                                 const std::vector<Points>& goals) {
  const int ng = static_cast<int>(o.goals.size()), nf = static_cast<int>(o.fabrics.size());
  const GoalFrame frame = o.fold.goal_frame();
  std::vector<Attempt> attempts(static_cast<size_t>(ng) * nf);
  std::mutex log_mu;
  ParallelFor(2 * ng * nf, o.jobs, [&](int k) {
    const int with = k % 2, cell = k / 2, f = cell / ng, g = cell % ng;
    const Points start = correct::PerturbStart(FlatCloth(), o.perturbation, o.seed, g);
    const FoldOptions fo = AttemptOptions(o, o.fabrics[f], with == 1);
    const correct::FoldResult r = Fold(models, start, o.goals[g].manipulation, goals[g], fo);
    Attempt& a = attempts[cell];
    a.score[with] = ScoreOutcome(r.outcome, goals[g], frame);
    if (with) {
      a.corrections = r.corrections();
      if (!r.checks.empty()) a.belief = r.checks.back().belief;
      a.outcome = InGoalFrame(r.outcome, goals[g], frame);
    }
    if (o.progress) {
      std::lock_guard<std::mutex> lock(log_mu);
      std::cerr << "eval fabrics: " << o.fabrics[f] << " " << o.goals[g].name
                << (with ? " with" : " without") << " correction: iou " << a.score[with].iou
                << ", error " << a.score[with].error << ", " << r.corrections()
                << " corrections\n";
    }
  });
  return attempts;
}

// The report: every run, the means per fabric and over all, the settings.
nlohmann::json FabricsReport(const FabricsEvalOptions& o, const std::vector<Points>& goals,
                             const std::vector<Points>& own, const std::vector<Attempt>& attempts) {
  const int ng = static_cast<int>(o.goals.size()), nf = static_cast<int>(o.fabrics.size());
  const GoalFrame frame = o.fold.goal_frame();
  nlohmann::json j;
  j["experiment"] = "fabrics";
  j["goal_fabric"] = o.goal_fabric;
  j["robot_model"] = o.robot_knows_fabric ? "the world's fabric" : "the goal fabric";
  j["goal_frame"] = ToString(frame);
  j["paper_iou_mean"] = kPaperIou;
  j["goals"] = nlohmann::json::array();
  for (const auto& g : o.goals) {
    j["goals"].push_back({{"name", g.name}, {"manipulation", g.manipulation.ToString()}});
  }
  j["runs"] = nlohmann::json::array();
  std::vector<double> all_iou[2], all_err[2];
  for (int f = 0; f < nf; ++f) {
    std::vector<double> iou[2], err[2], diff, diff_iou;
    for (int g = 0; g < ng; ++g) {
      const Attempt& a = attempts[static_cast<size_t>(f) * ng + g];
      const OutcomeScore d = ScoreOutcome(own[static_cast<size_t>(f) * ng + g], goals[g], frame);
      diff.push_back(d.error);
      diff_iou.push_back(d.iou);
      nlohmann::json run = {{"fabric", o.fabrics[f]},
                            {"goal", o.goals[g].name},
                            {"goal_difference", d.error},
                            {"goal_difference_iou", d.iou},
                            {"corrections", a.corrections},
                            {"belief", a.belief}};
      for (int w = 0; w < 2; ++w) {
        iou[w].push_back(a.score[w].iou);
        err[w].push_back(a.score[w].error);
        all_iou[w].push_back(a.score[w].iou);
        all_err[w].push_back(a.score[w].error);
        run[w ? "with_correction" : "without_correction"] = {{"iou", a.score[w].iou},
                                                             {"error", a.score[w].error}};
      }
      j["runs"].push_back(run);
    }
    j["fabrics"][o.fabrics[f]] = {
        {"goal_difference", Summarize(diff).mean},
        {"goal_difference_iou", Summarize(diff_iou).mean},
        {"with_correction",
         {{"iou", Summarize(iou[1]).mean}, {"error", Summarize(err[1]).mean}}},
        {"without_correction",
         {{"iou", Summarize(iou[0]).mean}, {"error", Summarize(err[0]).mean}}}};
  }
  j["iou_mean"] = {{"with_correction", Summarize(all_iou[1]).mean},
                   {"without_correction", Summarize(all_iou[0]).mean}};
  j["error_mean"] = {{"with_correction", Summarize(all_err[1]).mean},
                     {"without_correction", Summarize(all_err[0]).mean}};
  j["fabric_names"] = o.fabrics;
  j["settings"] = FoldSettings(o.fold);
  j["settings"].erase("material");
  j["settings"].erase("robot_material");
  j["settings"]["perturbation"] = {{"translation_m", o.perturbation.translation},
                                   {"rotation_deg", o.perturbation.rotation_deg},
                                   {"seed", o.seed}};
  return j;
}

}  // namespace

FabricsResult RunFabricsEval(const Models& models, const FabricsEvalOptions& o) {
  o.Validate();
  FabricsResult result;
  std::vector<Points> own;
  FoldGoals(o, &result.goals, &own);
  const std::vector<Attempt> attempts = RunAttempts(models, o, result.goals);
  result.report = FabricsReport(o, result.goals, own, attempts);
  for (const Attempt& a : attempts) result.outcomes.push_back(a.outcome);  // fabric-major
  return result;
}

void WriteFabricsReport(const FabricsResult& result, const std::string& prefix,
                        const std::string& command) {
  const nlohmann::json& r = result.report;
  AtomicWriteString(prefix + ".json", r.dump(2) + "\n");
  std::ostringstream md;
  md << "# Goals folded on one fabric, attempted on another (the paper's Fig. 9 protocol, in "
        "simulation)\n\n";
  md << "Command: `" << command << "`\n\n";
  md << "Each goal is the undisturbed outcome of its manipulation of the flat cloth on the **"
     << r["goal_fabric"].get<std::string>() << "** fabric; each fabric attempts it from a "
     << "perturbed flat start (one draw per goal, the same on every fabric) with the robot's "
     << "own simulator modelling " << r["robot_model"].get<std::string>() << ". Scores in the "
     << r["goal_frame"].get<std::string>() << " goal frame: IoU of the XY projections (the "
     << "paper's score) and the outcome error (cloth lengths). *Goal difference*: the fabric's "
     << "own undisturbed fold from the unperturbed start against the goal, how far apart the "
     << "fabrics fold with no robot in the loop.\n\n";
  md << "| fabric | goal difference | IoU with correction | IoU without | error with | error "
        "without |\n|---|---|---|---|---|---|\n";
  for (const auto& name : r["fabric_names"]) {
    const auto& f = r["fabrics"][name.get<std::string>()];
    md << "| " << name.get<std::string>() << " | " << Num(f["goal_difference"], 4) << " | "
       << Num(f["with_correction"]["iou"], 3) << " | " << Num(f["without_correction"]["iou"], 3)
       << " | " << Num(f["with_correction"]["error"], 4) << " | "
       << Num(f["without_correction"]["error"], 4) << " |\n";
  }
  md << "| **all** | | **" << Num(r["iou_mean"]["with_correction"], 3) << "** | "
     << Num(r["iou_mean"]["without_correction"], 3) << " | "
     << Num(r["error_mean"]["with_correction"], 4) << " | "
     << Num(r["error_mean"]["without_correction"], 4) << " |\n\n";
  md << "The paper's mean IoU on its real cloths: " << Num(r["paper_iou_mean"], 3) << ".\n\n";
  md << "Per goal (IoU with / without correction, corrections made, goal difference):\n\n| "
        "fabric |";
  for (const auto& g : r["goals"]) md << " " << g["name"].get<std::string>() << " |";
  md << "\n|---|";
  for (size_t g = 0; g < r["goals"].size(); ++g) md << "---|";
  md << "\n";
  const size_t ng = r["goals"].size();
  for (size_t i = 0; i < r["runs"].size(); ++i) {
    const auto& run = r["runs"][i];
    if (i % ng == 0) md << "| " << run["fabric"].get<std::string>() << " |";
    md << " " << Num(run["with_correction"]["iou"], 3) << " / "
       << Num(run["without_correction"]["iou"], 3) << ", " << run["corrections"].get<int>()
       << ", " << Num(run["goal_difference"], 4) << " |";
    if (i % ng == ng - 1) md << "\n";
  }
  // what the robot's simulator predicted with at the last check, counted per fabric
  std::map<std::string, std::map<std::string, int>> beliefs;
  for (const auto& run : r["runs"]) {
    const std::string b = run["belief"].get<std::string>();
    if (!b.empty()) beliefs[run["fabric"].get<std::string>()][b]++;
  }
  if (!beliefs.empty()) {
    md << "\nWhat the robot's simulator predicted with at the last check of each run with "
          "correction (runs):\n\n| fabric | belief |\n|---|---|\n";
    for (const auto& name : r["fabric_names"]) {
      md << "| " << name.get<std::string>() << " |";
      const char* sep = " ";
      for (const auto& [b, n] : beliefs[name.get<std::string>()]) {
        md << sep << b << " (" << n << ")";
        sep = "; ";
      }
      md << " |\n";
    }
  }
  md << "\nGoals: ";
  for (size_t g = 0; g < ng; ++g) {
    md << (g ? "; " : "") << r["goals"][g]["name"].get<std::string>() << " `"
       << r["goals"][g]["manipulation"].get<std::string>() << "`";
  }
  md << ".\n\n![goal (red) and outcome with correction (blue), purple where they overlap]("
     << std::filesystem::path(prefix).filename().string() << ".png)\n";
  AtomicWriteString(prefix + ".md", md.str());

  // a row per fabric, a column per goal; each cell names its goal and the IoU with correction
  std::vector<cv::Mat> rows;
  for (size_t i = 0; i < r["runs"].size(); i += ng) {
    std::vector<cv::Mat> cells;
    for (size_t g = 0; g < ng; ++g) {
      const auto& run = r["runs"][i + g];
      cells.push_back(render::Caption(
          Overlay(result.goals[g], result.outcomes[i + g], 200, 0.40),
          run["goal"].get<std::string>() + " " + Num(run["with_correction"]["iou"], 3)));
    }
    rows.push_back(
        render::Caption(render::Tile(cells), r["runs"][i]["fabric"].get<std::string>() +
                                                 ": goal (red), outcome with correction (blue), "
                                                 "both (purple), IoU"));
  }
  render::WritePng(prefix + ".png", render::Tile(rows, true));
}

}  // namespace refold::eval

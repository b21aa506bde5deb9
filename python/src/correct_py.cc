// The online cycle's check in Python: the simulator planner of refold's best pipeline (friction
// identification, the carried Jacobian) or the paper's learned planner, kept across the checks
// of one manipulation.

#include <pybind11/stl.h>

#include "convert.h"
#include "correct/controller.h"
#include "correct/scenario.h"
#include "correct/sim_planner.h"
#include "manip/manipulation.h"
#include "predict/predictor.h"

namespace refold::python {
namespace {

class Corrector {
 public:
  /// `pipeline` "best": the robot's simulator of `material`, friction identified unless
  /// `identify_friction` is False, one Gauss-Newton step; "paper": the learned predictor of
  /// `models`/predictor and Adam (paper §VI). `threshold` None: the pipeline's trigger.
  Corrector(const std::string& material, int settle_frames, const py::object& threshold,
            const py::object& identify_friction, const std::string& pipeline,
            const std::string& models)
      : settle_frames_(settle_frames) {
    if (settle_frames < 0 || settle_frames > manip::kMaxSettleFrames) {
      throw py::value_error("settle_frames must be in [0, " +
                            std::to_string(manip::kMaxSettleFrames) + "]");
    }
    const bool paper = pipeline == "paper";
    if (!paper && pipeline != "best") {
      throw py::value_error("pipeline: expected best or paper, got '" + pipeline + "'");
    }
    threshold_ = threshold.is_none()
                     ? (paper ? correct::ControllerOptions{}.threshold : correct::BestPipeline::kThreshold)
                     : threshold.cast<double>();
    if (!(threshold_ > 0) || !std::isfinite(threshold_)) {
      throw py::value_error("threshold must be a finite number > 0");
    }
    correct::OptimizerOptions o;
    o.loss_threshold = threshold_ / 2;  // as eval::FoldOptions::SetTrigger
    if (paper) {
      if (material != "default") throw py::value_error("material is the simulator planner's (pipeline='best')");
      if (!identify_friction.is_none() && identify_friction.cast<bool>()) {
        throw py::value_error("identify_friction is the simulator planner's (pipeline='best')");
      }
      const std::string dir = models + "/predictor";
      RequireExists(dir, "model folder");
      predictor_ = std::make_unique<predict::Predictor>(predict::Predictor::Load(dir));
      o.method = correct::Method::kAdam;
      o.Validate();
      planner_ = std::make_unique<correct::NetPlanner>(predictor_.get(), o);
    } else {
      const bool identify = identify_friction.is_none() ? correct::BestPipeline::kIdentifyFriction
                                                        : identify_friction.cast<bool>();
      o.gauss_newton.one_step = correct::BestPipeline::kOneStep;
      o.Validate();
      planner_ = std::make_unique<correct::SimPlanner>(
          correct::ScenarioModel(correct::Scenario::kNone, sim::Material::Named(material)), o,
          settle_frames,
          identify ? correct::SimPlanner::DefaultFrictionCandidates() : std::vector<double>{});
    }
  }

  void Begin(const py::handle& first_frame_mesh, const py::handle& goal) {
    goal_ = ToPoints(goal, "goal", true);
    planner_->Begin(ToPoints(first_frame_mesh, "first_frame_mesh", true), goal_);
    begun_ = true;
  }

  py::dict Check(const py::handle& mesh, std::array<int, 2> grasped, const py::object& executed,
                 const py::handle& remaining, bool force) {
    if (!begun_) throw py::value_error("Corrector.check before Corrector.begin(first_frame_mesh, goal)");
    correct::ShapeEstimate now;
    now.mesh = ToPoints(mesh, "mesh", true);
    for (int h = 0; h < 2; ++h) {
      if (grasped[h] < -1 || grasped[h] >= kVertices) {
        throw py::value_error("grasped must hold vertices in [0, 1023] or -1");
      }
    }
    now.grasped = grasped;
    const correct::HandMotions done =
        executed.is_none() ? correct::HandMotions{} : ToHandMotions(executed, "executed");
    correct::HandMotions rest = ToHandMotions(remaining, "remaining");
    const int free_frames = static_cast<int>(rest.size());
    if (free_frames < 1) throw py::value_error("remaining has no motion frames: nothing to correct");
    correct::CheckIdleHandsStill(rest, grasped, "remaining", "grasped");
    rest.resize(rest.size() + settle_frames_, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
    py::dict d;
    py::gil_scoped_release release;
    planner_->Observe(now, done);
    correct::CheckResult r = correct::RunCheck(*planner_, now, rest, free_frames, goal_, threshold_,
                                               correct::ControllerOptions{}.goal_frame, force);
    r.motions.resize(free_frames);
    py::gil_scoped_acquire acquire;
    const correct::CheckPrediction& p = r.prediction;
    d["predicted"] = FromPoints(p.outcome);
    d["predicted_mse"] = p.mse;
    d["triggered"] = p.triggered;
    d["corrected"] = r.corrected;
    d["motions"] = FromHandRows(r.motions);
    const auto* sim = dynamic_cast<const correct::SimPlanner*>(planner_.get());
    d["friction"] = sim ? py::cast(sim->friction()) : py::none();
    if (r.correction_ran) {
      const correct::CorrectionSummary& s = r.correction;
      d["correction"] = py::dict(py::arg("method") = s.method, py::arg("iterations") = s.iterations,
                                 py::arg("rollouts") = s.rollouts, py::arg("initial_mse") = s.initial_mse,
                                 py::arg("final_mse") = s.final_mse, py::arg("time_s") = s.time_s,
                                 py::arg("message") = s.message);
    }
    return d;
  }

  double threshold() const { return threshold_; }

 private:
  double threshold_ = 0;
  int settle_frames_;
  std::unique_ptr<predict::Predictor> predictor_;  // the paper pipeline's net
  std::unique_ptr<correct::Planner> planner_;
  Points goal_;
  bool begun_ = false;
};

}  // namespace

void AddCorrect(py::module_& m) {
  py::class_<Corrector>(
      m, "Corrector",
      "One manipulation's online corrections (paper §III-A, Fig. 1 (b)-(c)) with refold's best "
      "pipeline: the robot's simulator predicts the outcome of the remaining motions, and when "
      "its error to the goal passes the trigger, one Gauss-Newton step on the release points "
      "corrects them; it identifies the cloth-table friction from the motions executed so far "
      "(docs/correction.md). With pipeline='paper', the paper's: the learned predictor "
      "(models/predictor) predicts and Adam descends its gradient with respect to the motions "
      "(`refold correct --pipeline paper`). Call begin once, then check every few frames.")
      .def(py::init<const std::string&, int, const py::object&, const py::object&,
                    const std::string&, const std::string&>(),
           py::arg("material") = "default", py::arg("settle_frames") = 40,
           py::arg("threshold") = py::none(), py::arg("identify_friction") = py::none(),
           py::arg("pipeline") = "best", py::arg("models") = "models",
           "threshold None: the pipeline's trigger (best 0.001, paper 0.003); identify_friction "
           "None: on with the simulator planner.")
      .def_property_readonly("threshold", &Corrector::threshold,
                             "the trigger: predicted MSE to the goal, normalized units^2")
      .def("begin", &Corrector::Begin, py::arg("first_frame_mesh"), py::arg("goal"),
           "A new manipulation: the mesh at its first frame and the goal mesh, (1024, 3) each.")
      .def("check", &Corrector::Check, py::arg("mesh"), py::arg("grasped"),
           py::arg("executed") = py::none(), py::arg("remaining"), py::arg("force") = false,
           "One check: the shape now (1024, 3), the vertex each hand holds (-1: none), every "
           "motion executed since begin (F, 2, 3) and the motion frames still to run (R, 2, 3), "
           "meters. Returns predicted (the outcome of `remaining`), predicted_mse, triggered, "
           "corrected, motions (the remaining motions to run: corrected, or as given), friction "
           "(the one the simulator planner's predictions use now; None for the paper's) and, "
           "when it ran, the correction's summary.");
}

}  // namespace refold::python

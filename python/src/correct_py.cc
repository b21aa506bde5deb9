// The online cycle's check in Python: the simulator planner of refold's best pipeline, kept
// across the checks of one manipulation (friction identification, the carried Jacobian).

#include <pybind11/stl.h>

#include "convert.h"
#include "correct/controller.h"
#include "correct/scenario.h"
#include "correct/sim_planner.h"

namespace refold::python {
namespace {

class Corrector {
 public:
  Corrector(const std::string& material, int settle_frames, double threshold,
            bool identify_friction)
      : threshold_(threshold),
        settle_frames_(settle_frames),
        planner_(correct::ScenarioModel(correct::Scenario::kNone, Material::Named(material)),
                 Options(threshold), settle_frames,
                 identify_friction ? correct::SimPlanner::DefaultFrictionCandidates()
                                   : std::vector<double>{}) {}

  void Begin(const py::handle& first_frame_mesh, const py::handle& goal) {
    goal_ = ToPoints(goal, "goal", true);
    planner_.Begin(ToPoints(first_frame_mesh, "first_frame_mesh", true), goal_);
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
    planner_.Observe(now, done);
    correct::CheckResult r = correct::RunCheck(planner_, now, rest, free_frames, goal_, threshold_,
                                               correct::ControllerOptions{}.goal_frame, force);
    r.motions.resize(free_frames);
    py::gil_scoped_acquire acquire;
    const correct::CheckPrediction& p = r.prediction;
    d["predicted"] = FromPoints(p.outcome);
    d["predicted_mse"] = p.mse;
    d["triggered"] = p.triggered;
    d["corrected"] = r.corrected;
    d["motions"] = FromHandRows(r.motions);
    d["friction"] = planner_.friction();
    if (r.correction_ran) {
      const correct::CorrectionSummary& s = r.correction;
      d["correction"] = py::dict(py::arg("method") = s.method, py::arg("iterations") = s.iterations,
                                 py::arg("rollouts") = s.rollouts, py::arg("initial_mse") = s.initial_mse,
                                 py::arg("final_mse") = s.final_mse, py::arg("time_s") = s.time_s,
                                 py::arg("message") = s.message);
    }
    return d;
  }

 private:
  static correct::OptimizerOptions Options(double threshold) {
    if (!(threshold > 0)) throw py::value_error("threshold must be > 0");
    correct::OptimizerOptions o;
    o.loss_threshold = threshold / 2;  // as eval::FoldOptions::SetTrigger
    o.gauss_newton.one_step = correct::BestPipeline::kOneStep;
    o.Validate();
    return o;
  }
  double threshold_;
  int settle_frames_;
  correct::SimPlanner planner_;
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
      "(docs/correction.md). Call begin once, then check every few frames.")
      .def(py::init<const std::string&, int, double, bool>(), py::arg("material") = "default",
           py::arg("settle_frames") = 40, py::arg("threshold") = correct::BestPipeline::kThreshold,
           py::arg("identify_friction") = correct::BestPipeline::kIdentifyFriction)
      .def("begin", &Corrector::Begin, py::arg("first_frame_mesh"), py::arg("goal"),
           "A new manipulation: the mesh at its first frame and the goal mesh, (1024, 3) each.")
      .def("check", &Corrector::Check, py::arg("mesh"), py::arg("grasped"),
           py::arg("executed") = py::none(), py::arg("remaining"), py::arg("force") = false,
           "One check: the shape now (1024, 3), the vertex each hand holds (-1: none), every "
           "motion executed since begin (F, 2, 3) and the motion frames still to run (R, 2, 3), "
           "meters. Returns predicted (the outcome of `remaining`), predicted_mse, triggered, "
           "corrected, motions (the remaining motions to run: corrected, or as given), friction "
           "(the one predictions use now) and, when it ran, the correction's summary.");
}

}  // namespace refold::python

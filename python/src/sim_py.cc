// refold's manipulations, simulator and metrics in Python.

#include <pybind11/stl.h>

#include <cmath>
#include <limits>

#include "convert.h"
#include "core/metrics.h"
#include "core/rng.h"
#include "correct/scenario.h"
#include "data/generate.h"
#include "manip/manipulation.h"
#include "sim/run.h"
#include "sim/step.h"

namespace refold::python {
namespace {

py::dict TrajectoryDict(const manip::Trajectory& t) {
  py::dict d;
  d["hands"] = t.hands;
  d["grasp_vertex"] = py::make_tuple(t.grasp_vertex[0], t.grasp_vertex[1]);
  d["motion_frames"] = t.motion_frames;
  d["settle_frames"] = t.settle_frames;
  d["positions"] = FromHandRows(t.positions);
  d["motions"] = FromHandRows(t.motions);
  return d;
}

// The step-by-step simulator: one Model (material, options) and the State it advances.
class Simulator {
 public:
  Simulator(const std::string& material, const std::string& bending, int substeps, double friction,
            bool self_collision, const std::string& scenario, double strain_limit)
      : model_(
            Build(material, bending, substeps, friction, self_collision, scenario, strain_limit)),
        state_(sim::StateFromMesh(model_, FlatCloth())) {}

  void Reset(const py::object& mesh) {
    state_ =
        sim::StateFromMesh(model_, mesh.is_none() ? FlatCloth() : ToPoints(mesh, "mesh", true));
  }
  void GraspVertex(int hand, int vertex) {
    CheckHand(hand);
    if (vertex < 0 || vertex >= kVertices) {
      throw py::value_error("vertex must be in [0, 1023], not " + std::to_string(vertex));
    }
    sim::Grasp(model_, &state_, hand, vertex);
  }
  void ReleaseHand(int hand) {
    CheckHand(hand);
    sim::Release(&state_, hand);
  }
  void Step(const py::object& hand_motion, const py::object& table_motion) {
    std::array<Eigen::Vector3d, 2> motion = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    if (!hand_motion.is_none()) {
      auto a = DoubleArray(hand_motion, "hand_motion");
      if (a.size() != 3 && a.size() != 6) {
        throw py::value_error("hand_motion must have 3 values (hand 0) or shape (2, 3), meters");
      }
      const double* v = a.data();
      for (py::ssize_t h = 0; h < a.size() / 3; ++h) motion[h] = Eigen::Vector3d(v[3 * h], v[3 * h + 1], v[3 * h + 2]);
      if (!motion[0].allFinite() || !motion[1].allFinite()) {
        throw py::value_error("hand_motion has a non-finite value");
      }
    }
    Eigen::Vector2d table = Eigen::Vector2d::Zero();
    if (!table_motion.is_none()) {
      table = ToValues(table_motion, "table_motion", 2);
    }
    py::gil_scoped_release release;
    sim::StepFrame(model_, &state_, motion, table);
  }
  py::dict Run(const std::string& manipulation, const py::object& push, int push_from,
               int push_to) {
    const manip::Manipulation m = manip::Manipulation::Parse(manipulation);
    sim::RunOptions o;
    if (!push.is_none()) {
      o.push = ToValues(push, "push", 2);
      o.push_from = push_from;
      o.push_to = push_to;
    }
    Sequence seq;
    sim::RunResult r;
    {
      py::gil_scoped_release release;
      r = sim::RunManipulation(model_, m, o, &state_, &seq);
    }
    py::dict d = SequenceDict(std::move(seq), false);
    d["motion_frames"] = r.motion_frames;
    d["max_strain"] = r.max_strain;
    d["overstretched"] = r.overstretched;
    return d;
  }

  py::array_t<float> Positions() const { return FromPoints(state_.Positions()); }
  py::array_t<float> Velocities() const {
    Points v(kVertices, 3);
    for (int i = 0; i < kVertices; ++i) v.row(i) << state_.vx[i], state_.vy[i], state_.vz[i];
    return FromPoints(v);
  }
  int Frame() const { return state_.frame; }
  py::tuple Grasped() const { return py::make_tuple(state_.grasped[0], state_.grasped[1]); }
  py::array_t<double> Hands() const {
    py::array_t<double> out({2, 3});
    for (int h = 0; h < 2; ++h) {
      for (int k = 0; k < 3; ++k) out.mutable_at(h, k) = state_.hands[h][k];
    }
    return out;
  }
  double Strain() const { return sim::GripperStrain(model_, state_); }
  const sim::Model& model() const { return model_; }

 private:
  static sim::Model Build(const std::string& material, const std::string& bending, int substeps,
                          double friction, bool self_collision, const std::string& scenario,
                          double strain_limit) {
    sim::SimOptions o;
    o.strain_limit = strain_limit;
    o.bending = sim::ParseBendingModel(bending);
    o.substeps = substeps;
    o.table_friction = friction;
    o.self_collision = self_collision;
    // the slip scenario lowers the friction; push moves the table (table_motions), not the model
    return correct::ScenarioModel(correct::ParseScenario(scenario), sim::Material::Named(material),
                                  correct::ScenarioOptions{}, o);
  }
  static void CheckHand(int hand) {
    if (hand != 0 && hand != 1) throw py::value_error("hand must be 0 or 1, not " + std::to_string(hand));
  }
  sim::Model model_;
  sim::State state_;
};

}  // namespace

// The bindings, one chained statement per class with a docstring per member: as long as the
// API it binds.
void AddSim(py::module_& m) {
  m.def("flat_cloth", [](double side) { return FromPoints(FlatCloth(side)); },
        py::arg("side") = kClothSide,
        "The flat 32x32 cloth at rest on the table, (1024, 3) float32, meters (row-major grid: "
        "vertex 32 i + j).");

  py::class_<manip::Manipulation>(
      m, "Manipulation",
      "A fold: grasp points (u, v) of one or two hands and the displacement "
      "(dx, dy), normalized units (docs/conventions.md).")
      .def_static(
          "parse", &manip::Manipulation::Parse, py::arg("text"),
          "From 'U1 V1 U2 V2 DX DY' (U2 V2 may be 'nan nan'); ValueError naming the problem.")
      .def_static(
          "from_array",
          [](const std::array<double, 6>& v) { return manip::Manipulation::FromArray(v); },
          py::arg("values"), "From 6 numbers (a dataset row).")
      .def("to_array", &manip::Manipulation::ToArray)
      .def_property_readonly("dual", &manip::Manipulation::dual)
      .def_property_readonly("hands", &manip::Manipulation::hands)
      .def("mirrored", &manip::Manipulation::Mirrored,
           "The mirror-image fold (u -> -u, dx -> -dx): on the flat cloth its hands move along "
           "this fold's paths with x -> -x.")
      .def("rotated", &manip::Manipulation::Rotated, py::arg("quarter_turns"),
           "The fold turned by quarter_turns x 90 degrees about z (counter-clockwise): grasps and "
           "displacement turned together.")
      .def("__str__", &manip::Manipulation::ToString)
      .def("__repr__",
           [](const manip::Manipulation& x) { return "Manipulation('" + x.ToString() + "')"; });

  m.def(
      "plan_trajectory",
      [](const std::string& manipulation, const py::object& mesh, double speed, double arc_height) {
        manip::ArcOptions o;
        o.speed = speed;
        o.height_scale = arc_height;
        o.Validate();
        const Points start = mesh.is_none() ? FlatCloth() : ToPoints(mesh, "mesh", true);
        return TrajectoryDict(
            manip::PlanTrajectory(manip::Manipulation::Parse(manipulation), start, o));
      },
      py::arg("manipulation"), py::arg("mesh") = py::none(),
      py::arg("speed") = manip::ArcOptions{}.speed,
      py::arg("arc_height") = manip::ArcOptions{}.height_scale,
      "The manipulation's arcs on `mesh` (default: the flat cloth) as per-frame hand positions "
      "(F + 1, 2, 3) and motions (F + settle, 2, 3), meters, and the grasped vertices (`refold "
      "manip`).");

  py::class_<Simulator>(
      m, "Simulator", "The XPBD cloth simulator, one frame (0.04 s) at a time (docs/simulator.md).")
      .def(py::init<const std::string&, const std::string&, int, double, bool, const std::string&,
                    double>(),
           py::arg("material") = "default",
           py::arg("bending") = sim::BendingModelName(sim::SimOptions{}.bending),
           py::arg("substeps") = sim::SimOptions{}.substeps,
           py::arg("friction") = std::numeric_limits<double>::quiet_NaN(),
           py::arg("self_collision") = true, py::arg("scenario") = "none",
           py::arg("strain_limit") = sim::SimOptions{}.strain_limit,
           "material: default, tshirt, sweater, swimsuit; bending: springs or isometric; "
           "friction: cloth-table coefficient (NaN: the material's); scenario: none, slip (the "
           "friction lowered to 0.175) or push (the same model; table_motions gives the push); "
           "strain_limit: no stretch or shear edge longer than 1 + this times its rest length "
           "after each substep (0: off). Starts flat.")
      .def("reset", &Simulator::Reset, py::arg("mesh") = py::none(),
           "Starts again at rest at `mesh` (1024, 3) (default: flat), nothing held.")
      .def("grasp", &Simulator::GraspVertex, py::arg("hand"), py::arg("vertex"),
           "Hand 0 or 1 takes vertex 0..1023 (the gripper goes to where it is).")
      .def("release", &Simulator::ReleaseHand, py::arg("hand"))
      .def("step", &Simulator::Step, py::arg("hand_motion") = py::none(),
           py::arg("table_motion") = py::none(),
           "One frame: the held vertices move by hand_motion (2, 3) (or (3,) for hand 0), "
           "meters, the table by table_motion (2,). RuntimeError if the simulation diverges.")
      .def("run", &Simulator::Run, py::arg("manipulation"), py::arg("push") = py::none(),
           py::arg("push_from") = 0, py::arg("push_to") = 0,
           "A whole manipulation from the current state (planned on it, grasp, arcs, release, "
           "settle), as `refold sim` runs it: a dict of arrays positions (F, 1024, 3), grasped "
           "(F, 2), hands (F, 2, 3), motions (F, 2, 3), table (F, 2), frame 0 the start; and "
           "motion_frames, max_strain, overstretched. `push` (dx, dy) moves the table over "
           "frames [push_from, push_to).")
      .def_property_readonly("positions", &Simulator::Positions,
                             "(1024, 3) float32, meters (a copy)")
      .def_property_readonly("velocities", &Simulator::Velocities,
                             "(1024, 3) float32, m/s (a copy)")
      .def_property_readonly("frame", &Simulator::Frame, "frames stepped since the start")
      .def_property_readonly("grasped", &Simulator::Grasped, "vertex held by each hand, -1: none")
      .def_property_readonly("hands", &Simulator::Hands,
                             "(2, 3) gripper positions, NaN: not holding")
      .def_property_readonly("strain", &Simulator::Strain,
                             "stretch between the two held vertices against their rest distance");

  m.def(
      "table_motions",
      [](const std::string& scenario, const std::string& manipulation, int motion_frames) {
        const correct::Disturbance d =
            correct::MakeDisturbance(correct::ParseScenario(scenario),
                                     manip::Manipulation::Parse(manipulation), motion_frames);
        py::array_t<double> out({static_cast<py::ssize_t>(motion_frames), py::ssize_t{2}});
        for (int f = 0; f < motion_frames; ++f) {
          const Eigen::Vector2d t = d.TableMotion(f);
          out.mutable_at(f, 0) = t.x();
          out.mutable_at(f, 1) = t.y();
        }
        return out;
      },
      py::arg("scenario"), py::arg("manipulation"), py::arg("motion_frames"),
      "The table's XY motion (meters) over each of a manipulation's motion frames in a scenario "
      "(paper §VII-C): zero but for push, 3 cm along the displacement from frame 10 to halfway.");
  m.def(
      "random_manipulation",
      [](uint64_t seed, int hands, const py::object& mesh) {
        if (hands != 1 && hands != 2) throw py::value_error("hands must be 1 or 2");
        const Points start = mesh.is_none() ? FlatCloth() : ToPoints(mesh, "mesh", true);
        Rng rng(seed, 0);
        manip::Manipulation m;
        std::array<int, 2> vertices;
        if (!data::DrawManipulation(start, hands, data::GenerateOptions{}, &rng, &m, &vertices)) {
          throw py::value_error("the mesh's silhouette has fewer convex corners than hands");
        }
        return m;
      },
      py::arg("seed"), py::arg("hands") = 2, py::arg("mesh") = py::none(),
      "A manipulation drawn as `refold generate` draws them (grasps on the silhouette's convex "
      "corners, displacement direction uniform, length 0.2-2), from the seed.");

  m.def(
      "vertex_error",
      [](const py::handle& truth, const py::handle& estimate, bool min_over_labelings) {
        const Points t = ToPoints(truth, "truth", true), e = ToPoints(estimate, "estimate", true);
        return min_over_labelings ? MinSymmetryVertexError(t, e) : MeanVertexError(t, e);
      },
      py::arg("truth"), py::arg("estimate"), py::arg("min_over_labelings") = true,
      "Mean vertex distance in cloth lengths; by default the minimum over the grid's 8 "
      "labelings (the paper's Table I metric).");
  m.def(
      "outcome_error",
      [](const py::handle& outcome, const py::handle& goal, const std::string& frame) {
        const Points g = ToPoints(goal, "goal", true);
        return MeanVertexError(InGoalFrame(ToPoints(outcome, "outcome", true), g, ParseGoalFrame(frame)), g);
      },
      py::arg("outcome"), py::arg("goal"), py::arg("frame") = "cloth",
      "Table IV's error of a fold's outcome to its goal, cloth lengths: the mean vertex distance "
      "after moving the outcome so its XY bounding-box centre is the goal's (frame 'cloth', the "
      "default: where on the table the cloth lies does not count) or as it is ('world').");
  m.def(
      "iou",
      [](const py::handle& a, const py::handle& b, double pixel) {
        IouOptions o;
        o.pixel = pixel;
        return XyIou(ToPoints(a, "a", true), ToPoints(b, "b", true), o);
      },
      py::arg("a"), py::arg("b"), py::arg("pixel") = IouOptions{}.pixel,
      "Intersection over union of the two meshes' projections onto the table (fold IoU).");
}

}  // namespace refold::python

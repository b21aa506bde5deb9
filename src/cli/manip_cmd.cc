// `refold manip`: the per-frame hand motions of a manipulation, without a simulator.

#include <iostream>

#include "cli/command.h"
#include "core/ply.h"
#include "manip/manipulation.h"
#include "predict/motions_json.h"

namespace refold::cli {
namespace {

void AddManipCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "manip", "Print the per-frame hand motions of a manipulation on the flat (or given) cloth");
  auto text = std::make_shared<std::string>();
  auto from = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto speed = std::make_shared<double>(manip::ArcOptions{}.speed);
  auto arc_height = std::make_shared<double>(manip::ArcOptions{}.height_scale);
  cmd->add_option("--manipulation", *text, "\"U1 V1 U2 V2 DX DY\": geodesic grasps, displacement "
                                           "in normalized units (U2 V2 = nan nan: one hand)")
      ->required();
  cmd->add_option("--from", *from, "start mesh (PLY, 32x32 grid, world frame, meters)");
  cmd->add_option("--speed", *speed, "gripper speed along the longer arc, m/s");
  AddArcHeightOption(cmd, arc_height.get());
  cmd->add_flag("--json", *json, "print JSON instead of a table");
  cmd->callback([=] {
    manip::Manipulation m = manip::Manipulation::Parse(*text);
    Points mesh = from->empty() ? FlatCloth() : ReadGridMeshPly(*from);
    manip::ArcOptions options;
    options.speed = *speed;
    options.height_scale = *arc_height;
    manip::Trajectory t = manip::PlanTrajectory(m, mesh, options);
    if (*json) {
      nlohmann::json j;
      j["manipulation"] = m.ToArray();
      j["hands"] = t.hands;
      j["grasp_vertex"] = t.grasp_vertex;
      for (int h = 0; h < t.hands; ++h) {
        j["grasp"].push_back({t.arcs[h].grasp.x(), t.arcs[h].grasp.y(), t.arcs[h].grasp.z()});
        j["release"].push_back(
            {t.arcs[h].release.x(), t.arcs[h].release.y(), t.arcs[h].release.z()});
      }
      j.update(predict::MotionsJson(t.motions, t.settle_frames));  // motion/settle frames, rows
      std::cout << j.dump(1) << "\n";
      return;
    }
    std::printf("# manipulation %s: %d hand(s), %d motion frames + %d settle frames\n",
                m.ToString().c_str(), t.hands, t.motion_frames, t.settle_frames);
    for (int h = 0; h < t.hands; ++h) {
      const manip::Arc& a = t.arcs[h];
      std::printf("# hand %d: vertex %d, grasp (%.4f %.4f %.4f) -> release (%.4f %.4f %.4f) m, "
                  "arc %.4f m\n",
                  h, t.grasp_vertex[h], a.grasp.x(), a.grasp.y(), a.grasp.z(), a.release.x(),
                  a.release.y(), a.release.z(), a.Length());
    }
    std::printf("# frame  dx0 dy0 dz0  dx1 dy1 dz1 (meters)\n");
    for (size_t f = 0; f < t.motions.size(); ++f) {
      const auto& mo = t.motions[f];
      std::printf("%zu %.6f %.6f %.6f %.6f %.6f %.6f\n", f, mo[0].x(), mo[0].y(), mo[0].z(),
                  mo[1].x(), mo[1].y(), mo[1].z());
    }
  });
}

CommandRegistrar reg(10, AddManipCommand);

}  // namespace
}  // namespace refold::cli

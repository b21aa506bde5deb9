// `refold render`: a mesh as the paper's Fig. 6 panels (top-down and lateral), PNG.

#include "cli/command.h"
#include "core/error.h"
#include "core/ply.h"
#include "render/render.h"

namespace refold::cli {
namespace {

void AddRenderCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "Draw a mesh (or point cloud) as top-down and lateral panels (PNG)");
  auto mesh = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto grasp = std::make_shared<std::string>();
  auto title = std::make_shared<std::string>();
  auto size = std::make_shared<int>(render::RenderOptions{}.panel_size);
  auto extent = std::make_shared<double>(render::RenderOptions{}.extent);
  cmd->add_option("--mesh", *mesh, "PLY file: a 32x32 grid mesh, or any point cloud (world frame, m)")->required();
  cmd->add_option("--out", *out, "PNG to write")->required();
  cmd->add_option("--grasp", *grasp, "geodesic grasp points \"U1 V1 [U2 V2]\" to mark on the mesh");
  cmd->add_option("--title", *title, "caption drawn above the panels");
  cmd->add_option("--size", *size, "pixels per panel side, in [16, 4096]")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  cmd->add_option("--extent", *extent, "meters shown across a panel, in (0, 100]")
      ->check(CLI::Range(1e-6, 100.0))
      ->capture_default_str();
  cmd->callback([=] {
    PlyData d = ReadPly(*mesh);
    render::RenderOptions o;
    o.panel_size = *size;
    o.extent = *extent;
    o.title = *title;
    bool grid = d.vertices.rows() == kVertices;
    if (!grasp->empty()) {
      if (!grid) throw InputError("--grasp needs a 32x32 grid mesh, " + *mesh + " is a point cloud");
      std::vector<double> g = ParseNumbers(*grasp, -1, "--grasp");
      if (g.size() != 2 && g.size() != 4) throw InputError("--grasp: expected 2 or 4 numbers");
      for (size_t k = 0; k + 1 < g.size(); k += 2) {
        o.markers.push_back(d.vertices.row(NearestVertex(g[k], g[k + 1])).cast<double>());
      }
    }
    cv::Mat img =
        grid ? render::RenderMeshPanels(d.vertices, o) : render::RenderPointPanels(d.vertices, o);
    render::WritePng(*out, img);
  });
}

CommandRegistrar reg(11, AddRenderCommand);

}  // namespace
}  // namespace refold::cli

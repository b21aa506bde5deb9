// `refold plot curve`: learning curves (or any two CSV columns) on log-log axes, PNG.

#include <filesystem>

#include "cli/command.h"
#include "core/error.h"
#include "render/plot.h"
#include "render/render.h"

namespace refold::cli {
namespace {

void AddPlotCommand(CLI::App& app) {
  CLI::App* plot = Group(app, "plot", "Draw plots of logs (PNG)");
  auto* cmd = plot->add_subcommand(
      "curve", "Two columns of CSV logs on log-log axes, one line per log (learning curves)");
  struct Args {
    std::vector<std::string> logs, labels;
    std::string x = "samples", y = "val_mu_error", out, title;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--log", a->logs, "CSV files with a header row (one line each)")->required();
  cmd->add_option("--label", a->labels, "legend entry per --log (default: the file's folder)");
  cmd->add_option("--x", a->x, "column on the x axis")->capture_default_str();
  cmd->add_option("--y", a->y, "column on the y axis")->capture_default_str();
  cmd->add_option("--title", a->title, "caption above the plot");
  cmd->add_option("--out", a->out, "PNG to write")->required();
  cmd->callback([a] {
    if (!a->labels.empty() && a->labels.size() != a->logs.size())
      throw InputError("--label: give one per --log (" + std::to_string(a->logs.size()) + ")");
    const cv::Scalar colors[] = {{200, 80, 0}, {0, 120, 230}, {40, 160, 40}, {160, 0, 160}};
    std::vector<render::PlotSeries> series;
    for (size_t k = 0; k < a->logs.size(); ++k) {
      render::PlotSeries s;
      s.label = a->labels.empty() ? std::filesystem::path(a->logs[k]).parent_path().filename().string()
                                  : a->labels[k];
      s.color = colors[k % 4];
      s.points = render::ReadCsvColumns(a->logs[k], a->x, a->y);
      series.push_back(std::move(s));
    }
    bool any = false;
    for (const auto& s : series)
      for (auto [x, y] : s.points) any |= x > 0 && y > 0;
    if (!any) throw InputError("no positive (" + a->x + ", " + a->y + ") point to plot on log axes");
    render::WritePng(a->out, render::PlotLogLog(series, a->x, a->y, a->title));
  });
}

CommandRegistrar reg(12, AddPlotCommand);

}  // namespace
}  // namespace refold::cli

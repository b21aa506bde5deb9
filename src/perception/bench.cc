#include "perception/bench.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/clock.h"
#include "core/grid.h"
#include "perception/camera.h"
#include "perception/rgbd_render.h"
#include "perception/segment.h"
#include "perception/training_input.h"
#include "perception/voxel_input.h"

namespace refold::perception {
namespace {

double Ms(double a, double b) { return 1000 * (b - a); }  // WallClock() readings, s

// process CPU time, ms (all threads): on a shared, loaded machine wall time overstates cost
double CpuMs() { return 1000.0 * static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

struct Case {
  const char* name;
  Points mesh;
  std::vector<Eigen::Vector3d> grippers;
};

// A flat cloth and the lifted corner, held by its gripper.
std::vector<Case> Cases() {
  const Points lifted = LiftedCornerCloth();
  return {{"flat", FlatCloth(), {}},
          {"lifted-corner", lifted, {lifted.row(VertexIndex(0, 31)).cast<double>().transpose()}}};
}

// One case's rendered frame through the perception path, `reps` times.
nlohmann::json TimeFrame(const Case& c, const Camera& cam, const SegmentOptions& so, int reps) {
  RgbdFrame f = RenderRgbd(c.mesh, c.grippers, cam);
  cv::Mat cold = SegmentCloth(f.color, f.depth, cam, so, cv::Mat(), c.grippers);
  double t_cold = 0, t_track = 0, t_bp = 0, t_vox = 0, cpu_cold = 0, cpu_frame = 0;
  cv::Mat mask;
  Points pts;
  VoxelInput vi;
  for (int k = 0; k < reps; ++k) {
    const double c0 = CpuMs();
    const double t0 = WallClock().Now();
    cv::Mat m0 = SegmentCloth(f.color, f.depth, cam, so, cv::Mat(), c.grippers);
    const double t1 = WallClock().Now();
    const double c1 = CpuMs();
    mask = SegmentCloth(f.color, f.depth, cam, so, cold, c.grippers);
    const double t2 = WallClock().Now();
    pts = BackProjectMask(f.depth, mask, cam, BackProjectOptions{}, c.grippers);
    const double t3 = WallClock().Now();
    vi = MakeVoxelInput(pts);
    const double t4 = WallClock().Now();
    cpu_cold += c1 - c0;
    cpu_frame += CpuMs() - c1;
    t_cold += Ms(t0, t1);
    t_track += Ms(t1, t2);
    t_bp += Ms(t2, t3);
    t_vox += Ms(t3, t4);
  }
  const double n = reps;
  return {{"segment_cold_ms", t_cold / n},     {"segment_tracked_ms", t_track / n},
          {"backproject_ms", t_bp / n},        {"voxelize_ms", t_vox / n},
          {"frame_ms", (t_track + t_bp + t_vox) / n},
          {"segment_cold_cpu_ms", cpu_cold / n},
          {"frame_cpu_ms", cpu_frame / n},
          {"mask_iou_cold", MaskIoU(cold, f.cloth_mask)},
          {"mask_iou_tracked", MaskIoU(mask, f.cloth_mask)},
          {"points", pts.rows()},             {"voxels", vi.grid.Occupied()}};
}

// The VtM's training-input synthesis, alternating the two cases.
nlohmann::json TimeTrainingInput(const std::vector<Case>& cases, int samples) {
  TrainingInputOptions to;
  const double c0 = CpuMs();
  const double t0 = WallClock().Now();
  size_t occ = 0;
  for (int k = 0; k < samples; ++k) {
    const Case& c = cases[k % 2];
    occ += SynthesizeTrainingInput(c.mesh, c.grippers, k, to).voxels.Occupied();
  }
  const double t1 = WallClock().Now();
  const double cpu = CpuMs() - c0;
  return {{"samples", samples},
          {"cpu_ms_per_sample", cpu / samples},
          {"ms_per_sample", Ms(t0, t1) / samples},
          {"samples_per_minute", samples / (Ms(t0, t1) / 60000.0)},
          {"mean_occupied", static_cast<double>(occ) / samples}};
}

}  // namespace

Points LiftedCornerCloth() {
  Points m = FlatCloth();
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 1, 0).normalized(), hinge(-0.048, 0.048, 0);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(55 * M_PI / 180, axis).toRotationMatrix();
  for (int v = 0; v < kVertices; ++v) {
    const Eigen::Vector2d g = Geodesic(v);
    if (-g.x() + g.y() <= 0.8) continue;
    m.row(v) = (hinge + r * (m.row(v).cast<double>().transpose() - hinge)).cast<float>().transpose();
  }
  return m;
}

nlohmann::json BenchPerception(int reps, double grabcut_scale) {
  if (reps < 1) throw std::invalid_argument("--reps must be >= 1");
  const Camera cam = DefaultCamera();
  const std::vector<Case> cases = Cases();
  nlohmann::json j;
  j["camera"] = {{"width", cam.width}, {"height", cam.height}};
  j["grabcut_scale"] = grabcut_scale;
  j["reps"] = reps;
  SegmentOptions so;
  so.grabcut_scale = grabcut_scale;
  for (const Case& c : cases) j["frames"][c.name] = TimeFrame(c, cam, so, reps);
  j["training_input"] = TimeTrainingInput(cases, std::max(200, 50 * reps));
  return j;
}

}  // namespace refold::perception

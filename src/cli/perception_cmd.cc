// Perception commands: `refold render-rgbd`, `refold perceive`, `refold voxelize`,
// `refold calibrate`, `refold bench perception` (docs/perception.md).

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "cli/command.h"
#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/npy.h"
#include "core/output_set.h"
#include "core/ply.h"
#include "perception/bench.h"
#include "perception/calibrate.h"
#include "perception/camera.h"
#include "perception/image_io.h"
#include "perception/rgbd_render.h"
#include "perception/segment.h"
#include "perception/training_input.h"
#include "perception/voxel_input.h"

namespace refold::cli {
namespace {

std::vector<Eigen::Vector3d> ParseGrippers(const std::string& text) {
  std::vector<Eigen::Vector3d> g;
  if (text.empty()) return g;
  std::vector<double> v = ParseNumbers(text, -1, "--grippers");
  if (v.size() != 3 && v.size() != 6) {
    throw InputError("--grippers: expected \"X Y Z\" or \"X Y Z X Y Z\" (meters), got " +
                     std::to_string(v.size()) + " numbers");
  }
  for (size_t k = 0; k < v.size(); k += 3) g.emplace_back(v[k], v[k + 1], v[k + 2]);
  return g;
}

// top-down (x right, y up) and lateral (x right, z up) occupancy projections, 8 px per voxel
cv::Mat VoxelPicture(const VoxelGrid& g) {
  const int s = 8;
  cv::Mat top(kVoxels * s, kVoxels * s, CV_8UC3, cv::Scalar(30, 30, 30));
  cv::Mat side = top.clone();
  for (int x = 0; x < kVoxels; ++x) {
    for (int y = 0; y < kVoxels; ++y) {
      int zmax = -1;
      for (int z = 0; z < kVoxels; ++z) {
        if (g.at(x, y, z)) zmax = z;
      }
      if (zmax >= 0) {
        double t = zmax / (kVoxels - 1.0);
        cv::Scalar c(255 * (1 - t), 120 + 80 * t, 255 * t);
        cv::rectangle(top, cv::Rect(x * s, (kVoxels - 1 - y) * s, s - 1, s - 1), c, cv::FILLED);
      }
    }
    for (int z = 0; z < kVoxels; ++z) {
      int n = 0;
      for (int y = 0; y < kVoxels; ++y) n += g.at(x, y, z);
      if (n > 0) {
        int v = std::min(255, 80 + 10 * n);
        cv::rectangle(side, cv::Rect(x * s, (kVoxels - 1 - z) * s, s - 1, s - 1),
                      cv::Scalar(v, v, v), cv::FILLED);
      }
    }
  }
  cv::Mat both;
  cv::hconcat(std::vector<cv::Mat>{top, cv::Mat(top.rows, 4, CV_8UC3, cv::Scalar(255, 255, 255)),
                                   side},
              both);
  return both;
}

void AddRenderRgbd(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "render-rgbd", "Render a synthetic RGBD frame (color.png, depth.png, mask.png, camera.json)");
  auto mesh = std::make_shared<std::string>();
  auto grippers = std::make_shared<std::string>();
  auto camera = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto seed = std::make_shared<uint64_t>(0);
  auto no_noise = std::make_shared<bool>(false);
  auto checker = std::make_shared<bool>(false);
  cmd->add_option("--mesh", *mesh, "cloth mesh (PLY, 32x32 grid, world frame, meters)")->required();
  cmd->add_option("--grippers", *grippers, "gripper positions \"X Y Z [X Y Z]\" (world, meters)");
  cmd->add_option("--camera", *camera, "camera JSON (default: the Azure-Kinect-like camera "
                                       "opposite the robot)");
  cmd->add_option("--seed", *seed, "noise seed");
  cmd->add_flag("--no-noise", *no_noise, "exact depth and clean colour");
  cmd->add_flag("--checker", *checker, "checkerboard table instead of wood");
  cmd->add_option("--out", *out, "output directory")->required();
  cmd->callback([=] {
    Points m = ReadGridMeshPly(*mesh);
    perception::Camera cam =
        camera->empty() ? perception::DefaultCamera() : perception::ReadCameraJson(*camera);
    perception::RgbdOptions o;
    o.seed = *seed;
    o.noise = !*no_noise;
    if (*checker) o.table_texture = perception::TableTexture::kChecker;
    perception::RgbdFrame f = perception::RenderRgbd(m, ParseGrippers(*grippers), cam, o);
    OutputSet files;  // all four or none
    perception::WriteImagePng(files.Stage(*out + "/color.png"), f.color);
    perception::WriteImagePng(files.Stage(*out + "/depth.png"), f.depth);
    perception::WriteImagePng(files.Stage(*out + "/mask.png"), f.cloth_mask);
    perception::WriteCameraJson(files.Stage(*out + "/camera.json"), cam);
    files.Commit();
    std::printf("wrote %s/{color,depth,mask}.png and camera.json: %dx%d, %d visible cloth pixels\n",
                out->c_str(), cam.width, cam.height, cv::countNonZero(f.cloth_mask));
  });
}

void AddPerceive(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "perceive", "Segment the cloth in a registered RGBD frame and write its world point cloud");
  auto color = std::make_shared<std::string>();
  auto depth = std::make_shared<std::string>();
  auto camera = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto mask_out = std::make_shared<std::string>();
  auto init_mask = std::make_shared<std::string>();
  auto voxels = std::make_shared<std::string>();
  auto grippers = std::make_shared<std::string>();
  auto scale = std::make_shared<double>(perception::SegmentOptions{}.grabcut_scale);
  cmd->add_option("--color", *color, "colour image (PNG, 8-bit, registered to depth)")->required();
  cmd->add_option("--depth", *depth, "depth image (PNG, 16-bit, camera depth units)")->required();
  cmd->add_option("--camera", *camera, "calibrated camera JSON")->required();
  cmd->add_option("--out", *out, "point cloud (PLY, world frame, meters)")->required();
  cmd->add_option("--mask", *mask_out, "write the cloth mask (PNG)");
  cmd->add_option("--init-mask", *init_mask, "previous frame's mask (PNG) to initialize GrabCut");
  cmd->add_option("--voxels", *voxels, "write the VtM voxel input (NPY, uint8 [32][32][32])");
  cmd->add_option("--grippers", *grippers, "gripper positions \"X Y Z [X Y Z]\" to exclude");
  cmd->add_option("--grabcut-scale", *scale, "GrabCut image scale (1 = full resolution)");
  cmd->callback([=] {
    perception::Camera cam = perception::ReadCameraJson(*camera);
    cv::Mat c = perception::ReadColorPng(*color), d = perception::ReadDepthPng(*depth);
    perception::CheckRgbd(c, d, cam, *color, *depth);
    cv::Mat prev;
    if (!init_mask->empty()) {
      prev = perception::ReadMaskPng(*init_mask);
      if (prev.size() != c.size()) {
        throw InputError(*init_mask + ": mask size differs from the colour image's");
      }
      if (cv::countNonZero(prev) == 0) throw InputError(*init_mask + ": mask is empty");
    }
    perception::SegmentOptions so;
    so.grabcut_scale = *scale;
    std::vector<Eigen::Vector3d> g = ParseGrippers(*grippers);
    perception::SegmentInfo info;
    cv::Mat mask = perception::SegmentCloth(c, d, cam, so, prev, g, &info);
    OutputSet files;  // all or none
    if (!mask_out->empty()) perception::WriteImagePng(files.Stage(*mask_out), mask);
    if (cv::countNonZero(mask) == 0) {
      throw InputError(*color + ": no cloth found (the segmentation mask is empty)");
    }
    Points pts = perception::BackProjectMask(d, mask, cam, perception::BackProjectOptions{}, g);
    if (pts.rows() == 0) {
      throw InputError(*depth + ": no valid depth inside the cloth mask (empty point cloud)");
    }
    WritePly(files.Stage(*out), PlyData{pts, {}});
    perception::VoxelInput v;
    if (!voxels->empty()) {
      v = perception::MakeVoxelInput(pts);
      WriteVoxelsNpy(files.Stage(*voxels), v.grid);
    }
    files.Commit();
    std::printf("mask %d px (roi %dx%d at %d,%d, %d contour(s)), %d points -> %s\n",
                cv::countNonZero(mask), info.roi.width, info.roi.height, info.roi.x, info.roi.y,
                info.components, static_cast<int>(pts.rows()), out->c_str());
    if (!voxels->empty()) {
      std::printf("voxels: %d occupied, %d points dropped, centre (%.4f, %.4f) m -> %s\n",
                  v.grid.Occupied(), v.grid.dropped, v.frame.centre.x(), v.frame.centre.y(),
                  voxels->c_str());
    }
  });
}

void AddVoxelize(CLI::App& app) {
  auto* cmd = app.add_subcommand("voxelize", "Voxelize a world point cloud into the VtM input");
  auto points = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto png = std::make_shared<std::string>();
  cmd->add_option("--points", *points, "point cloud (PLY, world frame, meters)")->required();
  cmd->add_option("--out", *out, "voxel grid (NPY, uint8 [32][32][32], [x][y][z])")->required();
  cmd->add_option("--png", *png, "write top-down and lateral projections (PNG)");
  cmd->callback([=] {
    Points p = ReadPointCloudPly(*points);
    if (p.rows() == 0) throw InputError(*points + ": point cloud has no points");
    perception::VoxelInput v = perception::MakeVoxelInput(p);
    OutputSet files;  // both or none
    WriteVoxelsNpy(files.Stage(*out), v.grid);
    if (!png->empty()) perception::WriteImagePng(files.Stage(*png), VoxelPicture(v.grid));
    files.Commit();
    std::printf("%d points: %d voxels occupied, %d points dropped; centre (%.4f, %.4f) m -> %s\n",
                static_cast<int>(p.rows()), v.grid.Occupied(), v.grid.dropped, v.frame.centre.x(),
                v.frame.centre.y(), out->c_str());
  });
}

void AddCalibrate(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "calibrate", "Fit the table plane in a depth image and write extrinsics with the table at z=0");
  auto depth = std::make_shared<std::string>();
  auto camera = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto radius = std::make_shared<double>(perception::CalibrationOptions{}.prior_radius);
  cmd->add_option("--depth", *depth, "depth image (PNG, 16-bit)")->required();
  cmd->add_option("--camera", *camera, "camera JSON: intrinsics and prior extrinsics")->required();
  cmd->add_option("--out", *out, "calibrated camera JSON")->required();
  cmd->add_option("--radius", *radius, "use points within this XY radius of the prior world "
                                       "origin (m; <= 0: the whole image)");
  cmd->callback([=] {
    perception::Camera prior = perception::ReadCameraJson(*camera);
    cv::Mat d = perception::ReadDepthPng(*depth);
    if (d.cols != prior.width || d.rows != prior.height) {
      throw InputError(*depth + ": size " + std::to_string(d.cols) + "x" + std::to_string(d.rows) +
                       " differs from " + *camera + "'s width x height " +
                       std::to_string(prior.width) + "x" + std::to_string(prior.height));
    }
    perception::CalibrationOptions o;
    o.prior_radius = *radius;
    perception::PlaneFit fit;
    try {
      fit = perception::FitTablePlane(d, prior, o);
    } catch (const InputError& e) {
      throw InputError(*depth + ": " + e.what());
    }
    perception::Camera cam = perception::CalibrateExtrinsics(prior, fit);
    const Eigen::Vector3d zp = prior.camera_to_world.linear().transpose() * Eigen::Vector3d::UnitZ();
    const double change = std::acos(std::clamp(zp.dot(fit.normal), -1.0, 1.0)) * 180.0 / M_PI;
    nlohmann::json extra;
    extra["calibration"] = {{"plane_normal_camera", {fit.normal.x(), fit.normal.y(), fit.normal.z()}},
                            {"camera_height_m", fit.d},
                            {"inliers", fit.inliers},
                            {"samples", fit.samples},
                            {"rms_mm", fit.rms * 1000.0},
                            {"tilt_change_deg", change},
                            {"source_depth", *depth}};
    perception::WriteCameraJson(*out, cam, extra.dump());
    std::printf("table plane: %d/%d inliers, rms %.2f mm, camera %.4f m above the table, tilt "
                "changed by %.3f deg -> %s\n",
                fit.inliers, fit.samples, fit.rms * 1000.0, fit.d, change, out->c_str());
  });
}

void AddBench(CLI::App& app) {
  auto* bench = Group(app, "bench", "Benchmarks");
  auto* cmd = bench->add_subcommand(
      "perception", "Time the perception path per 640x576 frame (segmentation, back-projection, "
                    "voxelization) and training-input synthesis");
  auto json = std::make_shared<bool>(false);
  auto reps = std::make_shared<int>(20);
  auto scale = std::make_shared<double>(perception::SegmentOptions{}.grabcut_scale);
  cmd->add_flag("--json", *json, "print JSON");
  cmd->add_option("--reps", *reps, "repetitions per measurement");
  cmd->add_option("--grabcut-scale", *scale, "GrabCut image scale");
  cmd->callback([=] {
    if (*reps < 1) throw std::invalid_argument("--reps must be >= 1");
    const nlohmann::json j = perception::BenchPerception(*reps, *scale);
    if (*json) {
      std::cout << j.dump(2) << "\n";
      return;
    }
    std::printf("perception path per %dx%d frame (mean of %d, GrabCut scale %.2f):\n",
                j["camera"]["width"].get<int>(), j["camera"]["height"].get<int>(), *reps, *scale);
    for (auto& [name, e] : j["frames"].items()) {
      std::printf("  %-14s segment cold %.2f ms (IoU %.4f), tracked %.2f ms (IoU %.4f), "
                  "back-project %.2f ms, voxelize %.2f ms -> tracked frame %.2f ms (CPU %.2f ms); "
                  "%d points, %d voxels\n",
                  name.c_str(), e["segment_cold_ms"].get<double>(), e["mask_iou_cold"].get<double>(),
                  e["segment_tracked_ms"].get<double>(), e["mask_iou_tracked"].get<double>(),
                  e["backproject_ms"].get<double>(), e["voxelize_ms"].get<double>(),
                  e["frame_ms"].get<double>(), e["frame_cpu_ms"].get<double>(), e["points"].get<int>(),
                  e["voxels"].get<int>());
    }
    const auto& t = j["training_input"];
    std::printf("  training input: %.3f ms/sample (CPU %.3f ms), %.0f samples/minute (one thread)\n",
                t["ms_per_sample"].get<double>(), t["cpu_ms_per_sample"].get<double>(),
                t["samples_per_minute"].get<double>());
    std::printf("  (wall times; CPU = process CPU time, the better measure on a loaded machine)\n");
  });
}

CommandRegistrar reg_render(60, AddRenderRgbd);
CommandRegistrar reg_perceive(61, AddPerceive);
CommandRegistrar reg_voxelize(62, AddVoxelize);
CommandRegistrar reg_calibrate(63, AddCalibrate);
CommandRegistrar reg_bench(90, AddBench);

}  // namespace
}  // namespace refold::cli

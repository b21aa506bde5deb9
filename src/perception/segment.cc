#include "perception/segment.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "core/error.h"

namespace refold::perception {
namespace {

constexpr uint64_t kGrabCutSeed = 0x5eed6c0d;  // any fixed value: masks are reproducible

std::string Describe(const cv::Mat& m) {
  std::ostringstream s;
  const int depth = m.depth();
  const char* d = depth == CV_8U ? "8-bit" : depth == CV_16U ? "16-bit" : depth == CV_16S ? "16-bit signed"
                  : depth == CV_32F ? "32-bit float" : "other-depth";
  s << m.cols << "x" << m.rows << " " << d << " " << m.channels() << "-channel";
  return s.str();
}

// world z of pixel (x, y) with camera depth d: cz + d * (a x + b y + c)
struct HeightCoeffs {
  double a, b, c, cz, unit;
  explicit HeightCoeffs(const Camera& cam) {
    const Eigen::Matrix3d r = cam.camera_to_world.linear();
    a = r(2, 0) / cam.fx;
    b = r(2, 1) / cam.fy;
    c = r(2, 2) - r(2, 0) * cam.cx / cam.fx - r(2, 1) * cam.cy / cam.fy;
    cz = cam.camera_to_world.translation().z();
    unit = cam.depth_unit;
  }
  double operator()(int x, int y, uint16_t d) const { return cz + d * unit * (a * x + b * y + c); }
};

bool InsideAnyHand(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& hands,
                   const ArmGeometry& arm, double margin) {
  for (const auto& g : hands) {
    if (InsideHand(p, g, arm, margin)) return true;
  }
  return false;
}

cv::Rect ClipRect(const cv::Rect& r, int w, int h) { return r & cv::Rect(0, 0, w, h); }

// A colour Gaussian (BGR) with a regularized covariance.
struct ColorGaussian {
  cv::Matx33d icov;
  cv::Vec3d mean;
  double log_det = 0;
  bool ok = false;
  void Fit(const std::vector<cv::Vec3d>& v) {
    if (v.size() < 10) return;
    cv::Vec3d m(0, 0, 0);
    for (const auto& x : v) m += x;
    m *= 1.0 / v.size();
    cv::Matx33d c = cv::Matx33d::zeros();
    for (const auto& x : v) {
      cv::Vec3d d = x - m;
      c += d * d.t();
    }
    c *= 1.0 / v.size();
    c += cv::Matx33d::eye() * 4.0;  // colour noise floor
    mean = m;
    icov = c.inv();
    log_det = std::log(cv::determinant(c));
    ok = true;
  }
  double NegLogLik(const cv::Vec3b& p) const {
    cv::Vec3d d(p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]);
    return 0.5 * (d.dot(icov * d) + log_det);
  }
};

// Relabels the pixels within `band` of the mask boundary by colour; returns how many changed.
// Each band pixel is compared with the local mean colours of the sure cloth (the mask eroded by
// the band) and the sure background (outside the mask dilated by the band) in a window around
// it: cloth when its colour lies past the midpoint between them (the 50% mixing point of a
// blurred edge). Where a window lacks one side, global colour Gaussians decide.
int RefineBoundaryIn(const cv::Mat& color, cv::Mat mask, const cv::Mat& excluded, int band) {
  const int k = 2 * band + 1;
  const cv::Mat se = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k));
  cv::Mat sure_fg, maybe;
  cv::erode(mask, sure_fg, se);
  cv::dilate(mask, maybe, se);
  cv::Mat sure_bg = ~maybe;
  sure_bg.setTo(0, excluded);
  sure_fg.setTo(0, excluded);
  cv::Mat col, ffg, fbg;
  color.convertTo(col, CV_32FC3);
  sure_fg.convertTo(ffg, CV_32F, 1.0 / 255);
  sure_bg.convertTo(fbg, CV_32F, 1.0 / 255);
  cv::Mat cf = cv::Mat::zeros(col.size(), CV_32FC3), cb = cv::Mat::zeros(col.size(), CV_32FC3);
  col.copyTo(cf, sure_fg);
  col.copyTo(cb, sure_bg);
  const cv::Size win(2 * (band + 4) + 1, 2 * (band + 4) + 1);
  cv::Mat sum_f, sum_b, n_f, n_b;
  cv::boxFilter(cf, sum_f, -1, win, cv::Point(-1, -1), false);
  cv::boxFilter(cb, sum_b, -1, win, cv::Point(-1, -1), false);
  cv::boxFilter(ffg, n_f, -1, win, cv::Point(-1, -1), false);
  cv::boxFilter(fbg, n_b, -1, win, cv::Point(-1, -1), false);
  std::vector<cv::Vec3d> fg, bg;
  for (int y = 0; y < mask.rows; ++y) {
    const uint8_t *f = sure_fg.ptr<uint8_t>(y), *b = sure_bg.ptr<uint8_t>(y);
    const cv::Vec3b* c = color.ptr<cv::Vec3b>(y);
    for (int x = 0; x < mask.cols; x += 2) {
      if (f[x]) fg.emplace_back(c[x][0], c[x][1], c[x][2]);
      if (b[x]) bg.emplace_back(c[x][0], c[x][1], c[x][2]);
    }
  }
  ColorGaussian gf, gb;
  gf.Fit(fg);
  gb.Fit(bg);
  int changed = 0;
  for (int y = 0; y < mask.rows; ++y) {
    const uint8_t *sf = sure_fg.ptr<uint8_t>(y), *mb = maybe.ptr<uint8_t>(y),
                  *ex = excluded.ptr<uint8_t>(y);
    const cv::Vec3f *c = col.ptr<cv::Vec3f>(y), *sfm = sum_f.ptr<cv::Vec3f>(y),
                    *sbm = sum_b.ptr<cv::Vec3f>(y);
    const float *nf = n_f.ptr<float>(y), *nb = n_b.ptr<float>(y);
    uint8_t* m = mask.ptr<uint8_t>(y);
    for (int x = 0; x < mask.cols; ++x) {
      if (sf[x] || !mb[x] || ex[x]) continue;  // not in the band
      uint8_t v = m[x];
      if (nf[x] >= 3 && nb[x] >= 3) {
        const cv::Vec3f mf = sfm[x] * (1.0f / nf[x]), mbg = sbm[x] * (1.0f / nb[x]);
        const cv::Vec3f d = mf - mbg;
        const float dd = d.dot(d);
        if (dd > 100.0f) v = (c[x] - mbg).dot(d) > 0.5f * dd ? 255 : 0;
      } else if (gf.ok && gb.ok) {
        cv::Vec3b p(cv::saturate_cast<uint8_t>(c[x][0]), cv::saturate_cast<uint8_t>(c[x][1]),
                    cv::saturate_cast<uint8_t>(c[x][2]));
        v = gf.NegLogLik(p) < gb.NegLogLik(p) ? 255 : 0;
      }
      changed += v != m[x];
      m[x] = v;
    }
  }
  return changed;
}

// RefineBoundaryIn on the box around the mask boundary only.
int RefineBoundary(const cv::Mat& color, cv::Mat& mask, const cv::Mat& excluded, int band) {
  cv::Rect bb = cv::boundingRect(mask);
  if (bb.area() == 0) return 0;
  const int pad = 2 * band + 8;
  bb = cv::Rect(bb.x - pad, bb.y - pad, bb.width + 2 * pad, bb.height + 2 * pad) &
       cv::Rect(0, 0, mask.cols, mask.rows);
  return RefineBoundaryIn(color(bb), mask(bb), excluded(bb), band);
}

}  // namespace

void SegmentOptions::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("SegmentOptions." + m); };
  if (!(grabcut_scale > 0.05 && grabcut_scale <= 1)) fail("grabcut_scale must be in (0.05, 1]");
  if (track_iterations < 1 || track_iterations > 20) fail("track_iterations must be in [1, 20]");
  if (cold_iterations < 1 || cold_iterations > 20) fail("cold_iterations must be in [1, 20]");
  if (!(workspace_half > 0)) fail("workspace_half must be positive");
  if (!(table_half == 0 || table_half > workspace_half)) {
    fail("table_half must be 0 (no second search) or larger than workspace_half");
  }
  if (roi_margin_px < 2) fail("roi_margin_px must be >= 2");
  if (!(max_cloth_height > lifted_height)) fail("max_cloth_height must exceed lifted_height");
  if (!(lifted_height > 0)) fail("lifted_height must be positive");
  if (!(table_color_distance2 > 0)) fail("table_color_distance2 must be positive");
  if (!(hand_margin >= 0)) fail("hand_margin must be >= 0");
  if (!(min_component_fraction >= 0 && min_component_fraction <= 1)) {
    fail("min_component_fraction must be in [0, 1]");
  }
  if (min_hole_px < 0) fail("min_hole_px must be >= 0");
  if (refine_band_px < 0 || refine_band_px > 16) fail("refine_band_px must be in [0, 16]");
  arm.Validate();
}

void BackProjectOptions::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("BackProjectOptions." + m); };
  if (!(max_cloth_height > min_height)) fail("max_cloth_height must exceed min_height");
  if (!(hand_margin >= 0)) fail("hand_margin must be >= 0");
  if (erode_px < 0 || erode_px > 20) fail("erode_px must be in [0, 20]");
  arm.Validate();
}

void CheckRgbd(const cv::Mat& color, const cv::Mat& depth, const Camera& camera,
               const std::string& color_name, const std::string& depth_name) {
  if (color.empty()) throw InputError(color_name + ": image is empty or could not be read");
  if (depth.empty()) throw InputError(depth_name + ": image is empty or could not be read");
  if (color.type() != CV_8UC3) {
    throw InputError(color_name + ": colour image must be 8-bit 3-channel (BGR), got " +
                     Describe(color));
  }
  if (depth.type() != CV_16UC1) {
    throw InputError(depth_name + ": depth image must be 16-bit single-channel, got " +
                     Describe(depth));
  }
  if (color.size() != depth.size()) {
    throw InputError(color_name + " (" + std::to_string(color.cols) + "x" +
                     std::to_string(color.rows) + ") and " + depth_name + " (" +
                     std::to_string(depth.cols) + "x" + std::to_string(depth.rows) +
                     ") differ in size: register colour to depth first");
  }
  if (depth.cols != camera.width || depth.rows != camera.height) {
    throw InputError(depth_name + ": size " + std::to_string(depth.cols) + "x" +
                     std::to_string(depth.rows) + " differs from the camera's width x height " +
                     std::to_string(camera.width) + "x" + std::to_string(camera.height));
  }
}

cv::Mat HeightMap(const cv::Mat& depth, const Camera& camera, const cv::Rect& roi) {
  HeightCoeffs h(camera);
  cv::Mat out(roi.height, roi.width, CV_32FC1);
  for (int y = 0; y < roi.height; ++y) {
    const uint16_t* d = depth.ptr<uint16_t>(y + roi.y) + roi.x;
    float* o = out.ptr<float>(y);
    for (int x = 0; x < roi.width; ++x) {
      o[x] = d[x] ? static_cast<float>(h(x + roi.x, y + roi.y, d[x])) : NAN;
    }
  }
  return out;
}

namespace {

// Where to look: the previous mask's box and a margin, or the workspace's box (the table
// square up to half the cloth's highest) as the camera sees it. Clipped to the image.
cv::Rect SearchRegion(const cv::Mat& previous_mask, bool tracked, const Camera& camera, int W, int H,
                      const SegmentOptions& options) {
  cv::Rect roi;
  if (tracked) {
    roi = cv::boundingRect(previous_mask);
    roi.x -= options.roi_margin_px;
    roi.y -= options.roi_margin_px;
    roi.width += 2 * options.roi_margin_px;
    roi.height += 2 * options.roi_margin_px;
  } else {
    double lo = 1e9, hi = -1e9, top = 1e9, bottom = -1e9;
    for (int k = 0; k < 8; ++k) {
      Eigen::Vector3d w(options.workspace_centre.x() + ((k & 1) ? 1 : -1) * options.workspace_half,
                        options.workspace_centre.y() + ((k & 2) ? 1 : -1) * options.workspace_half,
                        (k & 4) ? 0.5 * options.max_cloth_height : 0.0);
      Eigen::Vector3d p = camera.Project(w);
      if (!(p.z() > 0)) continue;
      lo = std::min(lo, p.x());
      hi = std::max(hi, p.x());
      top = std::min(top, p.y());
      bottom = std::max(bottom, p.y());
    }
    if (lo < hi && top < bottom) {
      lo = std::max(lo, -1.0);
      top = std::max(top, -1.0);
      hi = std::min(hi, W + 1.0);
      bottom = std::min(bottom, H + 1.0);
      roi = cv::Rect(static_cast<int>(lo), static_cast<int>(top), static_cast<int>(hi - lo) + 1,
                     static_cast<int>(bottom - top) + 1);
    }
  }
  return ClipRect(roi, W, H);
}

// Full-resolution maps inside the ROI: `excluded` (too high above the table, or inside a
// hand) and `lifted` (above the table by more than lifted_height: cloth for sure).
void HeightMaps(const cv::Mat& depth, const Camera& camera, const cv::Rect& roi,
                const std::vector<Eigen::Vector3d>& hands, const SegmentOptions& options,
                cv::Mat* excluded, cv::Mat* lifted, int* excluded_px) {
  const double hands_z = HandsMinZ(hands, options.arm) - options.hand_margin;
  const cv::Mat height = HeightMap(depth, camera, roi);
  *excluded = cv::Mat::zeros(roi.size(), CV_8UC1);
  *lifted = cv::Mat::zeros(roi.size(), CV_8UC1);
  for (int y = 0; y < roi.height; ++y) {
    const float* h = height.ptr<float>(y);
    const uint16_t* d = depth.ptr<uint16_t>(y + roi.y) + roi.x;
    uint8_t* e = excluded->ptr<uint8_t>(y);
    uint8_t* l = lifted->ptr<uint8_t>(y);
    for (int x = 0; x < roi.width; ++x) {
      if (std::isnan(h[x])) continue;
      bool ex = h[x] > options.max_cloth_height;
      if (!ex && h[x] >= hands_z) {
        Eigen::Vector3d p = camera.BackProject(x + roi.x, y + roi.y, d[x] * camera.depth_unit);
        ex = InsideAnyHand(p, hands, options.arm, options.hand_margin);
      }
      if (ex) {
        e[x] = 255;
        ++*excluded_px;
      } else if (h[x] > options.lifted_height) {
        l[x] = 255;
      }
    }
  }
}

// A cold start's GrabCut labels: pixels whose colour is far from the table's (a Gaussian fitted
// to the ROI's border ring, excluded pixels left out) are probably cloth, the rest probably
// table.
void MarkPixelsUnlikeTheTable(const cv::Mat& small, const cv::Mat& small_excluded,
                              const SegmentOptions& options, cv::Mat* gc) {
  const cv::Size ssize = small.size();
  const int ring = 2;
  cv::Mat border = cv::Mat::zeros(ssize, CV_8UC1);
  cv::rectangle(border, cv::Rect(0, 0, ssize.width, ssize.height), cv::Scalar(255), 2 * ring);
  border.setTo(0, small_excluded);
  std::vector<cv::Vec3f> vals;
  for (int y = 0; y < ssize.height; ++y) {
    for (int x = 0; x < ssize.width; ++x) {
      if (border.at<uint8_t>(y, x)) {
        cv::Vec3b c = small.at<cv::Vec3b>(y, x);
        vals.emplace_back(c[0], c[1], c[2]);
      }
    }
  }
  if (vals.size() < 8) return;
  cv::Mat data(static_cast<int>(vals.size()), 3, CV_32F, vals.data());
  cv::Mat cov, mean;
  cv::calcCovarMatrix(data, cov, mean, cv::COVAR_NORMAL | cv::COVAR_ROWS | cv::COVAR_SCALE, CV_64F);
  cov += cv::Mat::eye(3, 3, CV_64F) * 9.0;  // colour noise floor
  cv::Mat icov = cov.inv(cv::DECOMP_SVD);
  const double* m = mean.ptr<double>();
  const double* ic = icov.ptr<double>();
  for (int y = 0; y < ssize.height; ++y) {
    const cv::Vec3b* c = small.ptr<cv::Vec3b>(y);
    uint8_t* g = gc->ptr<uint8_t>(y);
    for (int x = 0; x < ssize.width; ++x) {
      double d[3] = {c[x][0] - m[0], c[x][1] - m[1], c[x][2] - m[2]};
      double q = 0;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) q += d[i] * ic[3 * i + j] * d[j];
      }
      if (q > options.table_color_distance2) g[x] = cv::GC_PR_FGD;
    }
  }
}

// Contour detection on the ROI's mask: keeps the outer contours of at least
// min_component_fraction of the largest, filled, with their holes of min_hole_px or more cut
// out (the hole's boundary pixels stay cloth). Returns the mask; counts the components.
cv::Mat KeepLargeComponents(const cv::Mat& roi_mask, const SegmentOptions& options, int* components) {
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(roi_mask, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE);
  double largest = 0;
  std::vector<double> area(contours.size());
  for (size_t k = 0; k < contours.size(); ++k) {
    area[k] = cv::contourArea(contours[k]);
    if (hierarchy[k][3] < 0) largest = std::max(largest, area[k]);
  }
  cv::Mat clean = cv::Mat::zeros(roi_mask.size(), CV_8UC1);
  for (size_t k = 0; k < contours.size(); ++k) {
    if (hierarchy[k][3] >= 0) continue;
    if (area[k] < options.min_component_fraction * largest || area[k] <= 0) continue;
    ++*components;
    cv::drawContours(clean, contours, static_cast<int>(k), cv::Scalar(255), cv::FILLED);
    for (int c = hierarchy[k][2]; c >= 0; c = hierarchy[c][0]) {
      if (area[c] >= options.min_hole_px) {
        cv::drawContours(clean, contours, c, cv::Scalar(0), cv::FILLED);
        cv::drawContours(clean, contours, c, cv::Scalar(255), 1);
      }
    }
  }
  return clean;
}

// Whether the non-empty `mask` comes within `px` pixels of a side of `roi` that lies inside the
// image: the cloth may go on beyond the region searched.
bool ReachesTheRegionsEdge(const cv::Mat& mask, const cv::Rect& roi, int px) {
  const cv::Rect box = cv::boundingRect(mask);
  return (roi.x > 0 && box.x - roi.x < px) || (roi.y > 0 && box.y - roi.y < px) ||
         (roi.x + roi.width < mask.cols && roi.x + roi.width - (box.x + box.width) < px) ||
         (roi.y + roi.height < mask.rows && roi.y + roi.height - (box.y + box.height) < px);
}

cv::Mat SegmentInRegion(const cv::Mat& color, const cv::Mat& depth, const Camera& camera,
                        const SegmentOptions& options, const cv::Mat& previous_mask,
                        const std::vector<Eigen::Vector3d>& grippers, SegmentInfo* info) {
  CheckRgbd(color, depth, camera);
  const int W = color.cols, H = color.rows;
  cv::Mat result = cv::Mat::zeros(H, W, CV_8UC1);
  SegmentInfo& inf = *info;
  inf = SegmentInfo{};
  const std::vector<Eigen::Vector3d> hands = FiniteGrippers(grippers);

  const bool tracked = !previous_mask.empty() && cv::countNonZero(previous_mask) > 0;
  if (!previous_mask.empty() &&
      (previous_mask.size() != color.size() || previous_mask.type() != CV_8UC1)) {
    throw InputError("previous mask: must be 8-bit single-channel and the image's size, got " +
                     Describe(previous_mask));
  }
  const cv::Rect roi = SearchRegion(previous_mask, tracked, camera, W, H, options);
  inf.roi = roi;
  inf.tracked = tracked;
  if (roi.width < 8 || roi.height < 8) return result;
  cv::Mat excluded, lifted;
  HeightMaps(depth, camera, roi, hands, options, &excluded, &lifted, &inf.excluded_px);

  // GrabCut on the reduced ROI
  const double s = options.grabcut_scale;
  cv::Mat small, small_ex, small_lift;
  const cv::Size ssize(std::max(4, static_cast<int>(std::lround(roi.width * s))),
                       std::max(4, static_cast<int>(std::lround(roi.height * s))));
  if (s < 1) {
    cv::resize(color(roi), small, ssize, 0, 0, cv::INTER_AREA);
    cv::resize(excluded, small_ex, ssize, 0, 0, cv::INTER_NEAREST);
    cv::resize(lifted, small_lift, ssize, 0, 0, cv::INTER_NEAREST);
  } else {
    small = color(roi).clone();
    small_ex = excluded;
    small_lift = lifted;
  }
  cv::Mat gc(ssize, CV_8UC1, cv::Scalar(cv::GC_PR_BGD));
  if (tracked) {
    cv::Mat prev;
    cv::resize(previous_mask(roi), prev, ssize, 0, 0, cv::INTER_AREA);
    gc.setTo(cv::GC_PR_FGD, prev > 127);
  } else {
    MarkPixelsUnlikeTheTable(small, small_ex, options, &gc);
    gc.setTo(cv::GC_PR_FGD, small_lift);
  }
  gc.setTo(cv::GC_BGD, small_ex);
  // the ROI border is background
  cv::rectangle(gc, cv::Rect(0, 0, ssize.width, ssize.height), cv::Scalar(cv::GC_BGD), 2);
  const int fg = cv::countNonZero((gc == cv::GC_PR_FGD) | (gc == cv::GC_FGD));
  const int bg = ssize.area() - fg;
  if (fg < 4 || bg < 4) return result;
  cv::Mat bgd_model, fgd_model;
  const int iters = tracked ? options.track_iterations : options.cold_iterations;
  // GrabCut seeds its colour models with k-means on OpenCV's thread-wide RNG, whose state
  // carries over from every earlier call: reset it, so a frame's mask depends on the frame
  // alone and a run gives the same result whatever ran before it in the process
  cv::theRNG() = cv::RNG(kGrabCutSeed);
  cv::grabCut(small, gc, cv::Rect(), bgd_model, fgd_model, iters, cv::GC_INIT_WITH_MASK);
  inf.iterations = iters;
  cv::Mat small_fg = (gc == cv::GC_FGD) | (gc == cv::GC_PR_FGD);

  cv::Mat roi_mask;
  if (s < 1) {
    cv::resize(small_fg, roi_mask, roi.size(), 0, 0, cv::INTER_LINEAR);
    cv::threshold(roi_mask, roi_mask, 127, 255, cv::THRESH_BINARY);
    if (options.refine_band_px > 0) {
      inf.refined_px = RefineBoundary(color(roi), roi_mask, excluded, options.refine_band_px);
    }
  } else {
    roi_mask = small_fg;
  }
  roi_mask.setTo(0, excluded);
  cv::Mat clean = KeepLargeComponents(roi_mask, options, &inf.components);
  clean.setTo(0, excluded);
  clean.copyTo(result(roi));
  return result;
}

}  // namespace

cv::Mat SegmentCloth(const cv::Mat& color, const cv::Mat& depth, const Camera& camera,
                     const SegmentOptions& options, const cv::Mat& previous_mask,
                     const std::vector<Eigen::Vector3d>& grippers, SegmentInfo* info) {
  options.Validate();
  SegmentInfo local;
  SegmentInfo* found = info ? info : &local;
  cv::Mat mask = SegmentInRegion(color, depth, camera, options, previous_mask, grippers, found);
  if (found->tracked && cv::countNonZero(mask) == 0) {
    // the cloth left the last frame's mask (a lost track, or an unrelated frame): search for it
    // as on a first frame
    mask = SegmentCloth(color, depth, camera, options, cv::Mat(), grippers, found);
    found->retracked = true;
    return mask;
  }
  // the GrabCut border (2 px of the reduced image) is background: a cloth cut off by the
  // region's edge ends that far inside it
  const int edge = static_cast<int>(std::ceil(2 / options.grabcut_scale)) + 4;
  if (!found->tracked && options.table_half > 0 &&
      (cv::countNonZero(mask) == 0 || ReachesTheRegionsEdge(mask, found->roi, edge))) {
    SegmentOptions wide = options;
    wide.workspace_half = options.table_half;
    wide.workspace_centre = options.table_centre;
    wide.table_half = 0;
    mask = SegmentInRegion(color, depth, camera, wide, previous_mask, grippers, found);
    found->widened = true;
  }
  return mask;
}

Points BackProjectMask(const cv::Mat& depth, const cv::Mat& mask, const Camera& camera,
                       const BackProjectOptions& options,
                       const std::vector<Eigen::Vector3d>& grippers) {
  options.Validate();
  if (depth.type() != CV_16UC1) {
    throw InputError("depth image must be 16-bit single-channel, got " + Describe(depth));
  }
  if (mask.type() != CV_8UC1 || mask.size() != depth.size()) {
    throw InputError("mask must be 8-bit single-channel and the depth image's size, got " +
                     Describe(mask));
  }
  const std::vector<Eigen::Vector3d> hands = FiniteGrippers(grippers);
  const double hands_z = HandsMinZ(hands, options.arm) - options.hand_margin;
  cv::Mat eroded;  // a new buffer: never erode the caller's mask in place
  if (options.erode_px > 0) {
    const int k = 2 * options.erode_px + 1;
    cv::erode(mask, eroded, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
  } else {
    eroded = mask;
  }
  const Eigen::Matrix3d r = camera.camera_to_world.linear();
  const Eigen::Vector3d t = camera.camera_to_world.translation();
  const int jump = options.edge_jump > 0
                       ? static_cast<int>(std::ceil(options.edge_jump / camera.depth_unit))
                       : 1 << 30;
  std::vector<float> out;
  out.reserve(3 * 16384);
  const int W = depth.cols, H = depth.rows;
  for (int y = 0; y < H; ++y) {
    const uint8_t* m = eroded.ptr<uint8_t>(y);
    const uint16_t* d = depth.ptr<uint16_t>(y);
    const uint16_t* du = y > 0 ? depth.ptr<uint16_t>(y - 1) : nullptr;
    const uint16_t* dd = y + 1 < H ? depth.ptr<uint16_t>(y + 1) : nullptr;
    const double ry = (y - camera.cy) / camera.fy;
    for (int x = 0; x < W; ++x) {
      if (!m[x] || !d[x]) continue;
      const int v = d[x];
      auto far = [&](int n) { return n != 0 && std::abs(n - v) > jump; };
      if ((x > 0 && far(d[x - 1])) || (x + 1 < W && far(d[x + 1])) || (du && far(du[x])) ||
          (dd && far(dd[x]))) {
        continue;
      }
      const double z = v * camera.depth_unit;
      Eigen::Vector3d p = r * Eigen::Vector3d((x - camera.cx) / camera.fx * z, ry * z, z) + t;
      if (p.z() > options.max_cloth_height || p.z() < options.min_height) continue;
      if (p.z() >= hands_z && InsideAnyHand(p, hands, options.arm, options.hand_margin)) continue;
      out.push_back(static_cast<float>(p.x()));
      out.push_back(static_cast<float>(p.y()));
      out.push_back(static_cast<float>(p.z()));
    }
  }
  Points pts(static_cast<int>(out.size() / 3), 3);
  if (!out.empty()) std::copy(out.begin(), out.end(), pts.data());
  return pts;
}

double MaskIoU(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size()) throw std::invalid_argument("MaskIoU: masks differ in size");
  const int inter = cv::countNonZero((a != 0) & (b != 0));
  const int uni = cv::countNonZero((a != 0) | (b != 0));
  return uni == 0 ? 1.0 : static_cast<double>(inter) / uni;
}

}  // namespace refold::perception

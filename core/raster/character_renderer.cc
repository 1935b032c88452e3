// CharacterRenderer (character_renderer.h).
#include "core/raster/character_renderer.h"

#include <map>

#include <algorithm>
#include <chrono>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/raster/canvas_composite.h"

namespace toonstyle::raster {
namespace {

double Ms(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

// Bounds of the clip's key points, padded by the drawing's reach beyond its
// rest skeleton: {min x, min y, max x, max y}.
Eigen::Vector4d ClipBounds(const deform::CharacterDeformer& d, const Eigen::MatrixXd& kp) {
  const Eigen::MatrixXd& rest = d.character().rest;
  const Eigen::MatrixXd& V = d.mesh().V;
  const Eigen::Vector2d rest_lo = rest.colwise().minCoeff(), rest_hi = rest.colwise().maxCoeff();
  const Eigen::Vector2d mesh_lo = V.colwise().minCoeff(), mesh_hi = V.colwise().maxCoeff();
  const double pad = std::max({0.0, rest_lo.x() - mesh_lo.x(), rest_lo.y() - mesh_lo.y(),
                               mesh_hi.x() - rest_hi.x(), mesh_hi.y() - rest_hi.y()});
  Eigen::Vector4d b(1e300, 1e300, -1e300, -1e300);
  for (Eigen::Index f = 0; f < kp.rows(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      b(0) = std::min(b(0), kp(f, 2 * j));
      b(1) = std::min(b(1), kp(f, 2 * j + 1));
      b(2) = std::max(b(2), kp(f, 2 * j));
      b(3) = std::max(b(3), kp(f, 2 * j + 1));
    }
  }
  return b + Eigen::Vector4d(-pad, -pad, pad, pad);
}

}  // namespace

bool CharacterRenderOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (width < 16 || width > 4096 || height < 16 || height > 4096)
    return fail(absl::StrFormat("width/height must be in [16, 4096], got %d x %d", width, height));
  if (for_video && (width % 2 != 0 || height % 2 != 0))
    return fail(absl::StrFormat("width/height must be even for video, got %d x %d", width, height));
  if (!(margin >= 0 && margin <= 0.45)) return fail(absl::StrCat("margin must be in [0, 0.45], got ", margin));
  if (!(shared_scale >= 0) || !std::isfinite(shared_scale))
    return fail(absl::StrCat("shared_scale must be finite and >= 0, got ", shared_scale));
  if (num_threads < 1 || num_threads > 256) return fail(absl::StrCat("num_threads must be in [1, 256], got ", num_threads));
  if (!background.empty() && background.type() != CV_8UC3 && background.type() != CV_8UC4)
    return fail("background must be 8-bit BGR or BGRA");
  if (absl::Status s = limb_keys.Validate(); !s.ok()) return fail(absl::StrCat("limb_keys: ", s.message()));
  return true;
}

double CharacterRenderer::FitScale(const deform::CharacterDeformer& d, const Eigen::MatrixXd& kp,
                                   const CharacterRenderOptions& o) {
  const Eigen::Vector4d b = ClipBounds(d, kp);
  const double w = std::max(1e-9, b(2) - b(0)), h = std::max(1e-9, b(3) - b(1));
  return std::min(o.width * (1 - 2 * o.margin) / w, o.height * (1 - 2 * o.margin) / h);
}

absl::StatusOr<CharacterRenderer> CharacterRenderer::Create(std::shared_ptr<const deform::CharacterDeformer> deformer,
                                                            Eigen::MatrixXd keypoints,
                                                            const CharacterRenderOptions& options,
                                                            const std::vector<deform::PartRanks>& depth_ranks) {
  if (deformer == nullptr) return absl::InvalidArgumentError("no character");
  std::string error;
  if (!options.IsValid(&error)) return absl::InvalidArgumentError(error);
  if (keypoints.rows() < 1 || keypoints.cols() != kFeatureDim)
    return absl::InvalidArgumentError(
        absl::StrCat("key points must be #frames (>= 1) by 34, got ", keypoints.rows(), " by ", keypoints.cols()));
  if (!keypoints.allFinite()) return absl::InvalidArgumentError("key points have a non-finite entry");
  CharacterRenderer r;
  r.options_ = options;
  auto raster = std::make_shared<MeshRasterPrecomputation>();
  // Mesh pixel centres sit at integers, the rasterizer's at +0.5.
  const Eigen::MatrixXd uv = deformer->mesh().V.array() + 0.5;
  if (absl::Status s = MeshRasterPrecompute(deformer->character().texture, uv, deformer->mesh().F, raster.get());
      !s.ok())
    return s;
  r.raster_ = std::move(raster);
  if (!depth_ranks.empty() && static_cast<Eigen::Index>(depth_ranks.size()) != keypoints.rows())
    return absl::InvalidArgumentError(absl::StrCat("depth ranks for ", depth_ranks.size(), " frames, the clip has ",
                                                   keypoints.rows()));
  {
    std::map<deform::PartRanks, int> seen;
    r.frame_order_.assign(static_cast<size_t>(keypoints.rows()), 0);
    for (Eigen::Index f = 0; f < keypoints.rows(); ++f) {
      const deform::PartRanks& ranks = depth_ranks.empty() ? deform::RestDepthOrder() : depth_ranks[f];
      auto [it, fresh] = seen.emplace(ranks, static_cast<int>(r.orders_.size()));
      if (fresh) r.orders_.push_back(deformer->DrawOrder(ranks));
      r.frame_order_[f] = it->second;
    }
  }
  r.scale_ = options.shared_scale > 0 ? options.shared_scale : FitScale(*deformer, keypoints, options);
  const Eigen::Vector4d b = ClipBounds(*deformer, keypoints);
  const Eigen::RowVector2d centre(0.5 * (b(0) + b(2)), 0.5 * (b(1) + b(3)));
  r.offset_ = Eigen::RowVector2d(options.width / 2.0, options.height / 2.0) - r.scale_ * centre;
  if (!options.background.empty()) {
    cv::resize(options.background, r.background_, cv::Size(options.width, options.height), 0, 0, cv::INTER_AREA);
  }
  r.deformer_ = std::move(deformer);
  r.keypoints_ = std::move(keypoints);
  return r;
}

absl::StatusOr<Eigen::MatrixXd> CharacterRenderer::FrameVertices(int f, deform::ArapSolveInfo* info) const {
  if (f < 0 || f >= num_frames())
    return absl::OutOfRangeError(absl::StrCat("frame ", f, " outside [0, ", num_frames(), ")"));
  Eigen::MatrixXd pose(kNumJoints, 2);
  for (int j = 0; j < kNumJoints; ++j) pose.row(j) << keypoints_(f, 2 * j), keypoints_(f, 2 * j + 1);
  Eigen::MatrixXd v;
  bool keyed = false;
  for (const auto& k : options_.limb_keys.keys) keyed = keyed || !k.empty();
  const absl::Status s = keyed ? deformer_->Deform(pose, options_.limb_keys.At(f, deformer_->subkeys().omega), &v, info)
                               : deformer_->Deform(pose, &v, info);
  if (!s.ok())
    return absl::Status(s.code(), absl::StrCat("frame ", f, ": ", s.message()));
  Eigen::MatrixXd out = (v.array() + 0.5).matrix() * scale_;
  out.rowwise() += offset_;
  return out;
}

absl::StatusOr<cv::Mat> CharacterRenderer::RenderFrame(int f, FrameTimings* timings) const {
  auto t0 = std::chrono::steady_clock::now();
  absl::StatusOr<Eigen::MatrixXd> v = FrameVertices(f);
  if (!v.ok()) return v.status();
  FrameTimings t;
  t.solve_ms = Ms(t0);
  t0 = std::chrono::steady_clock::now();
  absl::StatusOr<cv::Mat> canvas = NewCanvas(options_.width, options_.height, CV_8UC4);
  if (!canvas.ok()) return canvas.status();
  MeshRasterOptions ro;
  ro.num_threads = options_.num_threads;
  if (absl::Status s = RasterizeMesh(*raster_, *v, orders_[frame_order_[f]], ro, &*canvas); !s.ok()) return s;
  t.raster_ms = Ms(t0);
  t0 = std::chrono::steady_clock::now();
  CompositeOptions co;
  co.output = options_.transparent ? CompositeOutput::kBgra : CompositeOutput::kBgr;
  co.background_color = options_.background_color;
  co.background = background_;
  co.num_threads = options_.num_threads;
  cv::Mat out;
  if (absl::Status s = CompositeCanvas(*canvas, co, &out); !s.ok()) return s;
  if (!options_.label.empty()) {
    cv::putText(out, options_.label, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(60, 60, 60, 255), 1, cv::LINE_AA);
  }
  t.composite_ms = Ms(t0);
  if (timings != nullptr) *timings = t;
  return out;
}

}  // namespace toonstyle::raster

// NNSF methods for the evaluation (eval_methods.h).
#include "core/harness/nnsf_methods.h"

#include <chrono>
#include <cmath>
#include <functional>
#include <future>
#include <limits>
#include <list>
#include <memory>
#include <mutex>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/harness/method_base.h"
#include "core/factorization/sparse_coding.h"
#include "core/style/factor_training.h"
#include "core/style/placement.h"
#include "core/style/style_model.h"

namespace toonstyle::harness {
namespace {

using style::FeatureClip;
using style::OptionsToJson;
using style::StyleMoments;
using style::TrainedFactors;
using style::TrainFactors;
using style::TranslatedFeatures;
using style::TranslateFeatures;

// What a training produces; shared (immutable) between methods whose
// options differ only in how they translate.
struct Trained {
  nnsf::NnsfModel model;
  style::StyleStatistics stats;
  std::vector<int> character_of;  // style -> character index, -1 if unseen
  double rmse = std::numeric_limits<double>::quiet_NaN();
  int64_t clipped = 0;
  double seconds = 0;  // wall time of the training itself
};
using TrainedPtr = std::shared_ptr<const Trained>;

// FNV-1a over the bytes of the training clips and labels.
uint64_t Fingerprint(const std::vector<LabeledClip>& clips, int num_styles, int num_contents) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  mix(&num_styles, sizeof num_styles);
  mix(&num_contents, sizeof num_contents);
  for (const LabeledClip& c : clips) {
    const Eigen::Index r = c.frames.rows(), k = c.frames.cols();
    mix(&r, sizeof r);
    mix(&k, sizeof k);
    mix(c.frames.data(), sizeof(double) * static_cast<size_t>(c.frames.size()));
    mix(&c.style, sizeof c.style);
    mix(&c.content, sizeof c.content);
  }
  return h;
}

// Training-relevant options only (transfer, timing, smoothing and threads
// do not change the factors).
std::string TrainingKey(const NnsfMethodOptions& o) {
  nlohmann::json j = OptionsToJson(o.nnsf);
  j.erase("transfer");
  j.erase("timing");
  j.erase("smooth_seconds");
  j.erase("num_threads");
  j["independent"] = o.independent;
  j["feature_map"] = o.feature_map.ToJson();
  return j.dump();
}

// Process-wide, small LRU of recent trainings. Concurrent requests for one
// key train once (the others wait on its future).
class TrainingCache {
 public:
  static TrainingCache& Get() {
    static TrainingCache* cache = new TrainingCache();
    return *cache;
  }
  absl::StatusOr<TrainedPtr> GetOrTrain(const std::string& key,
                                        const std::function<absl::StatusOr<TrainedPtr>()>& train) {
    std::shared_future<absl::StatusOr<TrainedPtr>> future;
    std::promise<absl::StatusOr<TrainedPtr>> promise;
    bool mine = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      for (auto it = entries_.begin(); it != entries_.end(); ++it) {
        if (it->first == key) {
          future = it->second;
          entries_.splice(entries_.begin(), entries_, it);
          break;
        }
      }
      if (!future.valid()) {
        future = promise.get_future().share();
        entries_.emplace_front(key, future);
        if (entries_.size() > kCapacity) entries_.pop_back();
        mine = true;
      }
    }
    if (mine) {
      absl::StatusOr<TrainedPtr> result = train();
      promise.set_value(result);
      if (!result.ok()) {  // do not keep failures
        std::lock_guard<std::mutex> lock(mu_);
        entries_.remove_if([&](const auto& e) { return e.first == key; });
      }
      return result;
    }
    return future.get();
  }

 private:
  static constexpr size_t kCapacity = 8;
  std::mutex mu_;
  std::list<std::pair<std::string, std::shared_future<absl::StatusOr<TrainedPtr>>>> entries_;
};

class NnsfMethod final : public internal::RivalBase {
 public:
  explicit NnsfMethod(NnsfMethodOptions o) : o_(std::move(o)) {}
  std::string name() const override { return o_.name; }

  absl::Status CheckOptions() const override {
    std::string error;
    if (!o_.nnsf.IsValid(&error)) return absl::InvalidArgumentError(name() + ": " + error);
    return o_.feature_map.Validate();
  }

  absl::Status Fit(const std::vector<LabeledClip>& clips, int num_styles,
                   int num_contents) override {
    notes_.clear();
    const std::string key = absl::StrCat(Fingerprint(clips, num_styles, num_contents), "|",
                                         TrainingKey(o_));
    absl::StatusOr<TrainedPtr> t = TrainingCache::Get().GetOrTrain(
        key, [&]() { return TrainNew(clips, num_styles, num_contents); });
    if (!t.ok())
      return absl::Status(t.status().code(), name() + ": " + std::string(t.status().message()));
    trained_state_ = *std::move(t);
    if (trained_state_->clipped > 0)
      notes_.push_back(absl::StrCat(name(), ": ", trained_state_->clipped,
                                    " feature values below 0 clipped"));
    return absl::OkStatus();
  }

  absl::StatusOr<TranslatedClip> Translate(const LabeledClip& source,
                                           int target_style) const override {
    if (absl::Status s = CheckSource(source, target_style); !s.ok()) return s;
    const Trained& t = *trained_state_;
    const int src = t.character_of[source.style], tgt = t.character_of[target_style];
    if (src < 0 || tgt < 0)
      return absl::FailedPreconditionError(absl::StrFormat(
          "%s: style %d has no training clips", name(), src < 0 ? source.style : target_style));
    absl::StatusOr<TranslatedFeatures> r = TranslateFeatures(
        t.model, t.stats, o_.feature_map, o_.nnsf, Features(source.frames, nullptr), src, tgt, source.fps);
    if (!r.ok()) return r.status();
    const Eigen::MatrixXd raw = FromFeatures(o_.feature_map, r->X);
    if (!o_.place) return TranslatedClip{raw, {}};
    // As the model service serves it: a body on the ground (placement.h).
    style::PlacedClip placed = style::PlaceTranslation(raw, source.frames, source.root, source.fps);
    return TranslatedClip{std::move(placed.points), std::move(placed.root)};
  }

  absl::StatusOr<Eigen::MatrixXd> Codes(const LabeledClip& clip) const override {
    if (!trained_) return absl::FailedPreconditionError(name() + ": not trained");
    const Trained& t = *trained_state_;
    if (clip.style < 0 || clip.style >= num_styles_ || t.character_of[clip.style] < 0)
      return absl::InvalidArgumentError(absl::StrFormat("%s: style %d unknown", name(), clip.style));
    Eigen::MatrixXd u;
    absl::StatusOr<nnsf::Summary> s = nnsf::EncodeFixedV(
        Features(clip.frames, nullptr), t.model.V[t.character_of[clip.style]], o_.nnsf, &u);
    if (!s.ok()) return s.status();
    return u;
  }

  double train_seconds() const override {
    return trained_state_ ? trained_state_->seconds : std::numeric_limits<double>::quiet_NaN();
  }
  double training_rmse() const override {
    return trained_state_ ? trained_state_->rmse : std::numeric_limits<double>::quiet_NaN();
  }
  std::vector<std::string> notes() const override { return notes_; }

 private:
  // Template points -> features, negatives clipped to 0 (counted).
  Eigen::MatrixXd Features(const Eigen::MatrixXd& p, int64_t* clipped) const {
    Eigen::MatrixXd f = (p.array() + o_.feature_map.offset) * o_.feature_map.scale;
    if (clipped != nullptr) *clipped += (f.array() < 0).count();
    return f.cwiseMax(0.0);
  }

  absl::StatusOr<TrainedPtr> TrainNew(const std::vector<LabeledClip>& clips,
                                      int num_styles, int num_contents) const {
    const auto start = std::chrono::steady_clock::now();
    auto out = std::make_shared<Trained>();
    std::vector<FeatureClip> fc;
    fc.reserve(clips.size());
    std::vector<int> seen(num_styles, 0);
    for (const LabeledClip& c : clips) {
      fc.push_back({Features(c.frames, &out->clipped), c.style, c.content});
      ++seen[c.style];
    }
    // Styles the data never shows cannot be characters of the model: map the
    // seen styles onto dense character indices.
    out->character_of.assign(num_styles, -1);
    int num_chars = 0;
    for (int s = 0; s < num_styles; ++s) {
      if (seen[s] > 0) out->character_of[s] = num_chars++;
    }
    for (FeatureClip& c : fc) c.character = out->character_of[c.character];
    if (o_.independent) {
      // Each style's frames stacked, Algorithm 1 on them alone.
      std::vector<Eigen::MatrixXd> x(num_chars);
      std::vector<Eigen::Index> rows(num_chars, 0), next(num_chars, 0);
      for (const FeatureClip& c : fc) rows[c.character] += c.X.rows();
      for (int c = 0; c < num_chars; ++c) x[c].resize(rows[c], kFeatureDim);
      for (const FeatureClip& c : fc) {
        x[c.character].middleRows(next[c.character], c.X.rows()) = c.X;
        next[c.character] += c.X.rows();
      }
      out->model.U.resize(num_chars);
      out->model.V.resize(num_chars);
      out->stats = style::FitStyleStatistics(fc, o_.feature_map, num_chars, num_contents);
      out->stats.tempo = Eigen::VectorXd::Zero(num_chars);
      double rss = 0;
      Eigen::Index n = 0;
      for (int c = 0; c < num_chars; ++c) {
        nnsf::NnsfOptions o = o_.nnsf;
        o.seed = o_.nnsf.seed + 7919 * static_cast<uint64_t>(c + 1);  // own draw per style
        nnsf::Factors f;
        absl::StatusOr<nnsf::Summary> s = nnsf::SparseCode(x[c], o, &f);
        if (!s.ok()) return s.status();
        rss += (x[c] - f.U * f.V).squaredNorm();
        n += x[c].size();
        out->model.U[c] = std::move(f.U);
        out->model.V[c] = std::move(f.V);
      }
      out->rmse = std::sqrt(rss / static_cast<double>(std::max<Eigen::Index>(n, 1))) /
                  o_.feature_map.scale;
    } else {
      absl::StatusOr<TrainedFactors> t = TrainFactors(fc, num_chars, num_contents, o_.nnsf, o_.feature_map);
      if (!t.ok()) return t.status();
      out->model = std::move(t->factors);
      out->stats = std::move(t->stats);
      out->rmse = t->reconstruction_rmse / o_.feature_map.scale;
    }
    out->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return TrainedPtr(std::move(out));
  }

  NnsfMethodOptions o_;
  TrainedPtr trained_state_;
  std::vector<std::string> notes_;
};

}  // namespace

std::unique_ptr<TranslationMethod> MakeNnsfMethod(const NnsfMethodOptions& options) {
  return std::make_unique<NnsfMethod>(options);
}

}  // namespace toonstyle::harness

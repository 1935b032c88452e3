// Training a StyleModel from labelled sequences, and its persistence.
#include "core/style/style_model.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <set>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/style/factor_training.h"

namespace toonstyle::style {
namespace {


std::string SummaryToText(const nnsf::Summary& s) { return s.BriefReport(); }

nlohmann::json HistoryJson(const nnsf::Summary& s) {
  nlohmann::json h = nlohmann::json::array();
  for (const auto& rec : s.history) {
    h.push_back({rec.iteration, rec.objective, rec.reconstruction, rec.sparsity,
                 rec.step});
  }
  return {{"termination", std::string(nnsf::TerminationTypeName(s.termination))},
          {"message", s.message},
          {"iterations", s.iterations},
          {"initial_objective", s.initial_objective},
          {"final_objective", s.final_objective},
          {"seconds", s.seconds},
          {"history_columns",
           {"iteration", "objective", "reconstruction", "sparsity", "step"}},
          {"history", h}};
}

}  // namespace

absl::StatusOr<int> StyleModel::CharacterIndex(std::string_view name) const {
  for (size_t i = 0; i < characters.size(); ++i) {
    if (characters[i] == name) return static_cast<int>(i);
  }
  return absl::NotFoundError(absl::StrCat("character '", std::string(name),
                                          "' is not in the model (known: ",
                                          absl::StrJoin(characters, ", "), ")"));
}

absl::StatusOr<StyleModel> TrainStyleModel(
    const std::vector<SkeletonSequence>& sequences,
    const nnsf::NnsfOptions& options, const TrainProgress& progress) {
  std::string error;
  if (!options.IsValid(&error)) {
    return absl::InvalidArgumentError(absl::StrCat("training options: ", error));
  }
  if (sequences.empty()) {
    return absl::InvalidArgumentError("no sequences to train on");
  }
  std::set<std::string> chars, classes;
  for (size_t i = 0; i < sequences.size(); ++i) {
    const SkeletonSequence& s = sequences[i];
    const std::string where = absl::StrCat("sequence ", i, " (", s.character,
                                           "/", s.motion_class, ")");
    if (s.character.empty() || s.motion_class.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": needs a character and a motion class"));
    }
    if (absl::Status st = ValidateSequence(s); !st.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": ", st.message()));
    }
    if (absl::Status st = RequireComplete(s); !st.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": ", st.message()));
    }
    if (s.space == CoordinateSpace::kTemplate) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, ": already in template space; train on sequences in their "
                 "own proportions (world or image space)"));
    }
    if (s.num_frames() == 0) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": no frames"));
    }
    chars.insert(s.character);
    classes.insert(s.motion_class);
  }

  StyleModel model;
  model.options = options;
  model.characters.assign(chars.begin(), chars.end());
  model.motion_classes.assign(classes.begin(), classes.end());
  const int num_chars = static_cast<int>(model.characters.size());

  const int num_classes = static_cast<int>(model.motion_classes.size());
  model.proportions.resize(num_chars);
  model.units.resize(num_chars);

  std::vector<FeatureClip> feature_clips;  // per sequence, character order
  for (int c = 0; c < num_chars; ++c) {
    std::vector<const SkeletonSequence*> mine;
    for (const auto& s : sequences) {
      if (s.character == model.characters[c]) mine.push_back(&s);
    }
    for (const auto* s : mine) {
      if (s->space != mine.front()->space || s->unit != mine.front()->unit) {
        return absl::InvalidArgumentError(absl::StrCat(
            "character '", model.characters[c],
            "': sequences mix coordinate spaces or units (",
            std::string(CoordinateSpaceName(mine.front()->space)), " ", mine.front()->unit,
            " vs ", std::string(CoordinateSpaceName(s->space)), " ", s->unit, ")"));
      }
    }
    model.units[c] = mine.front()->unit;
    const SkeletonSequence all = ConcatenateFrames(mine);
    absl::StatusOr<BodyProportion> prop = EstimateProportion(all);
    if (!prop.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "character '", model.characters[c], "': ", prop.status().message()));
    }
    model.proportions[c] = *prop;
    absl::StatusOr<Unifier> unifier = Unifier::Create(*prop);
    if (!unifier.ok()) return unifier.status();

    for (const auto* s : mine) {
      absl::StatusOr<UnifiedSequence> u = unifier->ToTemplate(*s);
      if (!u.ok()) return u.status();
      absl::StatusOr<Eigen::MatrixXd> f = ToFeatures(model.feature_map, u->templ);
      if (!f.ok()) {
        return absl::InvalidArgumentError(
            absl::StrCat("character '", model.characters[c], "', class '",
                         s->motion_class, "': ", f.status().message()));
      }
      const int cls = static_cast<int>(
          std::lower_bound(model.motion_classes.begin(),
                           model.motion_classes.end(), s->motion_class) -
          model.motion_classes.begin());
      feature_clips.push_back({*std::move(f), c, cls});
    }
  }

  // Progress stages name characters, not indices.
  nnsf::ProgressCallback cb;
  if (progress) {
    cb = [&](std::string_view stage, const nnsf::IterationRecord& rec) {
      constexpr std::string_view kPrefix = "character ";
      if (stage.substr(0, kPrefix.size()) == kPrefix) {
        const int idx = std::atoi(std::string(stage.substr(kPrefix.size())).c_str());
        if (idx >= 0 && idx < num_chars) {
          return progress(absl::StrCat(std::string(kPrefix), model.characters[idx]), rec);
        }
      }
      return progress(stage, rec);
    };
  }
  const auto t0 = std::chrono::steady_clock::now();
  absl::StatusOr<TrainedFactors> trained = TrainFactors(
      feature_clips, num_chars, num_classes, options, model.feature_map, cb);
  if (!trained.ok()) return trained.status();
  model.factors = std::move(trained->factors);
  model.labels = std::move(trained->labels);
  model.stats = std::move(trained->stats);
  const nnsf::TrainSummary* summary = &trained->summary;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  nlohmann::json per_char = nlohmann::json::object();
  for (int c = 0; c < num_chars; ++c) {
    per_char[model.characters[c]] = HistoryJson(summary->per_character[c]);
  }
  model.training_summary = {
      {"objective", summary->objective},
      {"class_term", summary->class_term},
      {"reconstruction_rmse", trained->reconstruction_rmse},
      {"frames", trained->frames},
      {"seconds", seconds},
      {"pooled", HistoryJson(summary->pooled)},
      {"aligned", HistoryJson(summary->aligned)},
      {"aligned_rows", trained->aligned_rows},
      {"per_character", per_char},
      {"report", SummaryToText(summary->pooled)}};
  return model;
}

nnsf::NnsfOptions DefaultTranslationOptions() {
  nnsf::NnsfOptions o;
  // Measured with the judges of issue 7 (README "Style translation"): the
  // per-clip feature moments of the characters, plus what the aligned
  // coupled dictionaries add beyond them (the mean-free residual of the
  // codes, smoothed over 0.1 s so per-frame encoding jitter does not make
  // the feet slide) scored best on the combined score and retrieval among
  // the translations that are all plausible skeletons; every translation is
  // then placed on the template skeleton with the source's foot contacts
  // (placement.h).
  o.mode = "aligned";
  o.transfer = "residual_moments";
  o.timing = false;
  o.smooth_seconds = 0.1;
  return o;
}

nlohmann::json OptionsToJson(const nnsf::NnsfOptions& o) {
  return {{"mode", o.mode},
          {"rank", o.rank},
          {"alpha", o.alpha},
          {"beta", o.beta},
          {"max_iter", o.max_iter},
          {"tol", o.tol},
          {"step_rule",
           o.step_rule == nnsf::StepRule::kAdaptive ? "adaptive" : "lipschitz"},
          {"initial_step", o.initial_step},
          {"step_growth", o.step_growth},
          {"max_step_halvings", o.max_step_halvings},
          {"step_cap_fraction", o.step_cap_fraction},
          {"step_cap_relax", o.step_cap_relax},
          {"seed", o.seed},
          {"init", o.init == nnsf::InitMethod::kRandom ? "random" : "nndsvd"},
          {"ridge", o.ridge},
          {"psi", o.psi},
          {"pooled_iter", o.pooled_iter},
          {"encode_iter", o.encode_iter},
          {"num_threads", o.num_threads},
          {"gamma", o.gamma},
          {"class_refresh", o.class_refresh},
          {"align_stride", o.align_stride},
          {"transfer", o.transfer},
          {"timing", o.timing},
          {"smooth_seconds", o.smooth_seconds}};
}

absl::StatusOr<nnsf::NnsfOptions> OptionsFromJson(const nlohmann::json& j) {
  nnsf::NnsfOptions o;
  try {
    o.mode = j.at("mode").get<std::string>();
    o.rank = j.at("rank").get<int>();
    o.alpha = j.at("alpha").get<double>();
    o.beta = j.at("beta").get<double>();
    o.max_iter = j.at("max_iter").get<int>();
    o.tol = j.at("tol").get<double>();
    const std::string step = j.at("step_rule").get<std::string>();
    if (step != "adaptive" && step != "lipschitz") {
      return absl::DataLossError(absl::StrCat("training_parameters.step_rule: '", step, "'"));
    }
    o.step_rule = step == "adaptive" ? nnsf::StepRule::kAdaptive : nnsf::StepRule::kLipschitz;
    o.initial_step = j.at("initial_step").get<double>();
    o.step_growth = j.at("step_growth").get<double>();
    o.max_step_halvings = j.at("max_step_halvings").get<int>();
    // Added after format_version 1 shipped: older models lack them.
    o.step_cap_fraction = j.value("step_cap_fraction", o.step_cap_fraction);
    o.step_cap_relax = j.value("step_cap_relax", o.step_cap_relax);
    o.seed = j.at("seed").get<uint64_t>();
    const std::string init = j.at("init").get<std::string>();
    o.init = init == "nndsvd" ? nnsf::InitMethod::kNndsvd : nnsf::InitMethod::kRandom;
    o.ridge = j.at("ridge").get<double>();
    o.psi = j.at("psi").get<std::vector<double>>();
    o.pooled_iter = j.at("pooled_iter").get<int>();
    o.encode_iter = j.at("encode_iter").get<int>();
    o.num_threads = j.at("num_threads").get<int>();
    // Beyond-paper fields (added with issue 3): older models lack them and
    // were trained in paper mode with the paper's translation.
    o.gamma = j.value("gamma", o.gamma);
    o.class_refresh = j.value("class_refresh", o.class_refresh);
    o.align_stride = j.value("align_stride", o.align_stride);
    o.transfer = j.value("transfer", o.transfer);
    o.timing = j.value("timing", o.timing);
    o.smooth_seconds = j.value("smooth_seconds", o.smooth_seconds);
  } catch (const nlohmann::json::exception& e) {
    return absl::DataLossError(absl::StrCat("training_parameters: ", e.what()));
  }
  std::string error;
  if (!o.IsValid(&error)) {
    return absl::DataLossError(absl::StrCat("training_parameters: ", error));
  }
  return o;
}

namespace {
std::string VName(int c) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "V_%03d", c);
  return buf;
}
}  // namespace

nlohmann::json ModelMeta(const StyleModel& m) {
  nlohmann::json props = nlohmann::json::object();
  nlohmann::json frames = nlohmann::json::object();
  for (size_t c = 0; c < m.characters.size(); ++c) {
    props[m.characters[c]] = BodyProportionToJson(m.proportions[c]);
    props[m.characters[c]]["unit"] = m.units[c];
    frames[m.characters[c]] = m.factors.U[c].rows();
  }
  std::vector<std::string> joints(kJointNames.begin(), kJointNames.end());
  return {{"format", "toonstyle.nnsf-model"},
          {"format_version", 1},
          {"mode", m.options.mode},
          {"rank", m.options.rank},
          {"feature_dim", kFeatureDim},
          {"joint_order", joints},
          {"characters", m.characters},
          {"motion_classes", m.motion_classes},
          {"frames_per_character", frames},
          {"training_parameters", OptionsToJson(m.options)},
          {"affine_map", m.feature_map.ToJson()},
          {"unification", {{"template", BodyProportionToJson(TemplateProportion())},
                           {"characters", props}}},
          {"matrices",
           {{"U", "all frames' codes (#frames by k), characters stacked in order"},
            {"V_<c>", "style weights of character c (k by 34), c = index in characters"},
            {"V_pooled", "pooled factorization that initialized every V_c (k by 34)"},
            {"W", "class projection, Eq. 8 (r by k)"},
            {"P", "Eq. 6 projector (k by k)"},
            {"labels", "class index of each row of U (#frames by 1)"},
            {"tempo", "log-tempo offset tau of each character (#characters by 1), for timing"},
            {"angle_mean", "per character offset of the per-clip mean joint angle (#characters by 17, radians), transfer angles"},
            {"angle_log_std", "per character offset of the per-clip log spread of each joint angle (#characters by 17)"},
            {"moment_mean", "per character offset of per-clip feature means (#characters by 34)"},
            {"moment_log_std", "per character offset of per-clip log feature spread (#characters by 34)"}}},
          {"training_summary", m.training_summary}};
}

std::map<std::string, Eigen::MatrixXd> ModelMatrices(const StyleModel& m) {
  std::map<std::string, Eigen::MatrixXd> out;
  Eigen::Index rows = 0;
  for (const auto& u : m.factors.U) rows += u.rows();
  Eigen::MatrixXd U(rows, m.options.rank);
  Eigen::MatrixXd labels(rows, 1);
  Eigen::Index r = 0;
  for (size_t c = 0; c < m.factors.U.size(); ++c) {
    U.middleRows(r, m.factors.U[c].rows()) = m.factors.U[c];
    labels.middleRows(r, m.factors.U[c].rows()) = m.labels[c].cast<double>();
    r += m.factors.U[c].rows();
    out[VName(static_cast<int>(c))] = m.factors.V[c];
  }
  out["U"] = U;
  out["labels"] = labels;
  out["V_pooled"] = m.factors.V_pooled;
  out["W"] = m.factors.W;
  out["P"] = m.factors.P;
  Eigen::MatrixXd tempo = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(m.characters.size()), 1);
  if (m.stats.tempo.size() == tempo.rows()) tempo.col(0) = m.stats.tempo;
  out["tempo"] = tempo;
  if (m.stats.moments.mean.rows() == tempo.rows()) {
    out["moment_mean"] = m.stats.moments.mean;
    out["moment_log_std"] = m.stats.moments.log_std;
  }
  if (m.stats.angles.mean.rows() == tempo.rows()) {
    out["angle_mean"] = m.stats.angles.mean;
    out["angle_log_std"] = m.stats.angles.log_std;
  }
  return out;
}

absl::StatusOr<StyleModel> ModelFromVersion(
    const store::ModelRepository::Version& v) {
  StyleModel m;
  const nlohmann::json& meta = v.meta;
  const std::string where = absl::StrCat("model ", v.model, " version ", v.version);
  try {
    if (meta.at("format").get<std::string>() != "toonstyle.nnsf-model") {
      return absl::DataLossError(absl::StrCat(where, ": meta.json format is not toonstyle.nnsf-model"));
    }
    m.characters = meta.at("characters").get<std::vector<std::string>>();
    m.motion_classes = meta.at("motion_classes").get<std::vector<std::string>>();
    absl::StatusOr<nnsf::NnsfOptions> o = OptionsFromJson(meta.at("training_parameters"));
    if (!o.ok()) return absl::DataLossError(absl::StrCat(where, ": ", o.status().message()));
    m.options = *o;
    absl::StatusOr<FeatureMap> fm = FeatureMap::FromJson(meta.at("affine_map"));
    if (!fm.ok()) return absl::DataLossError(absl::StrCat(where, ": affine_map: ", fm.status().message()));
    m.feature_map = *fm;
    const auto& props = meta.at("unification").at("characters");
    for (const auto& c : m.characters) {
      absl::StatusOr<BodyProportion> p = BodyProportionFromJson(props.at(c));
      if (!p.ok()) {
        return absl::DataLossError(absl::StrCat(where, ": unification of '", c, "': ", p.status().message()));
      }
      m.proportions.push_back(*p);
      m.units.push_back(props.at(c).value("unit", ""));
    }
    m.training_summary = meta.value("training_summary", nlohmann::json::object());
    const auto& frames = meta.at("frames_per_character");
    const int k = m.options.rank;
    auto get = [&](const std::string& name) -> const Eigen::MatrixXd* {
      auto it = v.matrices.find(name);
      return it == v.matrices.end() ? nullptr : &it->second;
    };
    const Eigen::MatrixXd* U = get("U");
    const Eigen::MatrixXd* labels = get("labels");
    const Eigen::MatrixXd* W = get("W");
    const Eigen::MatrixXd* P = get("P");
    const Eigen::MatrixXd* Vp = get("V_pooled");
    if (!U || !labels || !W || !P || !Vp) {
      return absl::DataLossError(absl::StrCat(where, ": a factor matrix (U, labels, W, P or V_pooled) is missing"));
    }
    if (U->cols() != k || labels->rows() != U->rows() || W->cols() != k ||
        W->rows() != static_cast<Eigen::Index>(m.motion_classes.size()) ||
        P->rows() != k || P->cols() != k || Vp->rows() != k || Vp->cols() != kFeatureDim) {
      return absl::DataLossError(absl::StrCat(where, ": factor matrix shapes disagree with rank ", k));
    }
    Eigen::Index r = 0;
    for (size_t c = 0; c < m.characters.size(); ++c) {
      const Eigen::Index n = frames.at(m.characters[c]).get<Eigen::Index>();
      const Eigen::MatrixXd* V = get(VName(static_cast<int>(c)));
      if (!V || V->rows() != k || V->cols() != kFeatureDim) {
        return absl::DataLossError(absl::StrCat(where, ": ", VName(static_cast<int>(c)), " missing or not ", k, " by 34"));
      }
      if (n < 0 || r + n > U->rows()) {
        return absl::DataLossError(absl::StrCat(where, ": frames_per_character exceeds U"));
      }
      m.factors.U.push_back(U->middleRows(r, n));
      m.factors.V.push_back(*V);
      m.labels.push_back(labels->middleRows(r, n).col(0).cast<int>());
      r += n;
    }
    if (r != U->rows()) {
      return absl::DataLossError(absl::StrCat(where, ": U has ", U->rows(), " rows, frames_per_character sum to ", r));
    }
    m.factors.W = *W;
    m.factors.P = *P;
    m.factors.V_pooled = *Vp;
    // Models written before the tempo model have no tempo.npy: no timing.
    const Eigen::MatrixXd* tempo = get("tempo");
    m.stats.tempo = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(m.characters.size()));
    if (tempo != nullptr) {
      if (tempo->rows() != m.stats.tempo.size() || tempo->cols() != 1 || !tempo->allFinite()) {
        return absl::DataLossError(absl::StrCat(where, ": tempo is not #characters by 1 and finite"));
      }
      m.stats.tempo = tempo->col(0);
    }
    const Eigen::MatrixXd* mm = get("moment_mean");
    const Eigen::MatrixXd* ms = get("moment_log_std");
    if (mm != nullptr && ms != nullptr) {
      const Eigen::Index C = static_cast<Eigen::Index>(m.characters.size());
      if (mm->rows() != C || ms->rows() != C || mm->cols() != kFeatureDim ||
          ms->cols() != kFeatureDim || !mm->allFinite() || !ms->allFinite()) {
        return absl::DataLossError(absl::StrCat(where, ": moment matrices are not #characters by 34 and finite"));
      }
      m.stats.moments.mean = *mm;
      m.stats.moments.log_std = *ms;
    }
    // ...and before the joint-angle moments: no `angles` transfer.
    const Eigen::MatrixXd* am = get("angle_mean");
    const Eigen::MatrixXd* as = get("angle_log_std");
    if (am != nullptr && as != nullptr) {
      const Eigen::Index C = static_cast<Eigen::Index>(m.characters.size());
      if (am->rows() != C || as->rows() != C || am->cols() != kNumJoints ||
          as->cols() != kNumJoints || !am->allFinite() || !as->allFinite()) {
        return absl::DataLossError(absl::StrCat(where, ": angle moment matrices are not #characters by 17 and finite"));
      }
      m.stats.angles.mean = *am;
      m.stats.angles.log_std = *as;
    }
  } catch (const nlohmann::json::exception& e) {
    return absl::DataLossError(absl::StrCat(where, ": meta.json: ", e.what()));
  }
  return m;
}

}  // namespace toonstyle::style

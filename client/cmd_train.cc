// `toonstyle train` and `toonstyle jobs ...`: start NNSF training, follow a
// job with a progress bar on stderr, list / show / cancel jobs.
#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/factorization/nnsf_options.h"
#include "client/commands.h"
#include "client/interrupt.h"
#include "client/train_watch.h"

namespace toonstyle::cli {
namespace {

constexpr char kTrainUsage[] =
    "usage: toonstyle train --dataset D --model M [flags]\n"
    "Starts NNSF training (a new version of model M) and follows it.\n"
    "  --mode M              paper | coupled | proximal | aligned (default: the\n"
    "                        project's best: aligned, transfer residual_moments,\n"
    "                        smooth 0.1)\n"
    "  --transfer T          codes (paper: U_src V_tgt) | residual | moments |\n"
    "                        residual_moments | angles | code_moments\n"
    "  --timing on|off       warp time by the characters' tempo\n"
    "  --smooth S            smooth codes over S seconds (Gaussian sigma)\n"
    "  --gamma G             proximity weight (mode proximal)\n"
    "  --rank K              code dimension k (default: server's, 16)\n"
    "  --alpha A             sparsity weight on V\n"
    "  --beta B              class term weight\n"
    "  --max-iter N          iterations of Algorithm 1\n"
    "  --tol T               relative decrease to stop\n"
    "  --step adaptive|lipschitz\n"
    "  --seed S              random seed\n"
    "  --init random|nndsvd\n"
    "  --detach              print the job id and return at once\n"
    "Ctrl-C stops watching (the job keeps running): `toonstyle jobs watch ID`.\n";

constexpr char kJobsUsage[] =
    "usage: toonstyle jobs <list|show ID|watch ID|cancel ID>\n";

}  // namespace

std::string JobStateName(v1::JobState s) {
  switch (s) {
    case v1::JOB_STATE_QUEUED: return "queued";
    case v1::JOB_STATE_RUNNING: return "running";
    case v1::JOB_STATE_SUCCEEDED: return "succeeded";
    case v1::JOB_STATE_FAILED: return "failed";
    case v1::JOB_STATE_CANCELLED: return "cancelled";
    default: return "unknown";
  }
}

std::string ProgressLine(const v1::Job& job, int width) {
  const int max_iter = std::max(1, job.max_iter());
  const double frac =
      std::clamp(static_cast<double>(job.iteration()) / max_iter, 0.0, 1.0);
  const int filled = static_cast<int>(std::lround(frac * width));
  std::string bar(filled, '#');
  bar.append(width - filled, '.');
  return absl::StrFormat("[%s] %-13s %d/%d objective %.6g", bar,
                         job.stage().empty() ? JobStateName(job.state())
                                             : job.stage(),
                         job.iteration(), job.max_iter(), job.objective());
}

void PrintJob(const v1::Job& j) {
  std::cout << j.id() << "  " << JobStateName(j.state()) << "  model "
            << j.model() << "  dataset " << j.dataset() << "  "
            << j.iteration() << "/" << j.max_iter() << "  objective "
            << j.objective();
  if (j.version() != 0) std::cout << "  version " << j.version();
  if (!j.message().empty()) std::cout << "  (" << j.message() << ")";
  std::cout << "\n";
}

absl::StatusOr<v1::Job> WatchWithProgress(ModelClient& model,
                                          const std::string& id,
                                          bool* detached) {
  *detached = false;
  CancelHandle handle;
  v1::Job last;
  absl::Status st;
  bool interrupted = false;
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  {
    InterruptWatcher watcher(&handle);
    st = model.WatchJob(
        id,
        [&](const v1::JobEvent& e) {
          const bool new_stage = e.job().stage() != last.stage();
          last = e.job();
          if (tty) {
            std::fprintf(stderr, "\r%s", ProgressLine(last, 30).c_str());
          } else if (new_stage || last.iteration() % 50 == 0) {
            // Not a terminal (a log, CI): one line per stage and every 50
            // iterations instead of a redrawn bar.
            std::fprintf(stderr, "%s\n", ProgressLine(last, 30).c_str());
          }
          std::fflush(stderr);
          return true;
        },
        &handle);
    interrupted = watcher.interrupted();
  }
  if (tty) std::fprintf(stderr, "\n");
  if (interrupted) {
    *detached = true;
    std::cerr << "detached; the job keeps running. Re-attach with: "
                 "toonstyle jobs watch "
              << id << "\n";
    return last;
  }
  if (!st.ok()) return st;
  // The stream ends when the job does; GetJob gives its final record.
  auto final_job = model.GetJob(id);
  if (!final_job.ok()) return final_job.status();
  return *final_job;
}

int RunTrain(const Endpoints& ep, const ArgList& raw) {
  ArgSpec spec;
  spec.value_flags = {"dataset", "model", "rank", "alpha", "beta", "max-iter",
                      "tol",     "step",  "seed", "init", "mode", "transfer",
                      "timing",  "smooth", "gamma"};
  spec.bool_flags = {"detach"};
  int code = 0;
  auto args = ParseOrExit("train", raw, spec, kTrainUsage, &code);
  if (!args) return code;
  if (!args->Get("dataset") || !args->Get("model") ||
      !args->positional().empty()) {
    return UsageError("train", absl::InvalidArgumentError(
                                   "needs --dataset and --model (and no "
                                   "positional arguments)"),
                      kTrainUsage);
  }
  auto request = TrainRequestFromArgs(*args);
  if (!request.ok()) return UsageError("train", request.status(), kTrainUsage);
  ModelClient model(ep.model, ep.timeout_s, ep.security);
  auto job = model.StartTraining(*request);
  if (!job.ok()) return Fail("train", job.status());
  std::cout << "job " << job->id() << " started (model " << job->model()
            << ", dataset " << job->dataset() << ")\n";
  if (args->Has("detach")) {
    std::cout << "follow it with: toonstyle jobs watch " << job->id() << "\n";
    return 0;
  }
  bool detached = false;
  auto final_job = WatchWithProgress(model, job->id(), &detached);
  if (!final_job.ok()) return Fail("train", final_job.status());
  if (detached) return 0;
  PrintJob(*final_job);
  return final_job->state() == v1::JOB_STATE_SUCCEEDED ? 0 : 1;
}

int RunJobs(const Endpoints& ep, const ArgList& raw) {
  int code = 0;
  auto args = ParseOrExit("jobs", raw, ArgSpec{}, kJobsUsage, &code);
  if (!args) return code;
  const auto& pos = args->positional();
  if (pos.empty()) {
    return UsageError("jobs", absl::InvalidArgumentError("needs a subcommand"),
                      kJobsUsage);
  }
  ModelClient model(ep.model, ep.timeout_s, ep.security);
  if (pos[0] == "list") {
    auto r = model.ListJobs();
    if (!r.ok()) return Fail("jobs list", r.status());
    if (r->jobs_size() == 0) std::cout << "no jobs\n";
    for (const auto& j : r->jobs()) PrintJob(j);
    return 0;
  }
  if (pos.size() != 2) {
    return UsageError("jobs", absl::InvalidArgumentError("needs a job ID"),
                      kJobsUsage);
  }
  const std::string& id = pos[1];
  if (pos[0] == "show") {
    auto j = model.GetJob(id);
    if (!j.ok()) return Fail("jobs show", j.status());
    PrintJob(*j);
    return 0;
  }
  if (pos[0] == "cancel") {
    auto j = model.CancelJob(id);
    if (!j.ok()) return Fail("jobs cancel", j.status());
    PrintJob(*j);
    return 0;
  }
  if (pos[0] == "watch") {
    bool detached = false;
    auto j = WatchWithProgress(model, id, &detached);
    if (!j.ok()) return Fail("jobs watch", j.status());
    if (!detached) PrintJob(*j);
    return 0;
  }
  return UsageError("jobs", absl::InvalidArgumentError("unknown subcommand '" +
                                                       pos[0] + "'"),
                    kJobsUsage);
}

}  // namespace toonstyle::cli

namespace toonstyle::cli {

absl::StatusOr<v1::TrainRequest> TrainRequestFromArgs(const Args& args) {
  v1::TrainRequest r;
  r.set_dataset(args.GetOr("dataset", ""));
  r.set_model(args.GetOr("model", ""));
  auto* o = r.mutable_options();
  // Empty mode = the server's default (the project's best translation).
  o->set_mode(args.GetOr("mode", ""));
  const std::string transfer = args.GetOr("transfer", "");
  bool known = transfer.empty();
  for (const char* t : nnsf::kTransfers) known = known || transfer == t;
  if (!known) {
    return absl::InvalidArgumentError("--transfer: one of " + absl::StrJoin(nnsf::kTransfers, ", ") +
                                      ", got '" + transfer + "'");
  }
  o->set_transfer(transfer);
  if (args.Has("timing")) {
    const std::string t = args.GetOr("timing", "");
    if (t != "on" && t != "off") {
      return absl::InvalidArgumentError("--timing: on or off, got '" + t + "'");
    }
    o->set_timing(t == "on");
  }
  if (args.Has("smooth")) {
    auto v = args.GetDouble("smooth", 0);
    if (!v.ok()) return v.status();
    o->set_smooth_seconds(*v);
  }
  if (args.Has("gamma")) {
    auto v = args.GetDouble("gamma", 0);
    if (!v.ok()) return v.status();
    o->set_gamma(*v);
  }
  auto rank = args.GetInt("rank", 0);
  auto max_iter = args.GetInt("max-iter", 0);
  auto seed = args.GetInt("seed", 0);
  for (const absl::Status& st : {rank.status(), max_iter.status(), seed.status()}) {
    if (!st.ok()) return st;
  }
  if (*rank < 0 || *max_iter < 0 || *seed < 0) {
    return absl::InvalidArgumentError(
        "--rank, --max-iter and --seed must be >= 0");
  }
  o->set_rank(static_cast<int>(*rank));
  o->set_max_iter(static_cast<int>(*max_iter));
  o->set_seed(static_cast<uint64_t>(*seed));
  // alpha, beta and tol are proto3 optional: set only when given, so the
  // server's defaults apply otherwise.
  if (args.Has("alpha")) {
    auto v = args.GetDouble("alpha", 0);
    if (!v.ok()) return v.status();
    o->set_alpha(*v);
  }
  if (args.Has("beta")) {
    auto v = args.GetDouble("beta", 0);
    if (!v.ok()) return v.status();
    o->set_beta(*v);
  }
  if (args.Has("tol")) {
    auto v = args.GetDouble("tol", 0);
    if (!v.ok()) return v.status();
    o->set_tol(*v);
  }
  const std::string step = args.GetOr("step", "");
  if (!step.empty() && step != "adaptive" && step != "lipschitz") {
    return absl::InvalidArgumentError("--step: adaptive or lipschitz, got '" +
                                      step + "'");
  }
  o->set_step_rule(step);
  const std::string init = args.GetOr("init", "");
  if (!init.empty() && init != "random" && init != "nndsvd") {
    return absl::InvalidArgumentError("--init: random or nndsvd, got '" +
                                      init + "'");
  }
  o->set_init(init);
  return r;
}

}  // namespace toonstyle::cli

// Pieces of `train` / `jobs` shared with `demo`: the TrainRequest from
// flags, the one-line progress bar, following a job until it ends.
//
// Thread-safety: call from the main thread (WatchWithProgress blocks SIGINT
// for its duration, see client/interrupt.h).
#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "client/args.h"
#include "client/clients.h"

namespace toonstyle::cli {

// --dataset, --model, --rank, --alpha, --beta, --max-iter, --tol, --step,
// --seed, --init -> request (unset numbers keep the server's defaults).
absl::StatusOr<v1::TrainRequest> TrainRequestFromArgs(const Args& args);

std::string JobStateName(v1::JobState s);

// "[#####.....] stage 12/200 objective 3.2" with a bar `width` wide.
std::string ProgressLine(const v1::Job& job, int width);

void PrintJob(const v1::Job& job);

// Watches the job with a progress bar on stderr until it ends, then returns
// its final record. Ctrl-C detaches: *detached = true and the last record.
absl::StatusOr<v1::Job> WatchWithProgress(ModelClient& model,
                                          const std::string& id,
                                          bool* detached);

}  // namespace toonstyle::cli

// Open outputs of the style-translation evaluation, for tools outside the
// project (NumPy: numpy.load reads every matrix):
//
//   ExportClips:        DIR/<clip>.npy (#frames by 34 template postures),
//                       DIR/<clip>.root.npy (#frames by 2), DIR/index.csv
//                       (name, style, content, fps), every loaded clip as
//                       unified with its style's full proportion;
//   TranslationExporter (the runner's sink, --export_translations): every
//                       translation of every method as
//                       DIR/<method>[_k<rank>]/<source>__<target style>[__<n>].npy
//                       (#frames by 34, template space) and .root.npy, plus
//                       DIR/index.csv: method, rank, file, source clip,
//                       source style, target style, content, held-out clip
//                       names (separated by '|'), fps, gate (1 = passed).
// Template space: pelvis-relative postures, y up, standing height 1
// (core/skeleton/unify.h); roots in the same unit, relative to frame 0.
//
// Thread-safety: TranslationExporter::Write serializes itself; Finish after
// the run.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/harness/dataset.h"
#include "core/harness/translation_eval.h"

namespace toonstyle::harness {

absl::Status ExportClips(const std::string& dir, const EvalDataset& data);

class TranslationExporter {
 public:
  // Creates dir (and fails if it cannot); data must outlive the exporter.
  static absl::StatusOr<std::unique_ptr<TranslationExporter>> Create(const std::string& dir,
                                                                     const EvalDataset& data);
  absl::Status Write(const TranslationRecord& record);
  // Writes index.csv (rows sorted, so the file does not depend on thread
  // timing); returns the number of translations.
  absl::StatusOr<int> Finish();

 private:
  TranslationExporter(std::string dir, const EvalDataset& data) : dir_(std::move(dir)), data_(data) {}
  std::string dir_;
  const EvalDataset& data_;
  std::mutex mu_;
  std::vector<std::string> rows_;
};

}  // namespace toonstyle::harness

// Internal to toonstyle::eval: the bookkeeping every TranslationMethod
// shares (label ranges, the trained flag, input checks, the Train template).
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"
#include "core/harness/rivals.h"

namespace toonstyle::harness::internal {

// Shared bookkeeping: label ranges, the trained flag and input checks.
class RivalBase : public TranslationMethod {
 protected:
  absl::Status CheckTraining(const std::vector<LabeledClip>& clips,
                             int num_styles, int num_contents) const {
    if (num_styles < 1 || num_contents < 1) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: need num_styles >= 1 and num_contents >= 1, got %d and %d",
          name(), num_styles, num_contents));
    }
    if (clips.empty()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s: no training clips", name()));
    }
    for (size_t i = 0; i < clips.size(); ++i) {
      absl::Status s = ValidateLabeledClip(
          clips[i], num_styles, num_contents,
          absl::StrFormat("%s: training clip %d", name(), i));
      if (!s.ok()) return s;
    }
    return absl::OkStatus();
  }

  absl::Status CheckSource(const LabeledClip& source, int target_style) const {
    if (!trained_) {
      return absl::FailedPreconditionError(
          absl::StrFormat("%s: Translate called before a successful Train",
                          name()));
    }
    if (target_style < 0 || target_style >= num_styles_) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s: target style %d out of range [0, %d)", name(),
                          target_style, num_styles_));
    }
    return ValidateLabeledClip(source, num_styles_, num_contents_,
                               name() + ": source clip");
  }

  // Every rival trains the same way: options, then the clips, then its own
  // fit; only a fully successful Train leaves the method usable.
  absl::Status Train(const std::vector<LabeledClip>& clips, int num_styles,
                     int num_contents) final {
    trained_ = false;
    if (absl::Status s = CheckOptions(); !s.ok()) return s;
    if (absl::Status s = CheckTraining(clips, num_styles, num_contents); !s.ok()) {
      return s;
    }
    if (absl::Status s = Fit(clips, num_styles, num_contents); !s.ok()) return s;
    SetTrained(num_styles, num_contents);
    return absl::OkStatus();
  }
  virtual absl::Status CheckOptions() const { return absl::OkStatus(); }
  // Called with validated clips.
  virtual absl::Status Fit(const std::vector<LabeledClip>& clips, int num_styles,
                           int num_contents) = 0;

  void SetTrained(int num_styles, int num_contents) {
    num_styles_ = num_styles;
    num_contents_ = num_contents;
    trained_ = true;
  }

  int num_styles_ = 0;
  int num_contents_ = 0;
  bool trained_ = false;
};


}  // namespace toonstyle::harness::internal

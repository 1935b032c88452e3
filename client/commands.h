// The `toonstyle` client's commands, one Run* per command group; each
// parses its own flags (client/args.h), prints usage on --help, calls the
// services through client/clients.h and returns the process exit code
// (0 success, 1 failure, 2 usage error). README.md documents every command.
//
// Thread-safety: commands run on the main thread, one per process.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/args.h"
#include "client/clients.h"
#include "toonstyle/v1/common.pb.h"
#include "toonstyle/v1/extractor.pb.h"

namespace toonstyle::cli {

using ArgList = std::vector<std::string>;

int RunImport(const Endpoints& ep, const ArgList& args);
int RunExtract(const Endpoints& ep, const ArgList& args);
int RunDataset(const Endpoints& ep, const ArgList& args);
int RunTrain(const Endpoints& ep, const ArgList& args);
int RunJobs(const Endpoints& ep, const ArgList& args);
int RunModels(const Endpoints& ep, const ArgList& args);
int RunTranslate(const Endpoints& ep, const ArgList& args);
int RunEncode(const Endpoints& ep, const ArgList& args);
int RunRender(const Endpoints& ep, const ArgList& args);
int RunCharacter(const Endpoints& ep, const ArgList& args);
int RunDemo(const Endpoints& ep, const ArgList& args);

// --- Helpers shared by the commands (common.cc). ---

// Prints "toonstyle <command>: <message>" to stderr; returns 1.
int Fail(const std::string& command, const absl::Status& status);
// Prints the error and the usage text to stderr; returns 2.
int UsageError(const std::string& command, const absl::Status& status,
               const std::string& usage);
// Parses args; on --help prints usage and sets *exit_code = 0; on error
// prints it and sets *exit_code = 2. Returns nullopt in both cases.
std::optional<Args> ParseOrExit(const std::string& command, const ArgList& args,
                                const ArgSpec& spec, const std::string& usage,
                                int* exit_code);

absl::StatusOr<std::string> ReadFileBytes(const std::string& path);
// Writes atomically (tmp + rename); creates the parent directory.
absl::Status WriteFileBytes(const std::string& path, const std::string& bytes);

// A sequence file (.json or .csv) as a message, validated.
absl::StatusOr<v1::SkeletonSequence> LoadSequenceProto(const std::string& path);
// Writes a message as sequence JSON (or CSV by extension).
absl::Status SaveSequenceProto(const std::string& path,
                               const v1::SkeletonSequence& seq);

// Options of `import` that shape an ImportMotionRequest.
struct ImportFlags {
  v1::MotionFormat format = v1::MOTION_FORMAT_UNSPECIFIED;
  std::string character;
  std::string motion_class;
  double azimuth_deg = 0;
  double elevation_deg = 0;
  std::vector<std::pair<std::string, std::string>> joint_map;
  double min_confidence = 0;
};
// Reads the import flags (--format, --character, --class, --azimuth,
// --elevation, --map kp=joint, --min-confidence) from parsed args.
absl::StatusOr<ImportFlags> ImportFlagsFromArgs(const Args& args);
// The flag names ImportFlagsFromArgs reads.
void AddImportFlags(ArgSpec* spec);
// Reads `path` and imports it through the extractor.
absl::StatusOr<v1::ImportMotionResponse> ImportFile(ExtractorClient& extractor,
                                                    const std::string& path,
                                                    const ImportFlags& flags);

// "walk.bvh" -> MOTION_FORMAT_* for --format names bvh|coco|openpose|json|
// csv|char_cfg; InvalidArgument otherwise.
absl::StatusOr<v1::MotionFormat> ParseFormatName(const std::string& name);

}  // namespace toonstyle::cli

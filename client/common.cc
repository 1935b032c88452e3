#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "client/commands.h"
#include "core/skeleton/sequence_io.h"
#include "services/common/convert.h"

namespace toonstyle::cli {

int Fail(const std::string& command, const absl::Status& status) {
  std::cerr << "toonstyle " << command << ": " << status.message() << "\n";
  return 1;
}

int UsageError(const std::string& command, const absl::Status& status,
               const std::string& usage) {
  std::cerr << "toonstyle " << command << ": " << status.message() << "\n\n"
            << usage;
  return 2;
}

std::optional<Args> ParseOrExit(const std::string& command, const ArgList& args,
                                const ArgSpec& spec, const std::string& usage,
                                int* exit_code) {
  auto parsed = Args::Parse(args, spec);
  if (!parsed.ok()) {
    *exit_code = UsageError(command, parsed.status(), usage);
    return std::nullopt;
  }
  if (parsed->help()) {
    std::cout << usage;
    *exit_code = 0;
    return std::nullopt;
  }
  return std::move(*parsed);
}

absl::StatusOr<std::string> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open '", path, "'"));
  std::ostringstream buf;
  buf << in.rdbuf();
  if (in.bad()) return absl::DataLossError(absl::StrCat("cannot read '", path, "'"));
  return buf.str();
}

absl::Status WriteFileBytes(const std::string& path, const std::string& bytes) {
  std::error_code ec;
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      return absl::PermissionDeniedError(
          absl::StrCat("cannot write '", path, "'"));
    }
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out.flush()) {
      return absl::DataLossError(absl::StrCat("cannot write '", path, "'"));
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) return absl::InternalError(absl::StrCat("cannot rename to '", path, "'"));
  return absl::OkStatus();
}

absl::StatusOr<v1::SkeletonSequence> LoadSequenceProto(const std::string& path) {
  auto seq = ReadSequenceFile(path);
  if (!seq.ok()) return seq.status();
  return service::ToProto(*seq);
}

absl::Status SaveSequenceProto(const std::string& path,
                               const v1::SkeletonSequence& proto) {
  auto seq = service::FromProto(proto, path);
  if (!seq.ok()) return seq.status();
  return WriteSequenceFile(path, *seq);
}

absl::StatusOr<v1::MotionFormat> ParseFormatName(const std::string& name) {
  if (name == "bvh") return v1::MOTION_FORMAT_BVH;
  if (name == "coco") return v1::MOTION_FORMAT_COCO;
  if (name == "openpose") return v1::MOTION_FORMAT_OPENPOSE;
  if (name == "json") return v1::MOTION_FORMAT_SEQUENCE_JSON;
  if (name == "csv") return v1::MOTION_FORMAT_SEQUENCE_CSV;
  if (name == "char_cfg") return v1::MOTION_FORMAT_CHAR_CFG;
  return absl::InvalidArgumentError(absl::StrCat(
      "--format: unknown format '", name,
      "' (bvh, coco, openpose, json, csv, char_cfg)"));
}

void AddImportFlags(ArgSpec* spec) {
  for (const char* f : {"format", "character", "class", "azimuth", "elevation",
                        "map", "min-confidence"}) {
    spec->value_flags.insert(f);
  }
}

absl::StatusOr<ImportFlags> ImportFlagsFromArgs(const Args& args) {
  ImportFlags out;
  if (auto f = args.Get("format")) {
    auto format = ParseFormatName(*f);
    if (!format.ok()) return format.status();
    out.format = *format;
  }
  out.character = args.GetOr("character", "");
  out.motion_class = args.GetOr("class", "");
  auto az = args.GetDouble("azimuth", 0);
  if (!az.ok()) return az.status();
  auto el = args.GetDouble("elevation", 0);
  if (!el.ok()) return el.status();
  auto mc = args.GetDouble("min-confidence", 0);
  if (!mc.ok()) return mc.status();
  out.azimuth_deg = *az;
  out.elevation_deg = *el;
  out.min_confidence = *mc;
  for (const auto& m : args.GetAll("map")) {
    const size_t eq = m.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == m.size()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--map: '", m, "' is not of the form keypoint=BvhJoint"));
    }
    out.joint_map.emplace_back(m.substr(0, eq), m.substr(eq + 1));
  }
  return out;
}

absl::StatusOr<v1::ImportMotionResponse> ImportFile(ExtractorClient& extractor,
                                                    const std::string& path,
                                                    const ImportFlags& flags) {
  auto bytes = ReadFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  v1::ImportMotionRequest request;
  request.set_format(flags.format);
  request.set_content(std::move(*bytes));
  request.set_file_name(std::filesystem::path(path).filename().string());
  request.set_character(flags.character);
  request.set_motion_class(flags.motion_class);
  request.mutable_camera()->set_azimuth_deg(flags.azimuth_deg);
  request.mutable_camera()->set_elevation_deg(flags.elevation_deg);
  for (const auto& [k, v] : flags.joint_map) {
    (*request.mutable_joint_map())[k] = v;
  }
  request.set_min_confidence(flags.min_confidence);
  auto response = extractor.ImportMotion(request);
  if (!response.ok()) {
    return absl::Status(response.status().code(),
                        absl::StrCat(path, ": ", response.status().message()));
  }
  return response;
}

}  // namespace toonstyle::cli

// toonstyle: the command-line client of the three services.
//
//   toonstyle [--extractor ADDR] [--model ADDR] [--renderer ADDR]
//             [--timeout SECONDS] [--tls_ca FILE [--tls_cert FILE --tls_key FILE]
//             [--tls_server_name NAME]] COMMAND [args...]
//
// Service flags go before the command (after it, --model names a model).
// Addresses default to $TOONSTYLE_EXTRACTOR / $TOONSTYLE_MODEL /
// $TOONSTYLE_RENDERER, else 127.0.0.1:50051 / 50052 / 50053.
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "client/commands.h"

namespace {

constexpr char kUsage[] =
    "usage: toonstyle [--extractor ADDR] [--model ADDR] [--renderer ADDR]\n"
    "                 [--timeout SECONDS] [--tls_ca FILE [--tls_cert FILE --tls_key FILE]\n"
    "                 [--tls_server_name NAME]] COMMAND [args...]\n"
    "commands (each has --help):\n"
    "  import FILE -o OUT.json      import a motion file via the extractor\n"
    "  extract CLIP --annotations A.json -o OUT.json  track a cartoon clip\n"
    "  dataset create|add|list|show|delete\n"
    "  train --dataset D --model M  train an NNSF model, with progress\n"
    "  jobs list|show|watch|cancel\n"
    "  models list|show\n"
    "  translate                    re-style a clip into another character\n"
    "  encode                       a clip's NNSF codes as CSV\n"
    "  render FILE... -o OUT        skeleton video / PNG frames, side by side\n"
    "  character put|list|show|delete  characters stored in the renderer\n"
    "  demo [--out DIR]             the whole pipeline on the sample library\n"
    "service addresses: env TOONSTYLE_EXTRACTOR, TOONSTYLE_MODEL,\n"
    "TOONSTYLE_RENDERER; defaults 127.0.0.1:50051, :50052, :50053.\n"
    "TLS (services started with --tls_cert): --tls_ca FILE is the PEM CA that\n"
    "signed the services' certificates (env TOONSTYLE_TLS_CA); --tls_cert and\n"
    "--tls_key add a client certificate (mTLS, services with --tls_client_ca);\n"
    "--tls_server_name NAME is the name to check instead of the address's host.\n"
    "Without --tls_ca the channels are plaintext.\n";

std::string EnvOr(const char* name, const std::string& def) {
  const char* v = std::getenv(name);
  return (v != nullptr && *v != '\0') ? std::string(v) : def;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace toonstyle::cli;
  Endpoints ep;
  ep.extractor = EnvOr("TOONSTYLE_EXTRACTOR", ep.extractor);
  ep.model = EnvOr("TOONSTYLE_MODEL", ep.model);
  ep.renderer = EnvOr("TOONSTYLE_RENDERER", ep.renderer);
  std::string tls_ca = EnvOr("TOONSTYLE_TLS_CA", ""), tls_cert, tls_key, tls_server_name;
  std::vector<std::string> args(argv + 1, argv + argc);
  size_t i = 0;
  for (; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    }
    if (a.rfind("--", 0) != 0) break;
    std::string name = a.substr(2), value;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else if (i + 1 < args.size()) {
      value = args[++i];
    } else {
      std::cerr << "toonstyle: flag --" << name << " needs a value\n";
      return 2;
    }
    if (name == "extractor") {
      ep.extractor = value;
    } else if (name == "model") {
      ep.model = value;
    } else if (name == "renderer") {
      ep.renderer = value;
    } else if (name == "tls_ca") {
      tls_ca = value;
    } else if (name == "tls_cert") {
      tls_cert = value;
    } else if (name == "tls_key") {
      tls_key = value;
    } else if (name == "tls_server_name") {
      tls_server_name = value;
    } else if (name == "timeout") {
      char* end = nullptr;
      ep.timeout_s = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !(ep.timeout_s > 0)) {
        std::cerr << "toonstyle: --timeout: '" << value
                  << "' is not a positive number of seconds\n";
        return 2;
      }
    } else {
      std::cerr << "toonstyle: unknown flag --" << name << "\n\n" << kUsage;
      return 2;
    }
  }
  auto security = LoadChannelSecurity(tls_ca, tls_cert, tls_key, tls_server_name);
  if (!security.ok()) {
    std::cerr << "toonstyle: " << security.status().message() << "\n";
    return 2;
  }
  ep.security = *std::move(security);
  if (i >= args.size()) {
    std::cerr << "toonstyle: no command given\n\n" << kUsage;
    return 2;
  }
  const std::string command = args[i];
  const ArgList rest(args.begin() + static_cast<long>(i) + 1, args.end());
  static const std::map<std::string, int (*)(const Endpoints&, const ArgList&)>
      kCommands = {{"import", RunImport},       {"extract", RunExtract},       {"dataset", RunDataset},
                   {"train", RunTrain},         {"jobs", RunJobs},
                   {"models", RunModels},       {"translate", RunTranslate},
                   {"encode", RunEncode},       {"render", RunRender},
                   {"character", RunCharacter},
                   {"demo", RunDemo}};
  auto it = kCommands.find(command);
  if (it == kCommands.end()) {
    std::cerr << "toonstyle: unknown command '" << command << "'\n\n" << kUsage;
    return 2;
  }
  return it->second(ep, rest);
}

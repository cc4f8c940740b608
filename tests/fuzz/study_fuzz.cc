// Study documents as POST /api/studies reads them: ParseJsonLimited, then DecodeStudy (the
// base as a scenario or a preset, the design, the parameters, then ValidateStudy over every
// expanded sample, at most kMaxSamples of them here so that one input stays fast). Presets are
// the scenario presets of data/presets. Properties: every issue names a JSON pointer and says
// something, a sample's issue names its field; a study that decodes without issues encodes to a
// document that decodes again without issues to the same document, and its text parses again.
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "server/json/scenario_json.h"
#include "server/json/study_json.h"
#include "tests/fuzz/fuzz_check.h"

namespace nonholo::fuzz {
namespace {

constexpr std::uint64_t kMaxSamples = 256;

/// The scenario presets, read once.
const std::map<std::string, nlohmann::json>& Presets() {
  static const std::map<std::string, nlohmann::json> presets = [] {
    std::map<std::string, nlohmann::json> out;
    for (const auto& entry :
         std::filesystem::directory_iterator(NONHOLO_SOURCE_DIR "/data/presets")) {
      if (entry.path().extension() != ".json") continue;
      std::ifstream in(entry.path());
      std::stringstream text;
      text << in.rdbuf();
      out[entry.path().stem().string()] = nlohmann::json::parse(text.str());
    }
    return out;
  }();
  return presets;
}

std::optional<nlohmann::json> FindPreset(const std::string& name) {
  const auto it = Presets().find(name);
  return it == Presets().end() ? std::nullopt : std::optional<nlohmann::json>(it->second);
}

void CheckIssues(const std::vector<StudyIssue>& issues) {
  for (const StudyIssue& issue : issues) {
    Require(issue.pointer.empty() || issue.pointer.front() == '/', "an issue's pointer is /...");
    Require(!issue.message.empty(), "an issue says what is wrong");
    Require(!issue.sample || (!issue.field.empty() && issue.field.front() == '/'),
            "a sample's issue names its field");
  }
}

}  // namespace
}  // namespace nonholo::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace nonholo;
  using fuzz::Require;
  const ParseResult parsed = ParseJsonLimited(fuzz::Text(data, size), 32);
  if (!parsed.value) return 0;  // the scenario target checks the parser
  const StudyLimits limits{fuzz::kMaxSamples};
  const StudyDecodeResult decoded = DecodeStudy(*parsed.value, fuzz::FindPreset, limits);
  fuzz::CheckIssues(decoded.issues);
  if (!decoded.issues.empty()) return 0;

  const nlohmann::json encoded = EncodeStudy(decoded.study);
  const StudyDecodeResult again = DecodeStudy(encoded, fuzz::FindPreset, limits);
  fuzz::CheckIssues(again.issues);
  Require(again.issues.empty(), "the encoded form of a valid study is valid");
  Require(EncodeStudy(again.study) == encoded, "decode(encode(s)) == s");
  const ParseResult stored = ParseJsonLimited(encoded.dump(), 32);
  Require(stored.value && *stored.value == encoded, "the stored text parses to the same document");
  return 0;
}

// Scenario documents as POST /api/runs reads them: ParseJsonLimited (depth 32, duplicate keys,
// numbers out of range), DecodeScenario (types, unknown fields, then the engine's Validate).
// Properties: every issue names a JSON pointer and says something; a scenario that decodes
// without issues encodes to a document that decodes again without issues to the same scenario
// (what the server stores is what it accepted), and that document's text parses again.
#include <string>

#include "server/json/scenario_json.h"
#include "tests/fuzz/fuzz_check.h"

namespace nonholo::fuzz {
namespace {

void CheckIssues(const std::vector<ScenarioIssue>& issues) {
  for (const ScenarioIssue& issue : issues) {
    Require(issue.pointer.empty() || issue.pointer.front() == '/', "an issue's pointer is /...");
    Require(!issue.message.empty(), "an issue says what is wrong");
  }
}

}  // namespace
}  // namespace nonholo::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace nonholo;
  using fuzz::Require;
  const ParseResult parsed = ParseJsonLimited(fuzz::Text(data, size), 32);
  if (!parsed.value) {
    Require(!parsed.error.empty(), "a parse error says what is wrong");
    Require(parsed.position <= size + 1, "a syntax error lies at most one past the input");
    Require(parsed.position >= 1 || !parsed.pointer.empty(),
            "an error has a position or a pointer");
    return 0;
  }
  const DecodeResult decoded = DecodeScenario(*parsed.value);
  fuzz::CheckIssues(decoded.issues);
  if (!decoded.issues.empty()) return 0;

  const nlohmann::json encoded = EncodeScenario(decoded.scenario);
  const DecodeResult again = DecodeScenario(encoded);
  fuzz::CheckIssues(again.issues);
  Require(again.issues.empty(), "the encoded form of a valid scenario is valid");
  Require(EncodeScenario(again.scenario) == encoded, "decode(encode(s)) == s");
  const ParseResult stored = ParseJsonLimited(encoded.dump(), 32);
  Require(stored.value && *stored.value == encoded, "the stored text parses to the same document");
  return 0;
}

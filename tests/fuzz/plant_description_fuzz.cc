// Plant descriptions as data/plants files and inline models are read: ParseJsonLimited, then
// DecodePlantDescription (types, unknown fields, sizes, names, bounds), then the compiler
// (parser, symbolic derivatives, tape) and the load-time checks of SPEC 9.3. Properties: every
// issue names a JSON pointer below the description's and says something; a description that
// decodes without issues encodes to a document that decodes to the same description; compiling
// it either succeeds or throws DescriptionError with issues (never anything else), and a compiled
// model's checks report only issues with messages.
#include <string>

#include "engine/plants/plant_checks.h"
#include "server/json/plant_json.h"
#include "server/json/scenario_json.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace nonholo;
  using fuzz::Require;
  const ParseResult parsed = ParseJsonLimited(fuzz::Text(data, size), 32);
  if (!parsed.value) return 0;
  const PlantDecodeResult decoded = DecodePlantDescription(*parsed.value, "/plant/model");
  for (const ScenarioIssue& issue : decoded.issues) {
    Require(issue.pointer.rfind("/plant/model", 0) == 0, "an issue lies in the description");
    Require(!issue.message.empty(), "an issue says what is wrong");
  }
  if (!decoded.issues.empty()) return 0;

  const nlohmann::json encoded = EncodePlantDescription(decoded.description);
  const PlantDecodeResult again = DecodePlantDescription(encoded, "");
  Require(again.issues.empty(), "the encoded form of a valid description is valid");
  Require(EncodePlantDescription(again.description) == encoded, "decode(encode(d)) == d");

  std::shared_ptr<const DescribedModel> model;
  try {
    model = DescribedModel::Compile(decoded.description);
  } catch (const DescriptionError& e) {
    Require(!e.issues().empty(), "a refused description says why");
    for (const auto& issue : e.issues()) Require(!issue.message.empty(), "an issue says something");
    return 0;
  }
  const PlantCheckReport report =
      CheckDescribedPlant(DescribedPlant::True(model), Vec::Zero(model->n()));
  for (const auto& issue : report.issues) Require(!issue.message.empty(), "a check says why");
  return 0;
}

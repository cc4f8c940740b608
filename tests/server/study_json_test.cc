// The study document codec: resolution of the base (scenario or preset), defaults, round trips,
// and a precise issue (JSON pointer into the study document, what is allowed) for each bad field.
#include "server/json/study_json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "server/json/preset_files.h"
#include "server/json/scenario_json.h"

namespace nonholo {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

const PresetFiles kPresets(std::string(NONHOLO_SOURCE_DIR) + "/data/presets");
const PresetLookup kLookup = [](const std::string& name) { return kPresets.Find(name); };

/// A valid grid study over the paper preset, changed by `edit`.
json Doc(const std::function<void(json&)>& edit = {}) {
  json doc = {
      {"name", "mismatch"},
      {"base", {{"preset", "paper-cdc2022"}}},
      {"design", {{"type", "grid"}}},
      {"parameters",
       {{{"pointer", "/nominal/R"}, {"relative_to", "/plant/R"}, {"linspace", {0.7, 1.3, 3}}},
        {{"pointer", "/plant/m"}, {"values", {2.5, 3.5}}}}}};
  if (edit) edit(doc);
  return doc;
}

StudyDecodeResult Decode(const json& doc, std::uint64_t max_samples = 100000) {
  return DecodeStudy(doc, kLookup, StudyLimits{max_samples});
}

/// The only issue of `doc`, which must be at `pointer` and contain `words`.
StudyIssue OnlyIssue(const json& doc, const std::string& pointer, const std::string& words,
                     std::uint64_t max_samples = 100000) {
  const StudyDecodeResult r = Decode(doc, max_samples);
  EXPECT_EQ(r.issues.size(), 1u) << doc.dump();
  if (r.issues.empty()) return {};
  EXPECT_EQ(r.issues[0].pointer, pointer) << r.issues[0].message;
  EXPECT_THAT(r.issues[0].message, HasSubstr(words));
  return r.issues[0];
}

TEST(StudyJson, ThePresetBaseResolvesToTheFullScenario) {
  const StudyDecodeResult r = Decode(Doc());
  ASSERT_TRUE(r.issues.empty()) << r.issues[0].pointer << ": " << r.issues[0].message;
  const DecodeResult paper = DecodeScenario(*kPresets.Find("paper-cdc2022"));
  EXPECT_EQ(EncodeScenario(r.study.base), EncodeScenario(paper.scenario));
  const json resolved = EncodeStudy(r.study);
  EXPECT_EQ(resolved["base"], EncodeScenario(paper.scenario));
  EXPECT_EQ(resolved["base"]["controllers"].size(), 2u);
  EXPECT_EQ(
      resolved["parameters"][0],
      json({{"pointer", "/nominal/R"}, {"relative_to", "/plant/R"}, {"linspace", {0.7, 1.3, 3}}}));
  EXPECT_FALSE(resolved["parameters"][1].contains("relative_to"));
}

TEST(StudyJson, DefaultsAreAppliedAndTheResolvedDocumentRoundTrips) {
  json doc = Doc([](json& d) {
    d.erase("design");
    d.erase("name");
  });
  StudyDecodeResult r = Decode(doc);
  ASSERT_TRUE(r.issues.empty());
  EXPECT_EQ(r.study.design.type, "grid");
  json resolved = EncodeStudy(r.study);
  EXPECT_EQ(resolved["design"], json({{"type", "grid"}}));
  EXPECT_EQ(resolved["name"], "unnamed");
  EXPECT_EQ(resolved["description"], "");

  json random = Doc([](json& d) {
    d["design"] = {{"type", "latin_hypercube"}, {"samples", 20}};
    d["parameters"][1] = {
        {"pointer", "/plant/Ic"},
        {"distribution",
         {{"type", "normal"}, {"mean", 5.625}, {"sd", 0.5}, {"min", 4}, {"max", 7}}}};
  });
  r = Decode(random);
  ASSERT_TRUE(r.issues.empty()) << r.issues[0].pointer << ": " << r.issues[0].message;
  resolved = EncodeStudy(r.study);
  EXPECT_EQ(resolved["design"], json({{"type", "latin_hypercube"}, {"samples", 20}, {"seed", 0}}));
  EXPECT_EQ(resolved["parameters"][1]["distribution"],
            json({{"type", "normal"}, {"mean", 5.625}, {"sd", 0.5}, {"min", 4}, {"max", 7}}));
  // The resolved document reads back as the same study, with the same canonical text.
  const StudyDecodeResult again = Decode(resolved);
  ASSERT_TRUE(again.issues.empty());
  EXPECT_EQ(EncodeStudy(again.study).dump(), resolved.dump());
}

TEST(StudyJson, EveryDesignOfTheEngineHasItsFields) {
  for (const std::string& type : DesignTypes()) {
    json doc = Doc([&](json& d) {
      d["design"] = {{"type", type}};
      if (type == "optimize") {
        d["design"] = {{"type", type},
                       {"algorithm", "sbplx"},
                       {"evaluations", 20},
                       {"seed", 3},
                       {"objective",
                        {{{"metric", "e_q.table_norm"}, {"weight", 1.0}},
                         {{"metric", "tau.table_norm"}, {"weight", 0.1}}}},
                       {"aggregate", "p90"},
                       {"inner", "latin_hypercube"},
                       {"inner_samples", 4},
                       {"inner_seed", 5},
                       {"validation_samples", 50},
                       {"validation_seed", 6}};
        d["parameters"][0] = {
            {"pointer", "/controllers/0/K/0"}, {"min", 1}, {"max", 100}, {"scale", "log"}};
        d["parameters"][1] = {{"pointer", "/plant/m"},
                              {"distribution", {{"type", "uniform"}, {"min", 2}, {"max", 4}}}};
        d["parameters"][2] = {
            {"pointer", "/controllers/1/k/0"}, {"min", 0.1}, {"max", 2}, {"scale", "linear"}};
      } else if (type != "grid") {
        d["design"]["samples"] = 4;
        d["design"]["seed"] = 7;
        d["parameters"][1] = {{"pointer", "/plant/m"},
                              {"distribution", {{"type", "uniform"}, {"min", 2}, {"max", 4}}}};
      }
    });
    const StudyDecodeResult r = Decode(doc);
    ASSERT_TRUE(r.issues.empty()) << type << ": " << r.issues[0].message;
    EXPECT_EQ(EncodeStudy(r.study)["design"], doc["design"]);
  }
}

TEST(StudyJson, OptimizeDocumentsNameEachBadFieldByItsPointer) {
  const auto tuning = [](const std::function<void(json&)>& edit) {
    return Doc([&](json& d) {
      d["design"] = {{"type", "optimize"},
                     {"algorithm", "bobyqa"},
                     {"evaluations", 10},
                     {"objective", {{{"metric", "e_q.table_norm"}}}}};
      d["parameters"] = {{{"pointer", "/controllers/0/K/0"}, {"min", 1}, {"max", 100}},
                         {{"pointer", "/controllers/1/k/0"}, {"min", 0.1}, {"max", 2}}};
      edit(d);
    });
  };
  EXPECT_TRUE(Decode(tuning([](json&) {})).issues.empty());
  OnlyIssue(tuning([](json& d) { d["design"]["algorithm"] = "simplex"; }), "/design/algorithm",
            "unknown algorithm 'simplex'; allowed: bobyqa, sbplx");
  OnlyIssue(tuning([](json& d) { d["parameters"][0]["min"] = 100; }), "/parameters/0/min",
            "must be < max");
  OnlyIssue(tuning([](json& d) {
              d["parameters"][1]["scale"] = "log";
              d["parameters"][1]["min"] = 0;
            }),
            "/parameters/1/min", "log scale");
  OnlyIssue(tuning([](json& d) { d["parameters"][1]["scale"] = "cubic"; }), "/parameters/1/scale",
            "allowed: linear, log");
  OnlyIssue(tuning([](json& d) {
              d["parameters"][2] = {{"pointer", "/plant/m"}, {"min", 1}, {"max", 5}};
            }),
            "/parameters/2/pointer", "only controller fields");
  OnlyIssue(tuning([](json& d) { d["parameters"][0].erase("max"); }), "/parameters/0/max",
            "both min and max");
  OnlyIssue(tuning([](json& d) { d["design"]["objective"][0]["metric"] = "speed"; }),
            "/design/objective/0/metric", "unknown metric 'speed'");
  OnlyIssue(tuning([](json& d) { d["design"].erase("evaluations"); }), "/design/evaluations",
            "required field is missing");
}

TEST(StudyJson, TheAlgorithmIsOptionalBobyqaAsTheReadmeSays) {
  const StudyDecodeResult r = Decode(Doc([](json& d) {
    d["design"] = {
        {"type", "optimize"}, {"evaluations", 10}, {"objective", {{{"metric", "e_q.table_norm"}}}}};
    d["parameters"] = {{{"pointer", "/controllers/0/K/0"}, {"min", 1}, {"max", 100}},
                       {{"pointer", "/controllers/1/k/0"}, {"min", 0.1}, {"max", 2}}};
  }));
  ASSERT_TRUE(r.issues.empty()) << r.issues[0].pointer << ": " << r.issues[0].message;
  EXPECT_EQ(r.study.design.optimize.algorithm, "bobyqa");
}

TEST(StudyJson, EveryErrorOfADocumentAtOnce) {
  // A field that cannot be read (an unknown key) and one that reads but does not validate (a
  // count over the limit): both, where only the first was reported.
  const StudyDecodeResult r = Decode(Doc([](json& d) {
    d["colour"] = "red";
    d["parameters"][0]["linspace"] = {0.7, 1.3, 200000};
  }));
  ASSERT_EQ(r.issues.size(), 2u);
  EXPECT_EQ(r.issues[0].pointer, "/colour");
  EXPECT_EQ(r.issues[1].pointer, "/parameters/0/linspace/2");
  // A parameter that could not be read is not checked again: one error, not two.
  OnlyIssue(Doc([](json& d) {
              d["parameters"][0]["linspace"] = {0.7, "x", 3};
            }),
            "/parameters/0/linspace/1", "number");
}

TEST(StudyJson, ACountsRangeIsTheOneEnforced) {
  // The reader said "from 0 to 9007199254740991", then validation "[1, 100000]".
  OnlyIssue(Doc([](json& d) {
              d["parameters"][0]["linspace"] = {0.7, 1.3, 0};
            }),
            "/parameters/0/linspace/2", "must be a whole number >= 1 (got 0)");
  OnlyIssue(Doc([](json& d) {
              d["parameters"][0]["linspace"] = {0.7, 1.3, 200000};
            }),
            "/parameters/0/linspace/2", "the count must be in [1, 100000] (got 200000)");
}

TEST(StudyJson, EachBadFieldIsNamedByItsPointer) {
  OnlyIssue(Doc([](json& d) { d["colour"] = "red"; }), "/colour",
            "unknown field 'colour'; allowed: name, description, base, design, parameters");
  OnlyIssue(Doc([](json& d) { d.erase("base"); }), "/base", "required field is missing");
  OnlyIssue(Doc([](json& d) { d["base"] = 3; }), "/base",
            "must be a scenario document or {\"preset\": NAME} (got number)");
  OnlyIssue(Doc([](json& d) { d["base"]["preset"] = "nope"; }), "/base/preset",
            "no scenario preset named 'nope'");
  OnlyIssue(Doc([](json& d) {
              d["base"]["plant"] = {{"type", "wmr"}};
            }),
            "/base/plant", "unknown field 'plant' beside \"preset\"");
  OnlyIssue(Doc([](json& d) {
              d["base"] = *kPresets.Find("paper-cdc2022");
              d["base"]["plant"]["m"] = -1;
            }),
            "/base/plant/m", "");
  OnlyIssue(Doc([](json& d) { d["design"]["type"] = "bayesian"; }), "/design/type",
            "unknown design 'bayesian'; allowed: grid, monte_carlo, latin_hypercube, sobol");
  OnlyIssue(Doc([](json& d) { d["design"]["samples"] = 10; }), "/design/samples",
            "unknown field 'samples' for design 'grid'");
  OnlyIssue(Doc([](json& d) {
              d["design"] = {{"type", "sobol"}};
            }),
            "/design/samples", "required field is missing");
  OnlyIssue(Doc([](json& d) {
              d["design"] = {{"type", "sobol"}, {"samples", 2.5}};
            }),
            "/design/samples", "must be a whole number");
  OnlyIssue(Doc([](json& d) {
              d["design"] = {{"type", "sobol"}, {"samples", 4}, {"seed", -1}};
            }),
            "/design/seed", "must be a whole number from 0 to 9007199254740991");
  OnlyIssue(Doc([](json& d) { d.erase("parameters"); }), "/parameters",
            "required field is missing");
  OnlyIssue(Doc([](json& d) { d["parameters"] = json::array(); }), "/parameters",
            "at least one parameter");
  OnlyIssue(Doc([](json& d) { d["parameters"] = json::array({1}); }), "/parameters/0",
            "must be an object");
  OnlyIssue(Doc([](json& d) { d["parameters"][0].erase("pointer"); }), "/parameters/0/pointer",
            "required field is missing");
  OnlyIssue(Doc([](json& d) { d["parameters"][1]["pointer"] = "/plant"; }), "/parameters/1/pointer",
            "must name a numeric field of the base scenario");
  OnlyIssue(Doc([](json& d) { d["parameters"][1]["pointer"] = "/plant/type"; }),
            "/parameters/1/pointer", "must name a numeric field");
  OnlyIssue(Doc([](json& d) { d["parameters"][1]["pointer"] = "/nominal/R"; }),
            "/parameters/1/pointer", "is varied already by /parameters/0");
  OnlyIssue(Doc([](json& d) { d["parameters"][0]["relative_to"] = "/plant/radius"; }),
            "/parameters/0/relative_to", "must name a numeric field");
  OnlyIssue(Doc([](json& d) { d["parameters"][0]["relative_to"] = "/plant/m"; }),
            "/parameters/0/relative_to", "comes later");
  OnlyIssue(Doc([](json& d) { d["parameters"][1].erase("values"); }), "/parameters/1/values",
            "a parameter needs its numbers");
  OnlyIssue(Doc([](json& d) {
              d["parameters"][1]["logspace"] = {1, 2, 3};
            }),
            "/parameters/1/logspace", "this one has 'values' already");
  OnlyIssue(Doc([](json& d) {
              d["parameters"][0]["linspace"] = {0.7, 1.3};
            }),
            "/parameters/0/linspace", "must be [first, last, count] (got 2 entries)");
  OnlyIssue(Doc([](json& d) {
              d["parameters"][0]["linspace"] = {0.7, 1.3, 2.5};
            }),
            "/parameters/0/linspace/2", "must be a whole number");
  OnlyIssue(Doc([](json& d) {
              d["parameters"][0]["linspace"] = {0.7, 1.3, 0};
            }),
            "/parameters/0/linspace/2", "the count must be in [1, 100000]");
  OnlyIssue(Doc([](json& d) {
              d["parameters"][1]["values"] = {3, "x"};
            }),
            "/parameters/1/values/1", "must be a number (got string)");
  OnlyIssue(Doc([](json& d) { d["parameters"][1]["step"] = 1; }), "/parameters/1/step",
            "unknown field 'step'");
  OnlyIssue(Doc([](json& d) {
              d["parameters"][1] = {
                  {"pointer", "/plant/m"},
                  {"distribution", {{"type", "uniform"}, {"min", 2}, {"max", 4}}}};
            }),
            "/parameters/1/distribution", "a distribution needs a random design");
}

TEST(StudyJson, DistributionsAreCheckedFieldByField) {
  const auto with = [](json dist) {
    return Doc([&](json& d) {
      d["design"] = {{"type", "monte_carlo"}, {"samples", 8}};
      d["parameters"][1] = {{"pointer", "/plant/m"}, {"distribution", dist}};
    });
  };
  OnlyIssue(with({{"type", "uniform"}, {"min", 4}, {"max", 2}}), "/parameters/1/distribution/min",
            "must be < max (2), got 4");
  OnlyIssue(with({{"type", "uniform"}, {"min", 3}, {"max", 3}}), "/parameters/1/distribution/min",
            "must be < max");
  const StudyDecodeResult normal = Decode(with({{"type", "normal"}, {"mean", 3}, {"sd", 0.3}}));
  ASSERT_EQ(normal.issues.size(), 2u);
  EXPECT_EQ(normal.issues[0].pointer, "/parameters/1/distribution/min");
  EXPECT_THAT(normal.issues[0].message, HasSubstr("both are required"));
  EXPECT_EQ(normal.issues[1].pointer, "/parameters/1/distribution/max");
  OnlyIssue(with({{"type", "gamma"}, {"min", 1}, {"max", 4}}), "/parameters/1/distribution/type",
            "unknown distribution 'gamma'");
  OnlyIssue(with({{"min", 1}, {"max", 4}}), "/parameters/1/distribution/type",
            "required field is missing");
  OnlyIssue(with({{"type", "uniform"}, {"min", 1}, {"max", 4}, {"sd", 1}}),
            "/parameters/1/distribution/sd", "not a field of a uniform distribution");
  OnlyIssue(with({{"type", "uniform"}, {"min", 1}, {"max", 4}, {"shape", 1}}),
            "/parameters/1/distribution/shape", "unknown field 'shape'");
  OnlyIssue(with({{"type", "loguniform"}, {"min", 0}, {"max", 4}}),
            "/parameters/1/distribution/min", "must be > 0 for a loguniform distribution");
  OnlyIssue(with({{"type", "uniform"}, {"min", -1}, {"max", 4}}), "/parameters/1/distribution/min",
            "with /plant/m = -1 the scenario is invalid");
}

TEST(StudyJson, TooManySamplesAndInvalidSamplesAreRefusedUpFront) {
  OnlyIssue(Doc([](json& d) {
              d["design"] = {{"type", "sobol"}, {"samples", 1000}};
              d["parameters"][1] = {
                  {"pointer", "/plant/m"},
                  {"distribution", {{"type", "uniform"}, {"min", 2}, {"max", 4}}}};
            }),
            "/design/samples", "exceed the limit of 2000 samples", 2000);
  OnlyIssue(Doc([](json& d) {
              d["parameters"][0]["linspace"] = {0.7, 1.3, 60000};
            }),
            "/parameters", "the grid's points exceed the limit of 100000 samples");
  // Each rate alone is valid; the pair (2000, 3000) is not: sample 3 names the field.
  const StudyIssue issue = OnlyIssue(
      Doc([](json& d) {
        d["parameters"] = {{{"pointer", "/simulation/record_rate"}, {"values", {1000, 2000}}},
                           {{"pointer", "/simulation/metrics_rate"}, {"values", {10000, 3000}}}};
      }),
      "/parameters/1",
      "sample 3 (/simulation/record_rate = 2000, /simulation/metrics_rate = 3000)");
  EXPECT_EQ(issue.sample, 3u);
  EXPECT_EQ(issue.field, "/simulation/metrics_rate");
  const StudyIssue entry = OnlyIssue(Doc([](json& d) {
                                       d["parameters"][1]["values"] = {3, 0};
                                     }),
                                     "/parameters/1/values/1", "with /plant/m = 0");
  EXPECT_EQ(entry.field, "/plant/m");
}

TEST(StudyJson, PresetFilesListAndFindDocuments) {
  const std::vector<std::string> names = kPresets.Names();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names[0], "paper-cdc2022");
  EXPECT_TRUE(kPresets.Find("paper-cdc2022").has_value());
  EXPECT_FALSE(kPresets.Find("../presets/paper-cdc2022").has_value());
  EXPECT_FALSE(kPresets.Find("").has_value());
  EXPECT_FALSE(kPresets.Find("nope").has_value());
  EXPECT_FALSE(IsPresetName("a/b"));
  EXPECT_TRUE(IsPresetName("mismatch-grid_2"));
}

}  // namespace
}  // namespace nonholo

// The study routes in-process: submit (and what is refused), the study with its statistics,
// sample pages sorted and filtered, CSV, scatter, re-simulating a sample, cancel, delete,
// presets, scenario fields, and the size of the study page of a 10,000-sample study.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "server/json/preset_files.h"
#include "server/json/study_json.h"
#include "test_server.h"

namespace nonholo {
namespace {

using nlohmann::json;
using testing::TempDir;
using testing::TestServer;

const PresetFiles kPresets(std::string(NONHOLO_SOURCE_DIR) + "/data/presets");
const PresetFiles kStudyPresets(std::string(NONHOLO_SOURCE_DIR) + "/data/studies");
const PresetFiles kPlants(std::string(NONHOLO_SOURCE_DIR) + "/data/plants");

/// A 3 x 2 grid over the mismatch of R and the mass, on a short paper scenario.
json Grid() {
  json base = *kPresets.Find("paper-cdc2022");
  base["simulation"]["duration"] = 0.2;
  return {{"name", "api grid"},
          {"base", base},
          {"parameters",
           {{{"pointer", "/nominal/R"}, {"relative_to", "/plant/R"}, {"linspace", {0.7, 1.3, 3}}},
            {{"pointer", "/plant/m"}, {"values", {2.5, 3.5}}}}}};
}

class StudyApiTest : public ::testing::Test {
 protected:
  TempDir dir_;
  TestServer server_{dir_.path() / "api.db"};
  httplib::Client client_ = server_.Client();

  httplib::Result Post(const std::string& path, const json& body) {
    return client_.Post(path.c_str(), body.dump(), "application/json");
  }
  json Get(const std::string& path) {
    const httplib::Result r = client_.Get(path.c_str());
    EXPECT_TRUE(r && r->status == 200) << path << ": " << (r ? r->body : "no answer");
    return r ? json::parse(r->body, nullptr, false) : json();
  }
  std::int64_t RunGrid() {
    const httplib::Result r = Post("/api/studies?wait=true", Grid());
    EXPECT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(r->get_header_value("Location"),
              "/api/studies/" + std::to_string(json::parse(r->body)["id"].get<int>()));
    return json::parse(r->body)["id"];
  }
};

TEST_F(StudyApiTest, ABadDocumentIsRefusedWithPointersAndNothingIsStored) {
  json doc = Grid();
  doc["parameters"][1]["pointer"] = "/plant";
  doc["design"] = {{"type", "annealing"}};
  httplib::Result r = Post("/api/studies", doc);
  ASSERT_EQ(r->status, 422);
  json p = json::parse(r->body);
  EXPECT_EQ(p["type"], "urn:nonholo:problem:invalid-study");
  ASSERT_EQ(p["errors"].size(), 1u);
  EXPECT_EQ(p["errors"][0]["pointer"], "/design/type");
  // An invalid sample names the sample and the field.
  doc = Grid();
  doc["parameters"] = {{{"pointer", "/simulation/record_rate"}, {"values", {1000, 2000}}},
                       {{"pointer", "/simulation/metrics_rate"}, {"values", {10000, 3000}}}};
  r = Post("/api/studies", doc);
  ASSERT_EQ(r->status, 422);
  p = json::parse(r->body);
  EXPECT_EQ(p["errors"][0]["pointer"], "/parameters/1");
  EXPECT_EQ(p["errors"][0]["sample"], 3);
  EXPECT_EQ(p["errors"][0]["field"], "/simulation/metrics_rate");
  // Over the run service's limits.
  doc = Grid();
  doc["parameters"][1] = {{"pointer", "/simulation/duration"}, {"values", {1, 601}}};
  r = Post("/api/studies", doc);
  ASSERT_EQ(r->status, 422);
  EXPECT_EQ(json::parse(r->body)["type"], "urn:nonholo:problem:limit-exceeded");
  EXPECT_EQ(json::parse(r->body)["errors"][0]["sample"], 1);
  r = client_.Post("/api/studies", "{\"base\": ", "application/json");
  EXPECT_EQ(r->status, 400);
  EXPECT_TRUE(Get("/api/studies")["studies"].empty());
}

TEST_F(StudyApiTest, TheStudyItsStatisticsAndItsSamples) {
  const std::int64_t id = RunGrid();
  const std::string at = "/api/studies/" + std::to_string(id);
  const json study = Get(at);
  EXPECT_EQ(study["status"], "succeeded");
  EXPECT_EQ(study["samples"], 6);
  EXPECT_EQ(study["samples_done"], 6);
  EXPECT_EQ(study["progress"], 1.0);
  EXPECT_EQ(study["counts"]["succeeded"], 12);
  EXPECT_EQ(study["controllers"][1]["type"], "double_stage");
  EXPECT_EQ(study["parameters"][0],
            json({{"pointer", "/nominal/R"}, {"unit", "m"}, {"relative_to", "/plant/R"}}));
  EXPECT_EQ(study["document"]["base"]["controllers"].size(), 2u);  // resolved
  const json& st = study["statistics"];
  EXPECT_EQ(st["samples"], 6);
  EXPECT_EQ(st["metrics"].size(), kSampleMetricCount);
  EXPECT_EQ(st["controllers"][0]["n"], 6);
  EXPECT_EQ(st["controllers"][0]["failure_rate"]["p"], 0.0);
  EXPECT_TRUE(st["controllers"][0]["assumption2_fraction"].is_number());
  EXPECT_TRUE(st["controllers"][1]["assumption2_fraction"].is_null());
  const json& eq = st["controllers"][0]["metrics"]["e_q.table_norm"];
  EXPECT_EQ(eq["n"], 6);
  EXPECT_EQ(eq["ecdf"]["x"].size(), 6u);
  EXPECT_TRUE(eq["spearman"].contains("/plant/m"));
  EXPECT_EQ(st["paired"][0]["metrics"]["e_q.table_norm"]["n"], 6);
  ASSERT_TRUE(st["grid"].is_object());
  EXPECT_EQ(st["grid"]["values"], json({{0.7, 1.0, 1.3}, {2.5, 3.5}}));
  EXPECT_EQ(st["grid"]["cells"]["e_q.table_norm"][0].size(), 3u);     // rows: the first parameter
  EXPECT_EQ(st["grid"]["cells"]["e_q.table_norm"][0][0].size(), 2u);  // columns: the second
  EXPECT_FALSE(st["grid"]["cells"].contains("effort"));
  EXPECT_TRUE(Get(at + "?grid_metrics=effort")["statistics"]["grid"]["cells"].contains("effort"));
  // An ended study never changes: ETag and 304.
  const httplib::Result first = client_.Get(at.c_str());
  const httplib::Result again =
      client_.Get(at.c_str(), {{"If-None-Match", first->get_header_value("ETag")}});
  EXPECT_EQ(again->status, 304);

  // The worst first, a page at a time.
  std::vector<double> values;
  std::string cursor;
  for (int pages = 0; pages < 10; ++pages) {
    const json page = Get(at + "/samples?sort=-e_q.table_norm&limit=5" +
                          (cursor.empty() ? "" : "&cursor=" + cursor));
    EXPECT_EQ(page["parameters"], json({"/nominal/R", "/plant/m"}));
    EXPECT_EQ(page["metrics"].size(), kSampleMetricCount);
    for (const json& s : page["samples"]) values.push_back(s["metrics"]["e_q.table_norm"]);
    if (page["next_cursor"].is_null()) break;
    cursor = page["next_cursor"];
  }
  ASSERT_EQ(values.size(), 12u);
  EXPECT_TRUE(std::is_sorted(values.rbegin(), values.rend()));
  EXPECT_EQ(values[0],
            std::max(st["controllers"][0]["metrics"]["e_q.table_norm"]["max"].get<double>(),
                     st["controllers"][1]["metrics"]["e_q.table_norm"]["max"].get<double>()));
  // A cursor of another sort order is refused.
  const json sorted = Get(at + "/samples?sort=tau.max&limit=2");
  EXPECT_EQ(
      client_
          .Get((at + "/samples?sort=sample&cursor=" + sorted["next_cursor"].get<std::string>())
                   .c_str())
          ->status,
      400);
  // Filters.
  json page = Get(at + "/samples?controller=1&status=succeeded");
  ASSERT_EQ(page["samples"].size(), 6u);
  for (const json& s : page["samples"]) EXPECT_EQ(s["controller"], 1);
  const json row = page["samples"][0];
  EXPECT_EQ(row["label"], "Fierro-Lewis double-stage");
  EXPECT_EQ(row["parameters"], json({0.7 * 0.13, 2.5}));
  EXPECT_TRUE(row["assumption2_holds"].is_null());
  EXPECT_TRUE(Get(at + "/samples?status=failed")["samples"].empty());

  // CSV: a header and one line per sample and controller.
  const httplib::Result csv = client_.Get((at + "/samples?format=csv").c_str());
  ASSERT_EQ(csv->status, 200);
  EXPECT_EQ(csv->get_header_value("Content-Type"), "text/csv; charset=utf-8");
  std::istringstream lines(csv->body);
  std::string header, line;
  std::getline(lines, header);
  EXPECT_TRUE(header.starts_with(
      "sample,controller,label,status,reason,t_reached,/nominal/R,/plant/m,e_q.table_norm,"));
  EXPECT_TRUE(header.ends_with(",effort,t_norm,assumption2_holds,rhs_evals,wall_time"));
  int count = 0;
  while (std::getline(lines, line)) {
    ++count;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','),
              std::count(header.begin(), header.end(), ','));
  }
  EXPECT_EQ(count, 12);

  // Scatter.
  const json scatter = Get(at + "/scatter?x=/plant/m&y=e_q.table_norm&max_points=2");
  ASSERT_EQ(scatter["controllers"].size(), 2u);
  EXPECT_EQ(scatter["controllers"][0]["n_succeeded"], 6);
  EXPECT_EQ(scatter["controllers"][0]["x"].size(), 2u);  // thinned to max_points
  EXPECT_EQ(scatter["controllers"][0]["sample"], json({0, 5}));

  for (const char* bad :
       {"/samples?sort=bogus", "/samples?controller=2", "/samples?status=done", "/samples?limit=0",
        "/samples?format=xml", "/samples?cursor=@@", "/scatter?x=/plant/Ic&y=e_q.table_norm",
        "/scatter?x=/plant/m", "/scatter?x=/plant/m&y=nope", "?grid_metrics=nope"}) {
    const httplib::Result r = client_.Get((at + bad).c_str());
    EXPECT_EQ(r->status, 400) << bad;
    EXPECT_EQ(json::parse(r->body)["type"], "urn:nonholo:problem:invalid-parameter") << bad;
  }
}

TEST_F(StudyApiTest, ReSimulatingASampleGivesAJobWithTheSameMetricsAndFullSeries) {
  const std::int64_t id = RunGrid();
  const std::string at = "/api/studies/" + std::to_string(id);
  const httplib::Result r = client_.Post((at + "/samples/4/runs").c_str());
  ASSERT_EQ(r->status, 202) << r->body;
  const json job = json::parse(r->body);
  EXPECT_EQ(r->get_header_value("Location"), "/api/jobs/" + std::to_string(job["id"].get<int>()));
  ASSERT_EQ(job["run_ids"].size(), 2u);
  EXPECT_EQ(job["name"], "api grid sample 4");
  std::vector<std::int64_t> runs = job["run_ids"];
  ASSERT_EQ(server_.service().WaitForRuns(runs, std::chrono::minutes(1)), WaitOutcome::kEnded);
  const json rows = Get(at + "/samples?limit=100");
  for (std::size_t c = 0; c < 2; ++c) {
    const json run = Get("/api/runs/" + std::to_string(runs[c]));
    EXPECT_EQ(run["status"], "succeeded");
    EXPECT_EQ(run["series"]["rows"], 201);  // 0.2 s at 1 kHz
    EXPECT_EQ(run["scenario"]["plant"]["m"], 2.5);
    const json& row = rows["samples"][4 * 2 + c];
    ASSERT_EQ(row["sample"], 4);
    EXPECT_EQ(run["metrics"]["e_q"]["table_norm"], row["metrics"]["e_q.table_norm"]);
    EXPECT_EQ(run["metrics"]["tau"]["max"], row["metrics"]["tau.max"]);
  }
  // The job links back to its study and sample; asking again gets the same job (its runs are
  // deterministic), not a new simulation on every click.
  EXPECT_EQ(job["study"], json({{"id", id}, {"sample", 4}}));
  const httplib::Result again = client_.Post((at + "/samples/4/runs").c_str());
  ASSERT_EQ(again->status, 202) << again->body;
  EXPECT_EQ(json::parse(again->body)["id"], job["id"]);
  EXPECT_EQ(json::parse(again->body)["run_ids"], job["run_ids"]);
  EXPECT_EQ(Get("/api/jobs/" + std::to_string(job["id"].get<int>()))["study"]["sample"], 4);
  const httplib::Result other = client_.Post((at + "/samples/5/runs").c_str());
  EXPECT_NE(json::parse(other->body)["id"], job["id"]);
  EXPECT_EQ(client_.Post((at + "/samples/6/runs").c_str())->status, 404);
  EXPECT_EQ(client_.Post("/api/studies/424242/samples/0/runs")->status, 404);
}

TEST_F(StudyApiTest, CancelListAndDelete) {
  json doc = Grid();
  doc["base"]["simulation"]["duration"] = 4;
  doc["parameters"][0]["linspace"] = {0.7, 1.3, 200};
  const httplib::Result r = Post("/api/studies", doc);
  ASSERT_EQ(r->status, 202);
  const std::int64_t id = json::parse(r->body)["id"];
  const std::string at = "/api/studies/" + std::to_string(id);
  const httplib::Result cancel = client_.Post((at + "/cancel").c_str());
  ASSERT_EQ(cancel->status, 200) << cancel->body;
  EXPECT_EQ(json::parse(cancel->body)["status"], "cancelled");
  const httplib::Result again = client_.Post((at + "/cancel").c_str());
  EXPECT_EQ(again->status, 409);
  EXPECT_EQ(json::parse(again->body)["type"], "urn:nonholo:problem:study-finished");

  RunGrid();
  EXPECT_EQ(Get("/api/studies")["studies"].size(), 2u);
  EXPECT_EQ(Get("/api/studies?status=cancelled")["studies"].size(), 1u);
  EXPECT_EQ(Get("/api/studies?q=nothing")["studies"].size(), 0u);
  const json first = Get("/api/studies?limit=1");
  ASSERT_TRUE(first["next_cursor"].is_string());
  EXPECT_EQ(Get("/api/studies?limit=1&cursor=" +
                first["next_cursor"].get<std::string>())["studies"][0]["id"],
            id);
  EXPECT_EQ(client_.Get("/api/studies?status=done")->status, 400);

  EXPECT_EQ(client_.Delete(at.c_str())->status, 204);
  EXPECT_EQ(client_.Get(at.c_str())->status, 404);
  EXPECT_EQ(client_.Delete(at.c_str())->status, 404);
  EXPECT_EQ(client_.Post((at + "/cancel").c_str())->status, 404);
  EXPECT_EQ(Get("/api/studies")["studies"].size(), 1u);
}

TEST_F(StudyApiTest, AStoredStudyIsShownWhateverIsStoredNeverA500) {
  // A document that is not JSON (a damaged database): listed and shown, error "unreadable";
  // the routes that need the document answer 409 study-unreadable.
  NewStudy broken;
  broken.name = "damaged";
  broken.document = "{\"name\": ";
  broken.design = "grid";
  broken.samples = 4;
  broken.controllers = 2;
  const std::int64_t bad = server_.store().CreateStudy(broken, 0);
  const std::string at = "/api/studies/" + std::to_string(bad);
  const json shown = Get(at);
  EXPECT_EQ(shown["error"]["reason"], "unreadable");
  EXPECT_TRUE(shown["document"].is_null());
  EXPECT_TRUE(shown["statistics"].is_null());
  EXPECT_TRUE(shown["controllers"].empty());
  EXPECT_EQ(Get("/api/studies")["studies"][0]["error"]["reason"], "unreadable");
  for (const std::string& path :
       {at + "/samples", at + "/scatter?x=/plant/m&y=effort",
        "/api/studies/compare?ids=" + std::to_string(bad) + "," + std::to_string(bad + 1)}) {
    const httplib::Result r = client_.Get(path.c_str());
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 409) << path;
  }
  const httplib::Result rerun = client_.Post((at + "/samples/0/runs").c_str());
  EXPECT_EQ(rerun->status, 409) << rerun->body;
  EXPECT_EQ(json::parse(rerun->body)["type"], "urn:nonholo:problem:study-unreadable");

  // A tuning whose rows lack their gains (a partial state): shown, statistics null and
  // statistics_error saying why.
  json doc = *kStudyPresets.Find("tune-paper");
  doc["design"]["evaluations"] = 2;
  const StudyDecodeResult decoded =
      DecodeStudy(doc, [](const std::string& name) { return kPresets.Find(name); }, {});
  ASSERT_TRUE(decoded.issues.empty());
  NewStudy partial;
  partial.name = "partial";
  partial.document = EncodeStudy(decoded.study).dump();
  partial.design = "optimize";
  partial.samples = 2;
  partial.controllers = 2;
  const std::int64_t id = server_.store().CreateStudy(partial, 0);
  SampleRow row;
  row.objective = 1.0;  // no parameter values
  server_.store().AddStudyRows(id, std::vector<SampleRow>{row});
  const json report = Get("/api/studies/" + std::to_string(id));
  EXPECT_TRUE(report["statistics"].is_null());
  EXPECT_NE(report["statistics_error"].get<std::string>().find("cannot be computed"),
            std::string::npos);
  EXPECT_EQ(report["name"], "partial");
}

TEST_F(StudyApiTest, PresetsAreValidStudiesAndScenarioFieldsAreListed) {
  const json list = Get("/api/study-presets");
  std::set<std::string> names;
  for (const json& p : list["presets"]) names.insert(p["name"]);
  EXPECT_EQ(names, (std::set<std::string>{
                       "disturbance-sweep", "gain-k-sweep", "manipulator-payload", "mismatch-grid",
                       "plant-monte-carlo", "trailer-monte-carlo", "tune-paper", "tune-trailer"}));
  for (const std::string& name : names) {
    const json doc = Get("/api/study-presets/" + name);
    EXPECT_EQ(doc, *kStudyPresets.Find(name));
    const StudyDecodeResult r = DecodeStudy(
        doc, [](const std::string& n) { return kPresets.Find(n); }, StudyLimits{}, kPlants);
    EXPECT_TRUE(r.issues.empty()) << name << ": " << r.issues[0].pointer << " "
                                  << r.issues[0].message;
    EXPECT_FALSE(list["presets"][0]["description"].get<std::string>().empty());
  }
  const StudyExpansion grid(DecodeStudy(*kStudyPresets.Find("mismatch-grid"),
                                        [](const std::string& n) { return kPresets.Find(n); }, {})
                                .study);
  EXPECT_EQ(grid.size(), 121u);
  EXPECT_EQ(client_.Get("/api/study-presets/nope")->status, 404);

  const json fields = Get("/api/scenario-fields?preset=paper-cdc2022");
  ASSERT_TRUE(fields.is_array());
  EXPECT_EQ(fields[0]["pointer"], "/plant/m");
  EXPECT_EQ(fields[0]["unit"], "kg");
  EXPECT_EQ(fields[0]["value"], 3.0);
  json scenario = *kPresets.Find("paper-cdc2022");
  scenario["plant"]["m"] = 4;
  const httplib::Result posted = Post("/api/scenario-fields", scenario);
  ASSERT_EQ(posted->status, 200);
  EXPECT_EQ(json::parse(posted->body)[0]["value"], 4.0);
  scenario["plant"]["m"] = -4;
  EXPECT_EQ(Post("/api/scenario-fields", scenario)->status, 422);
  EXPECT_EQ(client_.Get("/api/scenario-fields")->status, 400);
  EXPECT_EQ(client_.Get("/api/scenario-fields?preset=nope")->status, 404);
}

TEST_F(StudyApiTest, NoRequestOfTheStudyPageOfA10000SampleStudyExceedsOneMegabyte) {
  // The rows of a 10,000-sample Monte Carlo (synthetic numbers, real storage and statistics).
  json doc = {
      {"name", "big"},
      {"base", {{"preset", "paper-cdc2022"}}},
      {"design", {{"type", "monte_carlo"}, {"samples", 10000}}},
      {"parameters",
       {{{"pointer", "/plant/m"}, {"distribution", {{"type", "uniform"}, {"min", 2}, {"max", 4}}}},
        {{"pointer", "/plant/Ic"},
         {"distribution", {{"type", "uniform"}, {"min", 4}, {"max", 7}}}}}}};
  const StudyDecodeResult decoded = DecodeStudy(
      doc, [](const std::string& n) { return kPresets.Find(n); }, StudyLimits{});
  ASSERT_TRUE(decoded.issues.empty());
  NewStudy row;
  row.name = "big";
  row.document = EncodeStudy(decoded.study).dump();
  row.design = "monte_carlo";
  row.samples = 10000;
  row.controllers = 2;
  row.state = StudyState::kSucceeded;
  Store& store = server_.store();
  const std::int64_t id = store.CreateStudy(row, 0);
  const StudyExpansion e(decoded.study);
  std::vector<SampleRow> batch;
  for (std::uint64_t k = 0; k < 10000; ++k) {
    const Sample s = e.Expand(k);
    for (std::size_t c = 0; c < 2; ++c) {
      SampleRow r;
      r.sample = k;
      r.controller = c;
      r.values = s.values;
      r.t_reached = 4;
      for (std::size_t m = 0; m < kSampleMetricCount; ++m) {
        r.metrics[m] =
            (1.0 + 0.1 * static_cast<double>(c)) * s.values[0] * static_cast<double>(m + 1);
      }
      if (k % 97 == 0 && c == 1) {
        r.status = RunStatus::kFailed;
        r.reason = FailureReason::kDiverged;
      }
      batch.push_back(r);
    }
    if (batch.size() >= 2000) {
      store.AddStudyRows(id, batch);
      batch.clear();
    }
  }
  const std::string at = "/api/studies/" + std::to_string(id);
  for (const std::string& path :
       {at, at + "/samples?limit=500", at + "/samples?sort=-e_q.table_norm&limit=100",
        at + "/scatter?x=/plant/m&y=e_q.table_norm",
        at + "/scatter?x=/plant/Ic&y=tau.table_norm"}) {
    const auto start = std::chrono::steady_clock::now();
    const httplib::Result r = client_.Get(path.c_str());
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    ASSERT_EQ(r->status, 200) << path;
    std::printf("%-60s %8zu bytes %7.1f ms\n", path.c_str(), r->body.size(), ms);
    EXPECT_LT(r->body.size(), 1u << 20) << path;
  }
  const json study = Get(at);
  EXPECT_EQ(study["statistics"]["controllers"][1]["n_failed"], 104);
  EXPECT_LE(study["statistics"]["controllers"][0]["metrics"]["effort"]["ecdf"]["x"].size(), 200u);
}

}  // namespace
}  // namespace nonholo

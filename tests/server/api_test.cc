// The HTTP API in-process: every route and status code, problem documents, pagination, ETags,
// decimation, idempotency, cancellation timing, security defaults and static files.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <future>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>
#include <vector>

#include "server/http/problem.h"
#include "server/json/field_schema_json.h"
#include "test_server.h"

namespace nonholo {
namespace {

using nlohmann::json;
using testing::RawRequest;
using testing::RawStatus;
using testing::TempDir;
using testing::TestServer;

/// The paper preset with a shorter horizon (and fewer controllers when asked).
std::string Paper(double duration, int only_controller = -1) {
  json doc = json::parse(testing::PaperPreset());
  doc["simulation"]["duration"] = duration;
  if (only_controller >= 0) doc["controllers"] = json::array({doc["controllers"][only_controller]});
  return doc.dump();
}

json Body(const httplib::Result& r) { return json::parse(r->body); }

/// A response is a problem document with the given status and type slug.
void ExpectProblem(const httplib::Result& r, int status, const std::string& slug) {
  ASSERT_TRUE(r) << "no answer";
  EXPECT_EQ(r->status, status) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json");
  const json p = json::parse(r->body, nullptr, false);
  ASSERT_TRUE(p.is_object()) << r->body;
  EXPECT_EQ(p.value("type", ""), "urn:nonholo:problem:" + slug) << r->body;
  EXPECT_EQ(p.value("status", 0), status);
  EXPECT_FALSE(p.value("title", "").empty());
  EXPECT_FALSE(p.value("detail", "").empty());
}

class ApiTest : public ::testing::Test {
 protected:
  TempDir dir_;
  std::unique_ptr<TestServer> server_ =
      std::make_unique<TestServer>(dir_.path() / "api.db", HttpOptions{});
  httplib::Client client_ = server_->Client();

  httplib::Result Post(const std::string& path, const std::string& body,
                       const httplib::Headers& headers = {}) {
    return client_.Post(path.c_str(), headers, body, "application/json");
  }
  /// Submits with ?wait=true and returns the job.
  json SubmitAndWait(const std::string& body) {
    const httplib::Result r = Post("/api/runs?wait=true", body);
    EXPECT_TRUE(r && r->status == 200) << (r ? r->body : "no answer");
    return Body(r);
  }
  std::int64_t CountRuns() { return server_->store().CountStates().total; }
  void WaitUntilRunning(std::int64_t id) {
    const auto running = [&] { return server_->store().GetRun(id)->state == RunState::kRunning; };
    for (int i = 0; i < 3000 && !running(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ASSERT_TRUE(running());
  }
};

TEST_F(ApiTest, HealthAndHead) {
  const httplib::Result r = client_.Get("/api/health");
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(Body(r)["status"], "ok");
  EXPECT_EQ(Body(r)["version"], NONHOLO_VERSION);
  const httplib::Result head = client_.Head("/api/health");
  EXPECT_EQ(head->status, 200);
  EXPECT_TRUE(head->body.empty());
  EXPECT_FALSE(r->has_header("Access-Control-Allow-Origin"));  // no CORS
}

TEST_F(ApiTest, RangeRequestsGetTheWholeDocument) {
  const std::string whole = client_.Get("/api/openapi.json")->body;
  for (const char* range : {"bytes=0-10", "bytes=500000-600000", "bytes=-5"}) {
    const httplib::Result r = client_.Get("/api/openapi.json", {{"Range", range}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << range;
    EXPECT_FALSE(r->has_header("Content-Range")) << range;
    EXPECT_TRUE(r->body == whole) << range << ": " << r->body.size() << " bytes";
  }
}

TEST_F(ApiTest, OpenApiIsTheDescriptionInTheTreeWithVersionServerAndFieldFactsFilledIn) {
  const httplib::Result r = client_.Get("/api/openapi.json");
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  std::string file =
      testing::ReadText(std::filesystem::path(NONHOLO_SOURCE_DIR) / "server/http/openapi.json");
  const std::string placeholder = "@PROJECT_VERSION@";
  const std::size_t at = file.find(placeholder);
  ASSERT_NE(at, std::string::npos);
  file.replace(at, placeholder.size(), NONHOLO_VERSION);
  // The scenario schemas' field facts are the field table's (field_table_agreement_test).
  nlohmann::ordered_json with_facts = nlohmann::ordered_json::parse(file);
  WriteFieldFacts(&with_facts.at("components").at("schemas"));
  json expected = json::parse(with_facts.dump());
  const json served = Body(r);
  EXPECT_EQ(served["info"]["version"], NONHOLO_VERSION);
  // The servers entry is the address the request came in on.
  ASSERT_EQ(served["servers"].size(), 1u);
  EXPECT_EQ(served["servers"][0]["url"], "http://127.0.0.1:" + std::to_string(server_->port()));
  expected["servers"] = served["servers"];
  EXPECT_EQ(served, expected);
  EXPECT_TRUE(r->body.starts_with(R"({"openapi":"3.1.0","info":)")) << "the file's order is kept";
}

TEST_F(ApiTest, OpenApiProblemTypesAreTheServersWithTheirStatuses) {
  const json doc = Body(client_.Get("/api/openapi.json"));
  const std::vector<ProblemKind> all = AllProblemKinds();
  std::set<std::string> documented, kinds;
  for (const json& type : doc["components"]["schemas"]["Problem"]["properties"]["type"]["enum"]) {
    documented.insert(type.get<std::string>());
  }
  for (ProblemKind kind : all) kinds.insert(ProblemType(kind));
  EXPECT_EQ(documented, kinds);
  // Every kind but 405 (not an operation of the document) has a response that names its type
  // with its status.
  std::set<std::string> in_responses;
  for (const auto& [name, response] : doc["components"]["responses"].items()) {
    const json::json_pointer at("/content/application~1problem+json/schema");
    if (!response.contains(at)) continue;
    const json& schema = response[at];
    const json& type = schema["properties"]["type"];
    for (const json& t : type.contains("enum") ? type["enum"] : json::array({type["const"]})) {
      const auto kind =
          std::find_if(all.begin(), all.end(), [&](ProblemKind k) { return ProblemType(k) == t; });
      ASSERT_NE(kind, all.end()) << t;
      EXPECT_EQ(schema["properties"]["status"]["const"], Describe(*kind).status) << t;
      in_responses.insert(t.get<std::string>());
    }
  }
  kinds.erase(ProblemType(ProblemKind::kMethodNotAllowed));
  EXPECT_EQ(in_responses, kinds);
}

TEST_F(ApiTest, OpenApiDescribesExactlyTheRoutesTheServerAnswers) {
  const httplib::Result r = client_.Get("/api/openapi.json");
  ASSERT_EQ(r->status, 200);
  const json doc = Body(r);
  EXPECT_TRUE(doc["openapi"].get<std::string>().starts_with("3."));
  std::set<std::pair<std::string, std::string>> documented, served;
  for (const auto& [path, item] : doc["paths"].items()) {
    for (const auto& [method, op] : item.items()) {
      std::string m = method;
      std::transform(m.begin(), m.end(), m.begin(), ::toupper);
      documented.insert({m, path});
      EXPECT_TRUE(op.contains("responses")) << m << " " << path;
    }
  }
  for (const RouteInfo& route : HttpServer::Routes()) served.insert({route.method, route.path});
  EXPECT_EQ(documented, served);
  // Every route the description lists answers something other than 404/405.
  for (const auto& [method, path] : served) {
    std::string concrete = path;
    const auto substitute = [&](const std::string& placeholder, const std::string& value) {
      if (auto p = concrete.find(placeholder); p != std::string::npos) {
        concrete = concrete.substr(0, p) + value + concrete.substr(p + placeholder.size());
      }
    };
    substitute("{id}", "1");
    substitute("{k}", "1");
    substitute("{name}", path.starts_with("/api/study-")    ? "mismatch-grid"
                         : path.starts_with("/api/plants/") ? "tractor-trailer"
                                                            : "paper-cdc2022");
    const std::string answer =
        RawRequest(server_->port(), method + " " + concrete +
                                        " HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 0\r\n"
                                        "Connection: close\r\n\r\n");
    EXPECT_NE(RawStatus(answer), 405) << method << " " << concrete;
    if (concrete.find("/1") == std::string::npos) {
      EXPECT_NE(RawStatus(answer), 404) << method << " " << concrete;
    }
  }
}

TEST_F(ApiTest, Presets) {
  const json list = Body(client_.Get("/api/presets"));
  ASSERT_FALSE(list["presets"].empty());
  EXPECT_EQ(list["presets"][0]["name"], "paper-cdc2022");
  EXPECT_FALSE(list["presets"][0]["description"].get<std::string>().empty());
  const httplib::Result one = client_.Get("/api/presets/paper-cdc2022");
  ASSERT_EQ(one->status, 200);
  EXPECT_EQ(Body(one)["name"], "paper-cdc2022");
  ExpectProblem(client_.Get("/api/presets/nope"), 404, "not-found");
  ExpectProblem(client_.Get("/api/presets/..%2Fpaper"), 404, "not-found");
}

TEST_F(ApiTest, AResolvedPresetIsTheScenarioItsRunsStore) {
  const json raw = Body(client_.Get("/api/presets/paper-cdc2022"));
  EXPECT_FALSE(raw["simulation"].contains("settling_tol"));
  const json resolved = Body(client_.Get("/api/presets/paper-cdc2022?resolved=true"));
  EXPECT_EQ(resolved["simulation"]["settling_tol"], 0.05);
  EXPECT_EQ(resolved["controllers"][0]["K"], raw["controllers"][0]["K"]);
  const httplib::Result r = Post("/api/runs?wait=true", raw.dump());
  ASSERT_EQ(r->status, 200) << r->body;
  const json run =
      Body(client_.Get(("/api/runs/" + std::to_string(Body(r)["run_ids"][0].get<int>())).c_str()));
  EXPECT_EQ(run["scenario"], resolved);
  ExpectProblem(client_.Get("/api/presets/paper-cdc2022?resolved=maybe"), 400, "invalid-parameter");
}

TEST_F(ApiTest, SubmitWaitReadSeriesAndCsv) {
  const httplib::Result r = Post("/api/runs?wait=true", Paper(1.0));
  ASSERT_EQ(r->status, 200) << r->body;
  const json job = Body(r);
  EXPECT_EQ(r->get_header_value("Location"), "/api/jobs/" + std::to_string(job["id"].get<int>()));
  ASSERT_EQ(job["run_ids"].size(), 2u);
  const int id = job["run_ids"][0];
  EXPECT_EQ(job["compare"], "/compare?runs=" + std::to_string(id) + "," +
                                std::to_string(job["run_ids"][1].get<int>()));
  EXPECT_EQ(job["status"], "finished");
  EXPECT_EQ(Body(client_.Get(("/api/jobs/" + std::to_string(job["id"].get<int>())).c_str()))["id"],
            job["id"]);

  const httplib::Result got = client_.Get(("/api/runs/" + std::to_string(id)).c_str());
  ASSERT_EQ(got->status, 200);
  const json run = Body(got);
  EXPECT_EQ(run["status"], "succeeded");
  EXPECT_EQ(run["progress"], 1.0);
  EXPECT_EQ(run["horizon"], 1.0);
  EXPECT_EQ(job["runs"][0]["horizon"], 1.0);
  EXPECT_EQ(run["controller"], "single_stage");
  EXPECT_EQ(run["scenario"]["simulation"]["duration"], 1.0);
  EXPECT_TRUE(run["metrics"]["table1"].contains("e_q"));
  EXPECT_TRUE(run["assumptions"].contains("t_norm"));
  EXPECT_TRUE(run["error"].is_null());
  EXPECT_EQ(run["series"]["rows"], 1001);
  EXPECT_GT(run["timings"]["rhs_evals"].get<int>(), 0);
  EXPECT_FALSE(run["finished_at"].is_null());

  // A finished run is immutable: strong ETag, 304 on If-None-Match.
  const std::string etag = got->get_header_value("ETag");
  ASSERT_FALSE(etag.empty());
  EXPECT_FALSE(etag.starts_with("W/"));
  const httplib::Result again =
      client_.Get(("/api/runs/" + std::to_string(id)).c_str(), {{"If-None-Match", etag}});
  EXPECT_EQ(again->status, 304);
  EXPECT_TRUE(again->body.empty());
  EXPECT_EQ(
      client_.Get(("/api/runs/" + std::to_string(id)).c_str(), {{"If-None-Match", "\"other\""}})
          ->status,
      200);

  const std::string base = "/api/runs/" + std::to_string(id) + "/series";
  const httplib::Result s =
      client_.Get((base + "?channels=e_q,tau.r&max_points=100&t0=0.1&t1=0.9").c_str());
  ASSERT_EQ(s->status, 200) << s->body;
  const json series = Body(s);
  EXPECT_EQ(series["columns"], json({"t", "e_q.x", "e_q.y", "e_q.phi", "tau.r"}));
  EXPECT_EQ(series["units"].size(), 5u);
  EXPECT_EQ(series["decimated"], true);
  EXPECT_EQ(series["window_rows"], 801);
  EXPECT_LE(series["rows"].get<int>(), 100);
  EXPECT_EQ(series["data"].size(), 5u);
  EXPECT_EQ(series["data"][0].size(), series["rows"].get<std::size_t>());
  EXPECT_DOUBLE_EQ(series["data"][0].front().get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(series["data"][0].back().get<double>(), 0.9);
  const std::string series_etag = s->get_header_value("ETag");
  EXPECT_EQ(client_
                .Get((base + "?channels=e_q,tau.r&max_points=100&t0=0.1&t1=0.9").c_str(),
                     {{"If-None-Match", series_etag}})
                ->status,
            304);
  const json full = Body(client_.Get((base + "?channels=xi_norm&max_points=5000").c_str()));
  EXPECT_EQ(full["decimated"], false);
  EXPECT_EQ(full["rows"], 1001);

  const httplib::Result csv = client_.Get((base + "?format=csv").c_str());
  ASSERT_EQ(csv->status, 200);
  EXPECT_TRUE(csv->get_header_value("Content-Type").starts_with("text/csv"));
  EXPECT_TRUE(csv->body.starts_with("t,q.x,q.y,q.phi,"));
  EXPECT_EQ(std::count(csv->body.begin(), csv->body.end(), '\n'), 1002);  // header + rows
  // Streamed, and still revalidated: the tag names the rows, not a body held in memory.
  EXPECT_EQ(csv->get_header_value("Transfer-Encoding"), "chunked");
  const std::string csv_etag = csv->get_header_value("ETag");
  ASSERT_FALSE(csv_etag.empty());
  EXPECT_EQ(client_.Get((base + "?format=csv").c_str(), {{"If-None-Match", csv_etag}})->status,
            304);
  EXPECT_NE(client_.Get((base + "?format=csv&t0=0.5").c_str())->get_header_value("ETag"), csv_etag);
  const httplib::Result head = client_.Head((base + "?format=csv").c_str());
  EXPECT_EQ(head->status, 200);
  EXPECT_TRUE(head->body.empty());

  // max_points bounds the rows exactly, whatever the number of channels.
  for (const char* max_points : {"2", "10", "57", "100"}) {
    const json few = Body(client_.Get((base + "?max_points=" + max_points).c_str()));
    EXPECT_LE(few["rows"].get<int>(), std::stoi(max_points)) << max_points;
    EXPECT_DOUBLE_EQ(few["data"][0].front().get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(few["data"][0].back().get<double>(), 1.0);
  }
  // The window is echoed as asked, also where the run has no rows.
  const json past = Body(client_.Get((base + "?t0=5&t1=6").c_str()));
  EXPECT_EQ(past["t0"], 5.0);
  EXPECT_EQ(past["t1"], 6.0);
  EXPECT_EQ(past["window_rows"], 0);
  EXPECT_EQ(past["rows"], 0);
  EXPECT_EQ(past["data"][0], json::array());
  const json whole = Body(client_.Get(base.c_str()));
  EXPECT_EQ(whole["t0"], 0.0);
  EXPECT_EQ(whole["t1"], 1.0);  // the last recorded time
  EXPECT_EQ(Body(client_.Get((base + "?t0=-1&t1=0.5").c_str()))["t0"], -1.0);
  const httplib::Result empty_csv = client_.Get((base + "?format=csv&t0=5&channels=tau").c_str());
  ASSERT_EQ(empty_csv->status, 200);
  EXPECT_EQ(empty_csv->body, "t,tau.r,tau.l\n");

  ExpectProblem(client_.Get((base + "?channels=e_q,bogus").c_str()), 400, "invalid-parameter");
  EXPECT_EQ(Body(client_.Get((base + "?channels=bogus").c_str()))["errors"][0]["parameter"],
            "channels");
  ExpectProblem(client_.Get((base + "?t0=2&t1=1").c_str()), 400, "invalid-parameter");
  ExpectProblem(client_.Get((base + "?t0=nan").c_str()), 400, "invalid-parameter");
  ExpectProblem(client_.Get((base + "?max_points=1").c_str()), 400, "invalid-parameter");
  ExpectProblem(client_.Get((base + "?max_points=abc").c_str()), 400, "invalid-parameter");
  ExpectProblem(client_.Get((base + "?format=xml").c_str()), 400, "invalid-parameter");
  ExpectProblem(client_.Get("/api/runs/999/series"), 404, "not-found");
}

TEST_F(ApiTest, PostAnswers202AtOnceAndSeriesWaitForTheEnd) {
  const httplib::Result r = Post("/api/runs", Paper(600, 0));
  ASSERT_EQ(r->status, 202) << r->body;
  const json job = Body(r);
  const int id = job["run_ids"][0];
  // The answer does not wait for a worker, which may have taken the run by the time it is written.
  const std::string status = job["runs"][0]["status"];
  EXPECT_TRUE(status == "queued" || status == "running") << status;
  WaitUntilRunning(id);
  const json running = Body(client_.Get(("/api/runs/" + std::to_string(id)).c_str()));
  EXPECT_EQ(running["status"], "running");
  EXPECT_GE(running["progress"].get<double>(), 0.0);
  EXPECT_LT(running["progress"].get<double>(), 1.0);
  EXPECT_FALSE(client_.Get(("/api/runs/" + std::to_string(id)).c_str())->has_header("ETag"));
  ExpectProblem(client_.Get(("/api/runs/" + std::to_string(id) + "/series").c_str()), 409,
                "run-not-finished");

  // Cancel stops it within 100 ms; a second cancel is a conflict; DELETE removes it.
  const auto start = std::chrono::steady_clock::now();
  const httplib::Result c = client_.Post(("/api/runs/" + std::to_string(id) + "/cancel").c_str());
  const auto elapsed = std::chrono::steady_clock::now() - start;
  ASSERT_EQ(c->status, 200) << c->body;
  EXPECT_EQ(Body(c)["status"], "cancelled");
  EXPECT_LT(elapsed, std::chrono::milliseconds(100));
  ExpectProblem(client_.Post(("/api/runs/" + std::to_string(id) + "/cancel").c_str()), 409,
                "run-finished");
  EXPECT_EQ(client_.Delete(("/api/runs/" + std::to_string(id)).c_str())->status, 204);
  ExpectProblem(client_.Get(("/api/runs/" + std::to_string(id)).c_str()), 404, "not-found");
  ExpectProblem(client_.Delete(("/api/runs/" + std::to_string(id)).c_str()), 404, "not-found");
  ExpectProblem(client_.Post("/api/runs/999/cancel"), 404, "not-found");
  ExpectProblem(client_.Get("/api/jobs/999"), 404, "not-found");
}

TEST_F(ApiTest, IdempotencyKey) {
  const httplib::Headers key = {{"Idempotency-Key", "retry-me-1"}};
  const httplib::Result a = Post("/api/runs", Paper(0.2), key);
  const httplib::Result b = Post("/api/runs", Paper(0.2), key);
  ASSERT_EQ(a->status, 202);
  ASSERT_EQ(b->status, 202);
  EXPECT_EQ(Body(a)["id"], Body(b)["id"]);
  EXPECT_EQ(Body(a)["run_ids"], Body(b)["run_ids"]);
  EXPECT_EQ(b->get_header_value("Idempotent-Replayed"), "true");
  ExpectProblem(Post("/api/runs", Paper(0.3), key), 422, "idempotency-key-reused");
  ExpectProblem(Post("/api/runs", Paper(0.2), {{"Idempotency-Key", "bad key"}}), 400,
                "bad-request");
  EXPECT_EQ(CountRuns(), 2);
}

TEST_F(ApiTest, BadScenariosAreRefusedWithPointersAndNothingIsStored) {
  ExpectProblem(Post("/api/runs", "{\"plant\":"), 400, "malformed-json");
  ExpectProblem(Post("/api/runs", std::string(40, '[') + std::string(40, ']')), 400,
                "malformed-json");
  ExpectProblem(Post("/api/runs", "[1,2]"), 422, "invalid-scenario");
  json doc = json::parse(Paper(1.0));
  doc["plant"]["m"] = "heavy";
  doc["bogus"] = 1;
  doc["controllers"][0]["type"] = "nope";
  const httplib::Result r = Post("/api/runs", doc.dump());
  ExpectProblem(r, 422, "invalid-scenario");
  std::set<std::string> pointers;
  const json problem = Body(r);
  for (const json& e : problem["errors"]) pointers.insert(e["pointer"]);
  EXPECT_TRUE(pointers.contains("/plant/m"));
  EXPECT_TRUE(pointers.contains("/bogus"));
  EXPECT_TRUE(pointers.contains("/controllers/0/type"));
  const httplib::Result big_number =
      Post("/api/runs", R"({"plant":{"type":"wmr","m":1e999},"reference":{"type":"circle"},)"
                        R"("controllers":[{"type":"single_stage"}]})");
  ExpectProblem(big_number, 400, "malformed-json");
  EXPECT_EQ(Body(big_number)["errors"][0]["pointer"], "/plant/m");
  // Limits: 422 with the limit named.
  const httplib::Result too_long = Post("/api/runs", Paper(1000));
  ExpectProblem(too_long, 422, "limit-exceeded");
  EXPECT_NE(Body(too_long)["detail"].get<std::string>().find("600"), std::string::npos);
  json greedy = json::parse(Paper(1.0));
  greedy["simulation"]["wall_time_limit"] = 1e12;
  greedy["simulation"]["max_rhs_evals"] = 1e18;
  const httplib::Result budgets = Post("/api/runs", greedy.dump());
  ExpectProblem(budgets, 422, "limit-exceeded");
  std::set<std::string> over;
  const json budget_problem = Body(budgets);
  for (const json& e : budget_problem["errors"]) over.insert(e["pointer"]);
  EXPECT_TRUE(over.contains("/simulation/wall_time_limit"));
  EXPECT_TRUE(over.contains("/simulation/max_rhs_evals"));
  // A server limit comes with the scenario's other errors, in one answer.
  json both = json::parse(Paper(700));
  both["plant"]["m"] = -1;
  both["name"] = std::string(500000, 'n');
  const httplib::Result all_at_once = Post("/api/runs", both.dump());
  ExpectProblem(all_at_once, 422, "invalid-scenario");
  std::set<std::string> named;
  const json all_problem = Body(all_at_once);
  for (const json& e : all_problem["errors"]) named.insert(e["pointer"]);
  EXPECT_EQ(named, std::set<std::string>({"/plant/m", "/simulation/duration", "/name"}));
  // A number that reads as 0 is named with its text.
  const httplib::Result tiny =
      Post("/api/runs", R"({"plant":{"type":"wmr","m":1e-400},"reference":{"type":"circle"},)"
                        R"("controllers":[{"type":"single_stage"}]})");
  ExpectProblem(tiny, 400, "malformed-json");
  EXPECT_EQ(Body(tiny)["errors"][0]["pointer"], "/plant/m");
  EXPECT_NE(Body(tiny)["detail"].get<std::string>().find("1e-400"), std::string::npos);
  json crowd = json::parse(Paper(1.0));
  crowd["controllers"] = json::array();
  for (int i = 0; i < 17; ++i) crowd["controllers"].push_back({{"type", "single_stage"}});
  const httplib::Result many = Post("/api/runs", crowd.dump());
  ExpectProblem(many, 422, "invalid-scenario");
  EXPECT_EQ(Body(many)["errors"][0]["pointer"], "/controllers");
  EXPECT_EQ(CountRuns(), 0);
}

TEST_F(ApiTest, ARunWithoutSamplesHasNoSeriesAndTheServerKeepsServing) {
  // A run cancelled while queued never recorded a sample.
  TempDir dir;
  ServiceOptions service;
  service.workers = 1;
  TestServer server(dir.path() / "n.db", {}, service);
  httplib::Client c = server.Client();
  const json first = Body(c.Post("/api/runs", Paper(600, 0), "application/json"));
  const json second = Body(c.Post("/api/runs", Paper(1, 0), "application/json"));
  const std::string queued = std::to_string(second["run_ids"][0].get<int>());
  ASSERT_EQ(c.Post(("/api/runs/" + queued + "/cancel").c_str())->status, 200);
  ExpectProblem(c.Get(("/api/runs/" + queued + "/series").c_str()), 404, "not-found");
  ExpectProblem(c.Get(("/api/runs/" + queued + "/series?format=csv").c_str()), 404, "not-found");
  c.Post(("/api/runs/" + std::to_string(first["run_ids"][0].get<int>()) + "/cancel").c_str());
  EXPECT_EQ(c.Get("/api/health")->status, 200);
}

TEST_F(ApiTest, InvalidUtf8InTheRequestIsEchoedSafely) {
  ExpectProblem(client_.Get("/api/%FF"), 404, "not-found");
  ExpectProblem(client_.Get("/api/runs?status=%FF"), 400, "invalid-parameter");
  EXPECT_EQ(client_.Get("/api/health")->status, 200);
}

TEST_F(ApiTest, TransportErrors) {
  const int port = server_->port();
  const std::string host = "Host: 127.0.0.1\r\nConnection: close\r\n";
  // Wrong media type, content coding, length, chunked and oversized bodies.
  ExpectProblem(client_.Post("/api/runs", Paper(1), "text/plain"), 415, "unsupported-media-type");
  EXPECT_EQ(
      RawStatus(RawRequest(port, "POST /api/runs HTTP/1.1\r\n" + host +
                                     "Content-Type: application/json\r\n"
                                     "Content-Encoding: gzip\r\nContent-Length: 2\r\n\r\n{}")),
      415);
  EXPECT_EQ(
      RawStatus(RawRequest(port, "POST /api/runs HTTP/1.1\r\n" + host +
                                     "Content-Type: application/json\r\n"
                                     "Transfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n")),
      413);
  // Refused on the header alone: the body is never read.
  EXPECT_EQ(RawStatus(RawRequest(port, "POST /api/runs HTTP/1.1\r\n" + host +
                                           "Content-Type: application/json\r\n"
                                           "Content-Length: 1048577\r\n\r\n{")),
            413);
  EXPECT_EQ(RawStatus(RawRequest(port, "POST /api/runs HTTP/1.1\r\n" + host +
                                           "Content-Type: application/json\r\n\r\n{}")),
            411);
  EXPECT_EQ(RawStatus(RawRequest(port, "GARBAGE\r\n\r\n")), 400);
  // A request target over the library's 8192 bytes: 414, as a problem document.
  const std::string long_target = RawRequest(
      port, "GET /api/runs?q=" + std::string(9000, 'a') + " HTTP/1.1\r\n" + host + "\r\n");
  EXPECT_EQ(RawStatus(long_target), 414);
  EXPECT_NE(long_target.find("urn:nonholo:problem:uri-too-long"), std::string::npos);
  EXPECT_EQ(RawStatus(RawRequest(
                port, "GET /api/health HTTP/1.1\r\n" + host + "Content-Length: x\r\n\r\n")),
            400);
  // Routes and methods.
  ExpectProblem(client_.Get("/api/nothing"), 404, "not-found");
  ExpectProblem(client_.Get("/api/runs/abc"), 404, "not-found");
  const httplib::Result put = client_.Put("/api/runs", "{}", "application/json");
  ExpectProblem(put, 405, "method-not-allowed");
  EXPECT_EQ(put->get_header_value("Allow"), "POST, GET, HEAD");
  ExpectProblem(client_.Delete("/api/health"), 405, "method-not-allowed");
  ExpectProblem(client_.Post("/index.html", "x", "text/plain"), 405, "method-not-allowed");
  // The server still answers after all of that.
  EXPECT_EQ(client_.Get("/api/health")->status, 200);
}

TEST_F(ApiTest, ListingPaginatesNewestFirstAndFilters) {
  json doc = json::parse(Paper(0.2));
  for (int i = 0; i < 3; ++i) {
    doc["name"] = i == 1 ? "special_run" : "plain";
    SubmitAndWait(doc.dump());
  }
  std::vector<int> ids;
  std::string cursor;
  for (int page = 0; page < 10; ++page) {
    const json body = Body(client_.Get(("/api/runs?limit=4&cursor=" + cursor).c_str()));
    for (const json& run : body["runs"]) ids.push_back(run["id"]);
    EXPECT_FALSE(body["runs"][0].contains("scenario"));
    if (body["next_cursor"].is_null()) break;
    cursor = body["next_cursor"];
  }
  EXPECT_EQ(ids, std::vector<int>({6, 5, 4, 3, 2, 1}));
  EXPECT_EQ(Body(client_.Get("/api/runs?controller=double_stage"))["runs"].size(), 3u);
  EXPECT_EQ(Body(client_.Get("/api/runs?q=special"))["runs"].size(), 2u);
  EXPECT_EQ(Body(client_.Get("/api/runs?q=SPECIAL_R"))["runs"].size(), 2u);
  EXPECT_EQ(Body(client_.Get("/api/runs?status=succeeded,failed"))["runs"].size(), 6u);
  EXPECT_EQ(Body(client_.Get("/api/runs?status=queued"))["runs"].size(), 0u);
  ExpectProblem(client_.Get("/api/runs?limit=0"), 400, "invalid-parameter");
  ExpectProblem(client_.Get("/api/runs?limit=201"), 400, "invalid-parameter");
  ExpectProblem(client_.Get("/api/runs?cursor=zzz"), 400, "invalid-parameter");
  ExpectProblem(client_.Get("/api/runs?status=done"), 400, "invalid-parameter");
  ExpectProblem(client_.Get("/api/runs?controller=pid"), 400, "invalid-parameter");
}

TEST_F(ApiTest, CompareShowsMetricsAndTheParametersThatDiffer) {
  const json job = SubmitAndWait(Paper(0.3));
  const std::string ids = std::to_string(job["run_ids"][0].get<int>()) + "," +
                          std::to_string(job["run_ids"][1].get<int>());
  const json diff = Body(client_.Get(("/api/compare?runs=" + ids).c_str()));
  ASSERT_EQ(diff["runs"].size(), 2u);
  EXPECT_TRUE(diff["runs"][1]["metrics"]["table1"].contains("tau"));
  ASSERT_FALSE(diff["parameters"].empty());
  for (const json& p : diff["parameters"]) {
    EXPECT_TRUE(p["differs"].get<bool>());
    EXPECT_TRUE(p["pointer"].get<std::string>().starts_with("/controller/")) << p;
  }
  const json all = Body(client_.Get(("/api/compare?all=true&runs=" + ids).c_str()));
  EXPECT_GT(all["parameters"].size(), diff["parameters"].size());
  bool has_mass = false;
  for (const json& p : all["parameters"]) {
    if (p["pointer"] == "/plant/m") {
      has_mass = true;
      EXPECT_EQ(p["values"], json({3.0, 3.0}));
      EXPECT_FALSE(p["differs"].get<bool>());
    }
  }
  EXPECT_TRUE(has_mass);
  ExpectProblem(client_.Get("/api/compare"), 400, "invalid-parameter");
  ExpectProblem(client_.Get("/api/compare?runs=1,x"), 400, "invalid-parameter");
  ExpectProblem(client_.Get("/api/compare?runs=1,999"), 404, "not-found");
}

TEST_F(ApiTest, AHandlerThatFailsAnswers500WithoutInternals) {
  const json job = SubmitAndWait(Paper(0.2, 0));
  const int id = job["run_ids"][0];
  {  // Corrupt the stored series behind the server's back.
    sqlite3* db = nullptr;
    sqlite3_open((dir_.path() / "api.db").c_str(), &db);
    sqlite3_exec(db, "UPDATE series_chunks SET data = x'ff'", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  const httplib::Result r = client_.Get(("/api/runs/" + std::to_string(id) + "/series").c_str());
  ExpectProblem(r, 500, "internal-error");
  EXPECT_EQ(r->body.find("corrupt"), std::string::npos);
  EXPECT_EQ(r->body.find("chunk"), std::string::npos);
  EXPECT_EQ(client_.Get("/api/health")->status, 200);
}

TEST_F(ApiTest, DnsRebindingIsRefusedOnLoopback) {
  const std::string get = "GET /api/health HTTP/1.1\r\nConnection: close\r\n";
  EXPECT_EQ(RawStatus(RawRequest(server_->port(), get + "Host: evil.example:80\r\n\r\n")), 403);
  EXPECT_EQ(RawStatus(RawRequest(server_->port(), get + "\r\n")), 403);
  for (const char* ok : {"localhost", "localhost:8080", "127.0.0.1:1", "[::1]:8080", "127.1.2.3"}) {
    EXPECT_EQ(RawStatus(RawRequest(server_->port(), get + "Host: " + ok + "\r\n\r\n")), 200) << ok;
  }
  EXPECT_TRUE(IsLoopbackHost("127.0.0.1"));
  EXPECT_FALSE(IsLoopbackHost("0.0.0.0"));
  EXPECT_FALSE(IsLoopbackHost("127.0.0.1.evil.example"));
}

TEST(ApiSecurity, ATokenGuardsEveryMutatingRequest) {
  TempDir dir;
  HttpOptions http;
  http.token = "s3cret";
  TestServer server(dir.path() / "t.db", http);
  httplib::Client c = server.Client();
  const httplib::Result refused = c.Post("/api/runs", Paper(0.2), "application/json");
  ExpectProblem(refused, 401, "unauthorized");
  EXPECT_TRUE(refused->get_header_value("WWW-Authenticate").starts_with("Bearer"));
  ExpectProblem(
      c.Post("/api/runs", {{"Authorization", "Bearer wrong"}}, Paper(0.2), "application/json"), 401,
      "unauthorized");
  ExpectProblem(c.Delete("/api/runs/1"), 401, "unauthorized");
  // The scheme's name is case-insensitive (RFC 9110 11.1); the token is not.
  for (const char* auth : {"Bearer s3cret", "bearer s3cret", "BEARER  s3cret"}) {
    EXPECT_EQ(
        c.Post("/api/runs", {{"Authorization", auth}}, Paper(0.2), "application/json")->status, 202)
        << auth;
  }
  ExpectProblem(
      c.Post("/api/runs", {{"Authorization", "Bearer S3CRET"}}, Paper(0.2), "application/json"),
      401, "unauthorized");
  ExpectProblem(
      c.Post("/api/runs", {{"Authorization", "Basic s3cret"}}, Paper(0.2), "application/json"), 401,
      "unauthorized");
  EXPECT_EQ(c.Get("/api/runs")->status, 200);  // reading needs no token
  // Nor do the questions asked with a body: the fields of a scenario, whether a description
  // checks (the New run page and the description editor ask them before anything is sent).
  EXPECT_EQ(c.Post("/api/scenario-fields", Paper(0.2), "application/json")->status, 200);
  const httplib::Result check = c.Post("/api/plants/check", R"({"name": "x"})", "application/json");
  EXPECT_NE(check->status, 401) << check->body;
}

TEST(ApiSecurity, NonLoopbackNeedsAToken) {
  TempDir dir;
  Store store((dir.path() / "x.db").string());
  RunService service(store, {});
  StudyService studies(store, service, {});
  HttpOptions http;
  http.host = "0.0.0.0";
  HttpServer server(service, studies, store, http);
  EXPECT_THROW(server.Bind(), std::runtime_error);  // refused before anything is bound
}

TEST(ApiLimits, AFullQueueAnswers429) {
  TempDir dir;
  ServiceOptions service;
  service.workers = 1;
  service.limits.max_queue = 1;
  TestServer server(dir.path() / "q.db", {}, service);
  httplib::Client c = server.Client();
  const json first = json::parse(c.Post("/api/runs", Paper(600, 0), "application/json")->body);
  for (int i = 0; i < 2000 && server.store().CountStates().running == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const httplib::Headers key = {{"Idempotency-Key", "queued-1"}};
  const httplib::Result queued = c.Post("/api/runs", key, Paper(1, 1), "application/json");
  ASSERT_EQ(queued->status, 202) << queued->body;
  const httplib::Result full = c.Post("/api/runs", Paper(1, 1), "application/json");
  ExpectProblem(full, 429, "queue-full");
  EXPECT_FALSE(full->get_header_value("Retry-After").empty());
  // A retry of the accepted job is answered from the store, full queue or not.
  const httplib::Result retry = c.Post("/api/runs", key, Paper(1, 1), "application/json");
  ASSERT_EQ(retry->status, 202) << retry->body;
  EXPECT_EQ(retry->get_header_value("Idempotent-Replayed"), "true");
  EXPECT_EQ(Body(retry)["id"], Body(queued)["id"]);
  // A job with more runs than the queue can ever hold is not a matter of retrying later.
  const httplib::Result crowd = c.Post("/api/runs", Paper(1), "application/json");
  ExpectProblem(crowd, 422, "limit-exceeded");
  EXPECT_FALSE(crowd->has_header("Retry-After"));
  EXPECT_EQ(Body(crowd)["errors"][0]["pointer"], "/controllers");
  c.Post(("/api/runs/" + std::to_string(first["run_ids"][0].get<int>()) + "/cancel").c_str());
}

/// POSTs `scenario` with ?wait=true, waits until a run is running, shuts the service down (what
/// SIGTERM does first) and returns the answer to the POST.
httplib::Result WaitThroughAShutdown(TestServer& server, const std::string& scenario) {
  std::future<httplib::Result> answer = std::async(std::launch::async, [&] {
    httplib::Client c = server.Client();
    c.set_read_timeout(120);
    return c.Post("/api/runs?wait=true", scenario, "application/json");
  });
  for (int i = 0; i < 2000 && server.store().CountStates().running == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  server.service().Shutdown();
  return answer.get();
}

TEST(ApiLimits, ASigtermDuringAWaitAnswersWhatTheDatabaseRecords) {
  TempDir dir;
  ServiceOptions service;
  service.workers = 1;
  {  // Two runs, one at a time: the first is running and the second queued when it stops.
    TestServer server(dir.path() / "two.db", {}, service);
    const httplib::Result both = WaitThroughAShutdown(server, Paper(600));
    ExpectProblem(both, 503, "unavailable");
    EXPECT_EQ(both->get_header_value("Location"), "/api/jobs/1");
    EXPECT_FALSE(both->get_header_value("Retry-After").empty());
    EXPECT_EQ(server.store().GetRun(1)->state, RunState::kInterrupted);
    EXPECT_EQ(server.store().GetRun(2)->state, RunState::kQueued);
  }
  {  // A job whose every run has ended, interrupted or not, gets its final statuses.
    TestServer server(dir.path() / "one.db", {}, service);
    const httplib::Result single = WaitThroughAShutdown(server, Paper(600, 0));
    ASSERT_TRUE(single);
    ASSERT_EQ(single->status, 200) << single->body;
    EXPECT_EQ(Body(single)["runs"][0]["status"], "interrupted");
    EXPECT_EQ(server.store().GetRun(1)->state, RunState::kInterrupted);
  }
}

TEST(ApiLimits, OnlyAQuarterOfTheHttpThreadsWaitForRuns) {
  TempDir dir;
  HttpOptions http;
  http.threads = 4;  // one of them may wait
  ServiceOptions service;
  service.workers = 1;
  TestServer server(dir.path() / "w.db", http, service);
  std::thread first([&server] {
    httplib::Client c = server.Client();
    c.set_read_timeout(120);
    c.Post("/api/runs?wait=true", Paper(600, 0), "application/json");
  });
  for (int i = 0; i < 2000 && server.store().CountStates().running == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  httplib::Client c = server.Client();
  const auto start = std::chrono::steady_clock::now();
  const httplib::Result second = c.Post("/api/runs?wait=true", Paper(1, 0), "application/json");
  ASSERT_TRUE(second);
  EXPECT_EQ(second->status, 202);  // answered at once: the waiting thread is taken
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(500));
  server.service().Shutdown();  // the first request returns
  first.join();
}

TEST(ApiStatic, ServesTheDashboardAndNothingElse) {
  TempDir dir;
  const std::filesystem::path web = dir.path() / "web";
  std::filesystem::create_directories(web / "js");
  std::filesystem::create_directories(web / "node_modules/uplot/dist");
  std::ofstream(web / "index.html") << "<!doctype html><title>nonholo</title>";
  std::ofstream(web / "js/app.js") << "export {};";
  std::ofstream(web / "node_modules/uplot/dist/uPlot.iife.min.js") << "var uPlot;";
  std::ofstream(web / "node_modules/uplot/package.json") << "{}";
  std::ofstream(dir.path() / "secret.txt") << "secret";
  std::filesystem::create_symlink(dir.path() / "secret.txt", web / "link.txt");
  HttpOptions http;
  http.web_dir = web.string();
  TestServer server(dir.path() / "s.db", http);
  httplib::Client c = server.Client();
  const httplib::Result index = c.Get("/");
  ASSERT_EQ(index->status, 200);
  EXPECT_TRUE(index->get_header_value("Content-Type").starts_with("text/html"));
  EXPECT_EQ(c.Get("/runs/7")->body, index->body);  // dashboard routes get the page
  EXPECT_EQ(c.Get("/compare?runs=1,2")->body, index->body);
  EXPECT_TRUE(c.Get("/js/app.js")->get_header_value("Content-Type").starts_with("text/javascript"));
  EXPECT_EQ(c.Get("/vendor/uplot/uPlot.iife.min.js")->body, "var uPlot;");
  ExpectProblem(c.Get("/vendor/uplot/package.json"), 404, "not-found");
  ExpectProblem(c.Get("/node_modules/uplot/package.json"), 404, "not-found");
  ExpectProblem(c.Get("/link.txt"), 404, "not-found");  // symlinks are never followed
  ExpectProblem(c.Get("/js/missing.js"), 404, "not-found");
  ExpectProblem(c.Get("/.hidden"), 404, "not-found");
  for (const char* path : {"/../secret.txt", "/js/../../secret.txt", "/%2e%2e/secret.txt",
                           "/js/%2E%2E/%2E%2E/secret.txt", "/..%2fsecret.txt"}) {
    const std::string answer =
        RawRequest(server.port(), std::string("GET ") + path +
                                      " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
    EXPECT_TRUE(RawStatus(answer) == 404 || RawStatus(answer) == 400) << path;
    EXPECT_EQ(answer.find("secret\n"), std::string::npos) << path;
    EXPECT_EQ(answer.find("\r\n\r\nsecret"), std::string::npos) << path;
  }
}

TEST(ApiStatic, FilesRevalidateAndAreNeverBrotliCompressed) {
  TempDir dir;
  const std::filesystem::path web = dir.path() / "web";
  std::filesystem::create_directories(web);
  std::ofstream(web / "index.html")
      << "<!doctype html><title>nonholo</title>" + std::string(4096, ' ') + "<p>dashboard</p>";
  HttpOptions http;
  http.web_dir = web.string();
  TestServer server(dir.path() / "c.db", http);
  httplib::Client c = server.Client();
  c.set_decompress(false);
  const httplib::Result offered = c.Get("/", {{"Accept-Encoding", "br, gzip"}});
  ASSERT_EQ(offered->status, 200);
  EXPECT_EQ(offered->get_header_value("Content-Encoding"), "gzip");
  EXPECT_LT(offered->body.size(), 1000u);
  const httplib::Result only_br = c.Get("/", {{"Accept-Encoding", "br;q=1.0"}});
  EXPECT_EQ(only_br->get_header_value("Content-Encoding"), "");
  EXPECT_NE(only_br->body.find("dashboard"), std::string::npos);
  const std::string etag = offered->get_header_value("ETag");
  ASSERT_FALSE(etag.empty());
  EXPECT_EQ(c.Get("/", {{"If-None-Match", etag}})->status, 304);
  EXPECT_EQ(c.Get("/api/health", {{"Accept-Encoding", "br"}})->get_header_value("Content-Encoding"),
            "");
}

TEST(ApiLoad, TwoHundredPostsFromEightClientsAllComplete) {
  TempDir dir;
  TestServer server(dir.path() / "load.db");
  const std::string body = Paper(0.05, 1);
  std::atomic<int> accepted = 0;
  std::vector<std::thread> clients;
  std::mutex ids_mutex;
  std::vector<std::int64_t> run_ids;
  for (int t = 0; t < 8; ++t) {
    clients.emplace_back([&] {
      httplib::Client c = server.Client();
      for (int i = 0; i < 25; ++i) {
        const httplib::Result r = c.Post("/api/runs", body, "application/json");
        if (r && r->status == 202) {
          ++accepted;
          std::lock_guard lock(ids_mutex);
          run_ids.push_back(json::parse(r->body)["run_ids"][0].get<std::int64_t>());
        }
      }
    });
  }
  for (std::thread& t : clients) t.join();
  EXPECT_EQ(accepted, 200);
  ASSERT_EQ(server.service().WaitForRuns(run_ids, std::chrono::minutes(5)), WaitOutcome::kEnded);
  RunQuery q;
  q.limit = 1000;
  q.states = {RunState::kSucceeded};
  EXPECT_EQ(server.store().ListRuns(q).size(), 200u);
  EXPECT_EQ(server.store().IntegrityCheck(), "ok");
}

}  // namespace
}  // namespace nonholo

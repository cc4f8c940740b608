// The OpenAPI 3.1 description of the HTTP API (GET /api/openapi.json). Tests check that it is
// valid and that its operations are exactly HttpServer::Routes().
#include <string>

#include "server/http/route_context.h"

namespace nonholo {

const std::string& OpenApiDocument() {
  static const std::string document = R"json({
  "openapi": "3.1.0",
  "info": {
    "title": "nonholo",
    "version": ")json" NONHOLO_VERSION R"json(",
    "summary": "Simulate, store and compare controllers for nonholonomic robots",
    "description": "Runs scenarios (a plant, a reference, initial conditions, controllers and integration settings) as background jobs, one run per controller, stores everything in SQLite and serves the results. Every error is an RFC 9457 application/problem+json document with a stable type (urn:nonholo:problem:<slug>). When the server was started with a token, every POST and DELETE needs Authorization: Bearer <token>.",
    "license": {"name": "MIT", "identifier": "MIT"}
  },
  "servers": [{"url": "http://127.0.0.1:8080", "description": "default local server"}],
  "security": [{}, {"bearer": []}],
  "tags": [
    {"name": "runs", "description": "Submitting, reading, cancelling and deleting runs"},
    {"name": "service", "description": "Health, presets and this description"}
  ],
  "paths": {
    "/api/health": {
      "get": {
        "tags": ["service"], "operationId": "getHealth", "summary": "Liveness",
        "description": "Status, version, database path, worker count and run counts.",
        "responses": {
          "200": {"description": "The server is up.", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Health"}}}},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      }
    },
    "/api/presets": {
      "get": {
        "tags": ["service"], "operationId": "listPresets", "summary": "Scenario presets",
        "description": "The scenario documents in the presets directory, the paper's first.",
        "responses": {
          "200": {"description": "Preset names and descriptions.", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/PresetList"}}}},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      }
    },
    "/api/presets/{name}": {
      "get": {
        "tags": ["service"], "operationId": "getPreset", "summary": "One preset",
        "description": "The scenario document of a preset, ready to submit.",
        "parameters": [{"name": "name", "in": "path", "required": true, "description": "Preset name (file stem).", "schema": {"type": "string", "pattern": "^[A-Za-z0-9_-]+$"}}],
        "responses": {
          "200": {"description": "The scenario document.", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Scenario"}}}},
          "404": {"$ref": "#/components/responses/NotFound"},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      }
    },
    "/api/runs": {
      "post": {
        "tags": ["runs"], "operationId": "createRuns", "summary": "Submit a scenario",
        "description": "Validates the scenario completely, stores one job with one queued run per controller and answers 202 with the job. Nothing is stored when the scenario is invalid. With wait=true the answer comes when every run has ended (200), or after the server's wait timeout (202).",
        "parameters": [
          {"name": "wait", "in": "query", "required": false, "description": "Answer when the runs have ended.", "schema": {"type": "boolean", "default": false}},
          {"name": "Idempotency-Key", "in": "header", "required": false, "description": "Makes a retried POST safe: the same key and scenario give the same job; the same key with another scenario is refused with 422.", "schema": {"type": "string", "minLength": 1, "maxLength": 200}}
        ],
        "requestBody": {"required": true, "description": "A scenario document (at most 1 MiB, Content-Length required, nesting at most 32 levels).", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Scenario"}}}},
        "responses": {
          "200": {"description": "wait=true: the job, with every run ended.", "headers": {"Location": {"$ref": "#/components/headers/Location"}}, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Job"}}}},
          "202": {"description": "The job is stored and its runs are queued.", "headers": {"Location": {"$ref": "#/components/headers/Location"}, "Idempotent-Replayed": {"description": "true when an earlier job was returned for the Idempotency-Key.", "schema": {"type": "string"}}}, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Job"}}}},
          "400": {"$ref": "#/components/responses/BadRequest"},
          "401": {"$ref": "#/components/responses/Unauthorized"},
          "411": {"$ref": "#/components/responses/LengthRequired"},
          "413": {"$ref": "#/components/responses/PayloadTooLarge"},
          "415": {"$ref": "#/components/responses/UnsupportedMediaType"},
          "422": {"$ref": "#/components/responses/Unprocessable"},
          "429": {"$ref": "#/components/responses/QueueFull"},
          "503": {"$ref": "#/components/responses/Unavailable"},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      },
      "get": {
        "tags": ["runs"], "operationId": "listRuns", "summary": "List runs",
        "description": "Run summaries, newest first, a page at a time. Pass next_cursor back as cursor for the next page.",
        "parameters": [
          {"name": "limit", "in": "query", "required": false, "description": "Page size.", "schema": {"type": "integer", "minimum": 1, "maximum": 200, "default": 50}},
          {"name": "cursor", "in": "query", "required": false, "description": "Opaque cursor from an earlier page.", "schema": {"type": "string"}},
          {"name": "status", "in": "query", "required": false, "description": "Comma-separated statuses.", "schema": {"type": "string", "examples": ["succeeded,failed"]}},
          {"name": "controller", "in": "query", "required": false, "description": "Controller type.", "schema": {"type": "string", "enum": ["single_stage", "double_stage"]}},
          {"name": "q", "in": "query", "required": false, "description": "Substring of the scenario name.", "schema": {"type": "string", "maxLength": 200}}
        ],
        "responses": {
          "200": {"description": "A page of runs.", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/RunPage"}}}},
          "400": {"$ref": "#/components/responses/BadRequest"},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      }
    },
    "/api/jobs/{id}": {
      "get": {
        "tags": ["runs"], "operationId": "getJob", "summary": "A job and its runs",
        "description": "The job created by one POST /api/runs, with a summary of each of its runs.",
        "parameters": [{"$ref": "#/components/parameters/Id"}],
        "responses": {
          "200": {"description": "The job.", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Job"}}}},
          "404": {"$ref": "#/components/responses/NotFound"},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      }
    },
    "/api/runs/{id}": {
      "get": {
        "tags": ["runs"], "operationId": "getRun", "summary": "A run",
        "description": "Status, progress, resolved scenario, metrics, assumption report, error and timings. An ended run never changes: it carries a strong ETag and answers If-None-Match with 304.",
        "parameters": [{"$ref": "#/components/parameters/Id"}, {"$ref": "#/components/parameters/IfNoneMatch"}],
        "responses": {
          "200": {"description": "The run.", "headers": {"ETag": {"$ref": "#/components/headers/ETag"}}, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Run"}}}},
          "304": {"description": "Not modified (If-None-Match matched the ETag).", "headers": {"ETag": {"$ref": "#/components/headers/ETag"}}},
          "404": {"$ref": "#/components/responses/NotFound"},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      },
      "delete": {
        "tags": ["runs"], "operationId": "deleteRun", "summary": "Delete a run",
        "description": "Removes the run and all its data (stopping it first if it runs); the job goes with its last run.",
        "parameters": [{"$ref": "#/components/parameters/Id"}],
        "responses": {
          "204": {"description": "Deleted."},
          "401": {"$ref": "#/components/responses/Unauthorized"},
          "404": {"$ref": "#/components/responses/NotFound"},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      }
    },
    "/api/runs/{id}/series": {
      "get": {
        "tags": ["runs"], "operationId": "getSeries", "summary": "Recorded time series",
        "description": "Columnar JSON for plotting ([t[], col1[], ...]), min/max-decimated to max_points: the window is split into B = max(1, (max_points - 2) / (2 * channels)) buckets and each keeps every channel's minimum and maximum, plus the first and last rows. format=csv gives every row of the window with a header row. Series exist once the run has ended; they never change (strong ETag).",
        "parameters": [
          {"$ref": "#/components/parameters/Id"},
          {"name": "channels", "in": "query", "required": false, "description": "Comma-separated column names (e_q.x) or groups (e_q = e_q.x,e_q.y,e_q.phi); t always comes first. Default: every column.", "schema": {"type": "string", "examples": ["e_q,tau"]}},
          {"name": "t0", "in": "query", "required": false, "description": "Window start (s).", "schema": {"type": "number", "default": 0}},
          {"name": "t1", "in": "query", "required": false, "description": "Window end (s); default the end of the run.", "schema": {"type": "number"}},
          {"name": "max_points", "in": "query", "required": false, "description": "Most rows in the JSON answer.", "schema": {"type": "integer", "minimum": 2, "maximum": 200000, "default": 2000}},
          {"name": "format", "in": "query", "required": false, "description": "json (decimated) or csv (full resolution).", "schema": {"type": "string", "enum": ["json", "csv"], "default": "json"}},
          {"$ref": "#/components/parameters/IfNoneMatch"}
        ],
        "responses": {
          "200": {"description": "The series.", "headers": {"ETag": {"$ref": "#/components/headers/ETag"}}, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Series"}}, "text/csv": {"schema": {"type": "string"}}}},
          "304": {"description": "Not modified (If-None-Match matched the ETag).", "headers": {"ETag": {"$ref": "#/components/headers/ETag"}}},
          "400": {"$ref": "#/components/responses/BadRequest"},
          "404": {"$ref": "#/components/responses/NotFound"},
          "409": {"$ref": "#/components/responses/Conflict"},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      }
    },
    "/api/runs/{id}/cancel": {
      "post": {
        "tags": ["runs"], "operationId": "cancelRun", "summary": "Cancel a run",
        "description": "A queued run is cancelled at once; a running one stops within a grid step. Answers 200 with the cancelled run, or 202 if it has not stopped within the server's cancel wait. An ended run gives 409.",
        "parameters": [{"$ref": "#/components/parameters/Id"}],
        "responses": {
          "200": {"description": "The run is cancelled.", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/RunSummary"}}}},
          "202": {"description": "Cancellation requested; the run is still stopping.", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/RunSummary"}}}},
          "401": {"$ref": "#/components/responses/Unauthorized"},
          "404": {"$ref": "#/components/responses/NotFound"},
          "409": {"$ref": "#/components/responses/Conflict"},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      }
    },
    "/api/compare": {
      "get": {
        "tags": ["runs"], "operationId": "compareRuns", "summary": "Compare runs",
        "description": "Run summaries (with metrics) side by side, and the resolved parameters: the scenario's fields at their JSON pointers and each run's own controller under /controller/..., only those that differ unless all=true.",
        "parameters": [
          {"name": "runs", "in": "query", "required": true, "description": "Comma-separated run ids (at most 20).", "schema": {"type": "string", "examples": ["1,2"]}},
          {"name": "all", "in": "query", "required": false, "description": "Include the parameters that are equal.", "schema": {"type": "boolean", "default": false}}
        ],
        "responses": {
          "200": {"description": "The comparison.", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Comparison"}}}},
          "400": {"$ref": "#/components/responses/BadRequest"},
          "404": {"$ref": "#/components/responses/NotFound"},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      }
    },
    "/api/openapi.json": {
      "get": {
        "tags": ["service"], "operationId": "getOpenApi", "summary": "This description",
        "description": "The OpenAPI 3.1 document of the API.",
        "responses": {
          "200": {"description": "The document.", "content": {"application/json": {"schema": {"type": "object"}}}},
          "default": {"$ref": "#/components/responses/Problem"}
        }
      }
    }
  },
  "components": {
    "securitySchemes": {
      "bearer": {"type": "http", "scheme": "bearer", "description": "Needed for POST and DELETE when the server has a token (always when it binds a non-loopback address)."}
    },
    "parameters": {
      "Id": {"name": "id", "in": "path", "required": true, "description": "Numeric id.", "schema": {"type": "integer", "minimum": 1}},
      "IfNoneMatch": {"name": "If-None-Match", "in": "header", "required": false, "description": "An ETag from an earlier answer.", "schema": {"type": "string"}}
    },
    "headers": {
      "Location": {"description": "The job: /api/jobs/{id}.", "schema": {"type": "string"}},
      "ETag": {"description": "Strong entity tag of an immutable answer.", "schema": {"type": "string"}}
    },
    "responses": {
      "Problem": {"description": "An error.", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "BadRequest": {"description": "Malformed request, JSON or query parameter (urn:nonholo:problem:bad-request, malformed-json, invalid-parameter).", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "Unauthorized": {"description": "Missing or wrong bearer token (urn:nonholo:problem:unauthorized).", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "NotFound": {"description": "No such route or resource (urn:nonholo:problem:not-found).", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "Conflict": {"description": "The run has ended already, or has not ended yet (urn:nonholo:problem:run-finished, run-not-finished).", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "LengthRequired": {"description": "A body without Content-Length (urn:nonholo:problem:length-required).", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "PayloadTooLarge": {"description": "A body over the limit, or a chunked body (urn:nonholo:problem:payload-too-large).", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "UnsupportedMediaType": {"description": "Not application/json, or a content coding (urn:nonholo:problem:unsupported-media-type).", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "Unprocessable": {"description": "The scenario is invalid, exceeds a limit, or reuses an Idempotency-Key (urn:nonholo:problem:invalid-scenario, limit-exceeded, idempotency-key-reused); errors lists each field.", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "QueueFull": {"description": "Too many queued runs (urn:nonholo:problem:queue-full); retry after Retry-After seconds.", "headers": {"Retry-After": {"description": "Seconds.", "schema": {"type": "integer"}}}, "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "Unavailable": {"description": "The server is shutting down (urn:nonholo:problem:unavailable).", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}}
    },
    "schemas": {
      "Problem": {
        "type": "object", "required": ["type", "title", "status", "detail"],
        "description": "RFC 9457 problem details.",
        "properties": {
          "type": {"type": "string", "description": "Stable URI: urn:nonholo:problem:<slug>."},
          "title": {"type": "string"},
          "status": {"type": "integer"},
          "detail": {"type": "string"},
          "errors": {"type": "array", "description": "Each offending field: a JSON pointer into the body, or a query parameter.", "items": {
            "type": "object", "required": ["message"],
            "properties": {"pointer": {"type": "string"}, "parameter": {"type": "string"}, "message": {"type": "string"}}
          }}
        }
      },
      "Health": {
        "type": "object", "required": ["status", "version", "database", "workers", "runs"],
        "properties": {
          "status": {"type": "string", "const": "ok"}, "version": {"type": "string"},
          "database": {"type": "string"}, "workers": {"type": "integer"},
          "runs": {"type": "object", "properties": {"queued": {"type": "integer"}, "running": {"type": "integer"}, "total": {"type": "integer"}}}
        }
      },
      "PresetList": {
        "type": "object", "required": ["presets"],
        "properties": {"presets": {"type": "array", "items": {"type": "object", "required": ["name", "title", "description"], "properties": {
          "name": {"type": "string"}, "title": {"type": "string"}, "description": {"type": "string"}}}}}
      },
      "Scenario": {
        "type": "object", "required": ["plant", "reference", "controllers"],
        "description": "The scenario document (data/presets/paper-cdc2022.json is a full example). Every field except plant.type, reference.type and controllers has a default; unknown fields are refused.",
        "properties": {
          "name": {"type": "string"}, "description": {"type": "string"},
          "plant": {"type": "object", "description": "The true plant, used only to simulate (type wmr)."},
          "nominal": {"type": "object", "description": "What the controllers are told about the plant."},
          "initial": {"type": "object", "description": "q(0) and qdot(0)."},
          "reference": {"type": "object", "description": "circle, line, figure_eight or sinusoid with its own fields."},
          "disturbance": {"type": "object", "description": "tau_d,i = a_i sin(w t + p_i)."},
          "controllers": {"type": "array", "minItems": 1, "items": {"type": "object", "description": "single_stage or double_stage with its gains."}},
          "simulation": {"type": "object", "description": "duration, integrator (dopri5 or rk4), tolerances, record_rate, metrics_rate, budgets."}
        }
      },
      "Status": {"type": "string", "enum": ["queued", "running", "succeeded", "failed", "cancelled", "interrupted"]},
      "RunSummary": {
        "type": "object",
        "required": ["id", "job_id", "name", "controller", "label", "controller_index", "status", "progress", "created_at", "started_at", "finished_at", "metrics", "assumptions", "error", "timings"],
        "properties": {
          "id": {"type": "integer"}, "job_id": {"type": "integer"}, "name": {"type": "string"},
          "controller": {"type": "string"}, "label": {"type": "string"}, "controller_index": {"type": "integer"},
          "status": {"$ref": "#/components/schemas/Status"},
          "progress": {"type": "number", "minimum": 0, "maximum": 1, "description": "Fraction of simulated time done."},
          "created_at": {"type": "string", "format": "date-time"},
          "started_at": {"type": ["string", "null"], "format": "date-time"},
          "finished_at": {"type": ["string", "null"], "format": "date-time"},
          "metrics": {"type": ["object", "null"], "description": "rate, samples, table1 {e_q, e_u, tau}, per-signal metrics, effort."},
          "assumptions": {"type": ["object", "null"], "description": "t_norm, tbar, assumption2_holds, bbar_rank, r, residuals, warnings."},
          "error": {"type": ["object", "null"], "properties": {"reason": {"type": "string"}, "message": {"type": "string"}, "t_reached": {"type": ["number", "null"]}}},
          "timings": {"type": "object", "properties": {"queued_s": {"type": ["number", "null"]}, "run_s": {"type": ["number", "null"]}, "wall_time": {"type": "number"}, "rhs_evals": {"type": "integer"}, "steps": {"type": "integer"}, "rejected_steps": {"type": "integer"}}}
        }
      },
      "Run": {
        "allOf": [{"$ref": "#/components/schemas/RunSummary"}, {
          "type": "object", "required": ["scenario", "series"],
          "properties": {
            "scenario": {"$ref": "#/components/schemas/Scenario"},
            "series": {"type": "object", "properties": {"rate": {"type": "number"}, "rows": {"type": "integer"}, "channels": {"type": "array", "items": {"type": "string"}}, "units": {"type": "array", "items": {"type": "string"}}}}
          }
        }]
      },
      "RunPage": {
        "type": "object", "required": ["runs", "next_cursor"],
        "properties": {"runs": {"type": "array", "items": {"$ref": "#/components/schemas/RunSummary"}}, "next_cursor": {"type": ["string", "null"]}}
      },
      "Job": {
        "type": "object", "required": ["id", "name", "created_at", "status", "run_ids", "compare", "runs"],
        "properties": {
          "id": {"type": "integer"}, "name": {"type": "string"},
          "created_at": {"type": "string", "format": "date-time"},
          "status": {"type": "string", "enum": ["queued", "running", "finished"]},
          "run_ids": {"type": "array", "items": {"type": "integer"}, "description": "One run per controller, in controller order."},
          "compare": {"type": "string", "description": "Dashboard link: /compare?runs=ID1,ID2."},
          "runs": {"type": "array", "items": {"$ref": "#/components/schemas/RunSummary"}}
        }
      },
      "Series": {
        "type": "object", "required": ["run", "rate", "t0", "t1", "window_rows", "rows", "decimated", "columns", "units", "data"],
        "properties": {
          "run": {"type": "integer"}, "rate": {"type": "number"},
          "t0": {"type": "number"}, "t1": {"type": "number"},
          "window_rows": {"type": "integer", "description": "Rows in the window before decimation."},
          "rows": {"type": "integer", "description": "Rows in data."},
          "decimated": {"type": "boolean"},
          "columns": {"type": "array", "items": {"type": "string"}},
          "units": {"type": "array", "items": {"type": "string"}},
          "data": {"type": "array", "items": {"type": "array", "items": {"type": ["number", "null"]}}}
        }
      },
      "Comparison": {
        "type": "object", "required": ["runs", "parameters"],
        "properties": {
          "runs": {"type": "array", "items": {"$ref": "#/components/schemas/RunSummary"}},
          "parameters": {"type": "array", "items": {"type": "object", "required": ["pointer", "values", "differs"], "properties": {
            "pointer": {"type": "string"}, "values": {"type": "array"}, "differs": {"type": "boolean"}}}}
        }
      }
    }
  }
})json";
  return document;
}

void HttpServer::Impl::OpenApi(Exchange& ex) {
  ex.res.status = 200;
  ex.res.set_header("Cache-Control", "no-cache");
  ex.res.set_content(OpenApiDocument(), kJson);
}

}  // namespace nonholo

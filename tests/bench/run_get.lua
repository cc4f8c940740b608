-- wrk script: GET one path (set by the runner through the PATH environment variable), with a
-- Host header the server accepts on loopback; reports the latency percentiles at the end.
local path = os.getenv("BENCH_PATH") or "/api/health"

request = function()
  return wrk.format("GET", path)
end

done = function(summary, latency, requests)
  io.write(string.format("requests/s %.0f\n", summary.requests / (summary.duration / 1e6)))
  for _, p in ipairs({50, 90, 99}) do
    io.write(string.format("p%d_ms %.3f\n", p, latency:percentile(p) / 1000))
  end
  io.write(string.format("errors %d\n", summary.errors.status + summary.errors.connect +
    summary.errors.read + summary.errors.write + summary.errors.timeout))
end

// The server side of a decimated series request for a 20 s run recorded at 1 kHz: reading and
// decoding the stored chunks (from the chunk cache, and from an empty one) with min/max
// decimation, and the chunk codec itself.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <memory>

#include "server/store/series_codec.h"
#include "server/store/store.h"

namespace nonholo {
namespace {

constexpr std::size_t kRows = 20001;  // 20 s at 1 kHz
constexpr int kColumns = 27;          // the single-stage run's recorded columns

Series TwentySeconds() {
  Series s;
  s.rate = 1000;
  for (int c = 0; c < kColumns; ++c) {
    std::string name = "c";
    name += std::to_string(c);
    s.names.push_back(c == 0 ? std::string("t") : name);
    s.units.push_back("");
    std::vector<double> col(kRows);
    for (std::size_t k = 0; k < kRows; ++k) {
      const double t = static_cast<double>(k) / 1000.0;
      col[k] = c == 0 ? t : std::sin(0.3 * c * t) * std::exp(-0.1 * t) + 0.01 * c;
    }
    s.columns.push_back(std::move(col));
  }
  return s;
}

/// A store holding one finished 20 s run.
struct Fixture {
  std::filesystem::path dir = std::filesystem::temp_directory_path() / "nonholo-series-bench";
  std::unique_ptr<Store> store;
  std::int64_t run = 0;
  Series series = TwentySeconds();

  Fixture() {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    store = std::make_unique<Store>((dir / "bench.db").string());
    const NewJob job{.name = "bench",
                     .scenario_json = "{}",
                     .duration = 20,
                     .idempotency_key = {},
                     .runs = {{0, "single_stage", "single"}}};
    run = store->CreateJob(job, 0).run_ids[0];
    store->MarkRunning(run, 0);
    FinishedRun end;
    end.series = &series;
    store->FinishRun(run, end);
  }
  ~Fixture() {
    store.reset();
    std::filesystem::remove_all(dir);
  }
};

Fixture& Shared() {
  static Fixture f;
  return f;
}

/// The server's work for a JSON series request of six channels at max_points = 2000: read the
/// window chunk by chunk and decimate it.
std::size_t DecimateSixChannels(Store& store, std::int64_t run) {
  const std::vector<int> columns = {0, 1, 2, 3, 7, 8, 9};
  MinMaxDecimator decimator(columns.size(), 0, kRows, 2000);
  SeriesCursor cursor(store, run, columns, 0, kRows);
  while (cursor.Next()) decimator.Feed(cursor.row(), cursor.block());
  return decimator.rows().size();
}

void BM_DecimateSixChannelsTo2000(benchmark::State& state) {
  Fixture& f = Shared();
  for (auto _ : state) benchmark::DoNotOptimize(DecimateSixChannels(*f.store, f.run));
}
BENCHMARK(BM_DecimateSixChannelsTo2000)->Unit(benchmark::kMicrosecond);

void BM_DecimateSixChannelsTo2000Uncached(benchmark::State& state) {
  Fixture& f = Shared();
  const std::string path = f.store->path();
  for (auto _ : state) {
    state.PauseTiming();
    f.store = std::make_unique<Store>(path);  // an empty chunk cache
    state.ResumeTiming();
    benchmark::DoNotOptimize(DecimateSixChannels(*f.store, f.run));
  }
}
BENCHMARK(BM_DecimateSixChannelsTo2000Uncached)->Unit(benchmark::kMicrosecond);

void BM_EncodeChunk(benchmark::State& state) {
  const std::vector<double>& col = Shared().series.columns[5];
  const std::span<const double> chunk(col.data(), kChunkRows);
  for (auto _ : state) benchmark::DoNotOptimize(EncodeChunk(chunk));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kChunkRows));
}
BENCHMARK(BM_EncodeChunk)->Unit(benchmark::kMicrosecond);

void BM_DecodeChunk(benchmark::State& state) {
  const std::vector<double>& col = Shared().series.columns[5];
  const std::string blob = EncodeChunk(std::span<const double>(col.data(), kChunkRows));
  std::vector<double> out;
  for (auto _ : state) {
    out.clear();
    DecodeChunk(kChunkFormat, blob, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kChunkRows));
}
BENCHMARK(BM_DecodeChunk)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace nonholo

BENCHMARK_MAIN();

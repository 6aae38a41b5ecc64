// BM_CommitSample: the commit of one sample with its force-indentation curve, as a raster probe
// stores it (Repository::insert_sample: one transaction), the curve 0 or 80 readings long; and
// BM_CommitLine: a continuous scan's line of 150 readings stored in one transaction
// (insert_line). Each on SQLite (a file in the temporary folder, WAL, synchronous NORMAL, the
// default, and FULL) and on PostgreSQL (a throwaway cluster of this run on 127.0.0.1, started
// with tests/support/pg_cluster.sh and fsync on, stopped at exit or by the script's watchdog if
// the run is killed; postgres_nowait: the same server with synchronous_commit off, the round
// trips without the wait for the disk), in the same run. Reports the median and the 99th
// percentile of the commits (counters median_us and p99_us); the PostgreSQL runs are skipped,
// saying why, when no cluster can be started.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "median.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "pg_private_cluster.hpp"
#include "sliding_reading.hpp"

namespace {

using namespace palp;

enum class Backend { kSqliteNormal, kSqliteFull, kPostgres, kPostgresNoWait };

// The run's folder in the temporary folder, removed at exit (after the cluster in it stopped:
// statics go in the reverse order of their making).
struct ScratchFolder {
  std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("palp_bench_storage_" + std::to_string(::getpid()));
  ScratchFolder() { std::filesystem::create_directories(path); }
  ~ScratchFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
};
const std::filesystem::path& scratch() {
  static const ScratchFolder folder;
  return folder.path;
}

// The run's PostgreSQL cluster, started on first use; the reason when it cannot be.
struct PgServer {
  std::unique_ptr<testing::PgPrivateCluster> cluster;
  std::string why_not;
};
PgServer& pg_server() {
  static PgServer server = [] {
    PgServer s;
    try {
      s.cluster =
          std::make_unique<testing::PgPrivateCluster>((scratch() / "pg_state").string(), "PALP_PG_FSYNC=on");
    } catch (const std::exception& e) {
      s.why_not =
          std::string("no PostgreSQL cluster could be started (tests/support/pg_cluster.sh): ") + e.what();
    }
    return s;
  }();
  return server;
}

struct Target {
  std::string path;
  storage::OpenOptions options;
};

// A new database of its own for each benchmark run; nothing when the backend has no server.
std::optional<Target> target_for(Backend backend, const std::string& name, benchmark::State& state) {
  if (backend == Backend::kPostgres || backend == Backend::kPostgresNoWait) {
    PgServer& pg = pg_server();
    if (!pg.cluster) {
      state.SkipWithError(pg.why_not.c_str());
      return std::nullopt;
    }
    // A schema per run: the same tables, apart.
    auto admin = storage::Database::open(pg.cluster->uri());
    admin.connection().exec("CREATE SCHEMA IF NOT EXISTS " + name);
    // synchronous_commit off: a commit that does not wait for its WAL to reach the disk, so
    // that what is left is the round trips to the server.
    return Target{pg.cluster->uri() + "?options=-csearch_path%3D" + name +
                      (backend == Backend::kPostgresNoWait ? "%20-csynchronous_commit%3Doff" : ""),
                  {}};
  }
  Target t{(scratch() / (name + ".db")).string(), {}};
  std::filesystem::remove(t.path);
  t.options.sync_full = backend == Backend::kSqliteFull;
  return t;
}

std::int64_t new_scan(storage::Repository& repo, const std::string& strategy) {
  storage::NewScan scan;
  scan.rig = "bench";
  scan.sample_name = "storage benchmark";
  scan.strategy = strategy;
  scan.config_text = "# benchmark\n";
  scan.planned_points = 1000000;
  return repo.create_scan(scan);
}

// The median and the 99th percentile of the commit times, in microseconds.
void report(benchmark::State& state, std::vector<double> seconds) {
  if (seconds.empty()) return;
  std::sort(seconds.begin(), seconds.end());
  const std::size_t p99 =
      std::min(seconds.size() - 1, static_cast<std::size_t>(std::ceil(0.99 * seconds.size())) - 1);
  state.counters["median_us"] = 1e6 * testing::median(seconds);
  state.counters["p99_us"] = 1e6 * seconds[p99];
}

storage::SampleRecord sample_at(std::int64_t scan_id, int n) {
  storage::SampleRecord s;
  s.scan_id = scan_id;
  s.ix = n % 1000;
  s.iy = n / 1000;
  s.x_mm = 45.0 + s.ix;
  s.y_mm = 19.0 + s.iy;
  s.contact_z_mm = 24.31;
  s.contact_sigma_mm = 0.004;
  s.depth_mm = 0.5;
  s.tau_before_g = {1.0, 2.0, 3.0};
  s.tau_contact_g = {41.0, 42.0, 43.0};
  s.theta_l_rad = 1.047;
  s.delta_rad = 0.0;
  s.force_n = {0.01, 0.02, 0.38};
  s.normal_force_n = 0.38;
  s.stiffness_n_per_mm = 0.76;
  s.modulus_kpa = 92.0;
  s.baseline_n = 0.001;
  s.fit_rms_n = 0.002;
  s.residual = 0.0001;
  s.probe_order = n;
  s.started_s = n;
  s.finished_s = n + 0.8;
  return s;
}

std::vector<storage::CurveReadingRecord> curve_of(int readings) {
  std::vector<storage::CurveReadingRecord> curve;
  curve.reserve(static_cast<std::size_t>(readings));
  for (int i = 0; i < readings; ++i) {
    const double z = 23.8 + 0.0125 * i;
    curve.push_back({0.01 * i, z, {1.0 + i, 2.0 + i, 3.0 + i}, std::max(0.0, 0.76 * (z - 24.31))});
  }
  return curve;
}

std::vector<storage::ReadingRecord> line_readings(int count) {
  std::vector<storage::ReadingRecord> readings;
  readings.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i)
    readings.push_back(testing::sliding_reading(0.02 * i, 45.0 + 0.06 * i, 19.0));
  return readings;
}

const char* name_of(Backend b) {
  switch (b) {
    case Backend::kSqliteNormal: return "sqlite";
    case Backend::kSqliteFull: return "sqlite_full";
    case Backend::kPostgres: return "postgres";
    case Backend::kPostgresNoWait: return "postgres_nowait";
  }
  return "?";
}

// Runs `body`; a storage error ends the benchmark as failed, with its message, rather than the
// whole run (whose clean-up would then not happen).
template <typename Body>
void reporting_errors(benchmark::State& state, Body&& body) {
  try {
    std::forward<Body>(body)();
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}

// `commit(repo, scan_id, n)` timed once an iteration, n = 0, 1, ..., into a new scan of
// `strategy` in a database of its own, `name`; then the median and the p99.
template <typename Commit>
void timed_commits(benchmark::State& state, Backend backend, const std::string& name,
                   const std::string& strategy, Commit&& commit) {
  const auto target = target_for(backend, name + "_" + name_of(backend), state);
  if (!target) return;
  storage::Database db = storage::Database::open(target->path, target->options);
  storage::Repository repo(db);
  const std::int64_t scan_id = new_scan(repo, strategy);
  std::vector<double> seconds;
  int n = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    commit(repo, scan_id, n++);
    const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
    state.SetIterationTime(took.count());
    seconds.push_back(took.count());
  }
  report(state, std::move(seconds));
}

void commit_samples(benchmark::State& state, Backend backend) {
  const int curve_readings = static_cast<int>(state.range(0));
  const auto curve = curve_of(curve_readings);
  timed_commits(state, backend, "bench_sample_" + std::to_string(curve_readings), "raster",
                [&](storage::Repository& repo, std::int64_t scan_id, int n) {
                  benchmark::DoNotOptimize(repo.insert_sample(sample_at(scan_id, n), curve));
                });
}

void commit_lines(benchmark::State& state, Backend backend) {
  const auto readings = line_readings(static_cast<int>(state.range(0)));
  timed_commits(state, backend, "bench_line", "continuous",
                [&](storage::Repository& repo, std::int64_t scan_id, int n) {
                  storage::LineRecord line;
                  line.scan_id = scan_id;
                  line.line_index = n;
                  line.segments = 1;
                  line.started_s = n;
                  line.finished_s = n + 3.0;
                  benchmark::DoNotOptimize(repo.insert_line(line, readings));
                });
}

void BM_CommitSample(benchmark::State& state, Backend backend) {
  reporting_errors(state, [&] { commit_samples(state, backend); });
}
void BM_CommitLine(benchmark::State& state, Backend backend) {
  reporting_errors(state, [&] { commit_lines(state, backend); });
}

void sample_runs(benchmark::internal::Benchmark* b) {
  b->ArgName("curve_readings")
      ->Arg(0)
      ->Arg(80)
      ->Iterations(400)
      ->UseManualTime()
      ->Unit(benchmark::kMicrosecond);
}
void line_runs(benchmark::internal::Benchmark* b) {
  b->ArgName("readings")->Arg(150)->Iterations(200)->UseManualTime()->Unit(benchmark::kMicrosecond);
}

BENCHMARK_CAPTURE(BM_CommitSample, sqlite, Backend::kSqliteNormal)->Apply(sample_runs);
BENCHMARK_CAPTURE(BM_CommitSample, sqlite_full, Backend::kSqliteFull)->Apply(sample_runs);
BENCHMARK_CAPTURE(BM_CommitSample, postgres, Backend::kPostgres)->Apply(sample_runs);
BENCHMARK_CAPTURE(BM_CommitSample, postgres_nowait, Backend::kPostgresNoWait)->Apply(sample_runs);
BENCHMARK_CAPTURE(BM_CommitLine, sqlite, Backend::kSqliteNormal)->Apply(line_runs);
BENCHMARK_CAPTURE(BM_CommitLine, sqlite_full, Backend::kSqliteFull)->Apply(line_runs);
BENCHMARK_CAPTURE(BM_CommitLine, postgres, Backend::kPostgres)->Apply(line_runs);
BENCHMARK_CAPTURE(BM_CommitLine, postgres_nowait, Backend::kPostgresNoWait)->Apply(line_runs);

}  // namespace

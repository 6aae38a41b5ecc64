// BM_Push: `palpate db push`'s work (storage::Pusher) from a rig's SQLite file into a PostgreSQL
// database on this host, into a new schema each run: a raster scan of the paper phantom's 2,106
// samples, each with an 80-reading curve, and a continuous scan of 11,000 readings (44 lines of
// 250). Reports seconds per push and rows per second.
//
// The server: the ctest cluster when PALP_TEST_PG_STATE names one (ctest's fixture), else a
// throwaway cluster of this benchmark (tests/support/pg_cluster.sh, PostgreSQL 15 as run.sh
// installs it), started once and stopped at the end; without either the benchmark is skipped
// with the reason.

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <benchmark/benchmark.h>

#include "palp/storage/database.hpp"
#include "palp/storage/postgres/pg_database.hpp"
#include "palp/storage/push.hpp"
#include "palp/storage/repository.hpp"
#include "pg_private_cluster.hpp"
#include "pg_test_server.hpp"
#include "pushed_scans.hpp"
#include "scratch_dir.hpp"

namespace {

using namespace palp;

// The server the pushes go to, found or started on first use.
class BenchServer {
 public:
  static BenchServer& get() {
    static BenchServer server;
    return server;
  }
  // Empty when there is none; `why` says why.
  const std::string& uri() const { return uri_; }
  const std::string& why() const { return why_; }
  // A new schema, and the URI whose tables go into it.
  std::string new_schema() {
    const std::string name = "palp_bench_" + std::to_string(::getpid()) + "_" + std::to_string(schemas_++);
    admin_->exec("DROP SCHEMA IF EXISTS " + name + " CASCADE; CREATE SCHEMA " + name);
    created_.push_back(name);
    return uri_ + "?options=-csearch_path%3D" + name;
  }
  ~BenchServer() {
    for (const auto& name : created_) {
      try {
        admin_->exec("DROP SCHEMA IF EXISTS " + name + " CASCADE");
      } catch (const std::exception&) {  // NOLINT(bugprone-empty-catch)
        // A server already gone took its schemas with it.
      }
    }
  }
  BenchServer(const BenchServer&) = delete;
  BenchServer& operator=(const BenchServer&) = delete;

 private:
  BenchServer() {
    try {
      uri_ = palp::testing::pg_base_uri();
      if (uri_.empty()) {
        cluster_ = std::make_unique<palp::testing::PgPrivateCluster>(dir_.file("pg_state"));
        uri_ = cluster_->uri();
      }
      admin_ = storage::postgres::connect(uri_, "palpate bench schemas");
    } catch (const std::exception& e) {
      uri_.clear();
      why_ = std::string(
                 "no local PostgreSQL server (set PALP_TEST_PG_STATE to a pg_cluster.sh state folder, or "
                 "install postgresql-15 as run.sh does): ") +
             e.what();
    }
  }
  palp::testing::ScratchDir dir_;
  std::unique_ptr<palp::testing::PgPrivateCluster> cluster_;
  std::unique_ptr<storage::sql::Connection> admin_;
  std::string uri_;
  std::string why_;
  int schemas_ = 0;
  std::vector<std::string> created_;
};

enum class Kind { kRaster, kContinuous };

void BM_Push(benchmark::State& state, Kind kind) {
  BenchServer& server = BenchServer::get();
  if (server.uri().empty()) {
    state.SkipWithError(server.why().c_str());
    return;
  }
  const palp::testing::ScratchDir dir;
  const std::string rig = dir.file("rig.db");
  {
    storage::Database db = storage::Database::open(rig);
    if (kind == Kind::kRaster) {
      palp::testing::store_raster_scan(db, "bench", 81, 2106, 80, storage::ScanStatus::kComplete);
    } else {
      palp::testing::store_continuous_scan(db, "bench", 44, 250, storage::ScanStatus::kComplete);
    }
  }
  storage::Database source = storage::Database::open(rig, {.mode = storage::OpenOptions::Mode::kReadOnly});
  double seconds = 0.0;
  std::int64_t rows = 0;
  std::int64_t readings = 0;
  int runs = 0;
  for (auto _ : state) {
    state.PauseTiming();
    storage::Database lab = storage::Database::open(server.new_schema());
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    const storage::PushPass pass = storage::Pusher(source, lab).push();
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rows = pass.scans.at(0).added.total();
    readings = pass.scans.at(0).added.curve_readings + pass.scans.at(0).added.readings;
    ++runs;
  }
  if (runs > 0) {
    state.counters["rows"] = static_cast<double>(rows);
    state.counters["readings"] = static_cast<double>(readings);
    state.counters["s_per_push"] = seconds / runs;
    state.counters["rows_per_s"] = static_cast<double>(rows) * runs / seconds;
  }
}
// BM_StoreOnServer: what a scan run with `--db postgresql://...` stores on the same server, through
// the repositories: a sample with its 80-reading curve, or a line with its 250 readings, each in
// its transaction. Reports milliseconds per sample or line.
void BM_StoreOnServer(benchmark::State& state, Kind kind) {
  BenchServer& server = BenchServer::get();
  if (server.uri().empty()) {
    state.SkipWithError(server.why().c_str());
    return;
  }
  constexpr int kSamples = 300;
  constexpr int kLines = 44;
  double seconds = 0.0;
  int runs = 0;
  for (auto _ : state) {
    state.PauseTiming();
    storage::Database lab = storage::Database::open(server.new_schema());
    storage::Repository repo(lab);
    const std::int64_t id = repo.create_scan(palp::testing::new_scan("bench", "raster", kSamples));
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    if (kind == Kind::kRaster) {
      palp::testing::store_raster_samples(repo, id, 20, 0, kSamples, 80);
    } else {
      palp::testing::store_lines(repo, id, 0, kLines, 250);
    }
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++runs;
  }
  if (runs > 0) {
    const int groups = kind == Kind::kRaster ? kSamples : kLines;
    state.counters[kind == Kind::kRaster ? "ms_per_sample" : "ms_per_line"] = 1e3 * seconds / (runs * groups);
  }
}
BENCHMARK_CAPTURE(BM_StoreOnServer, sample_with_80_reading_curve, Kind::kRaster)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);
BENCHMARK_CAPTURE(BM_StoreOnServer, line_of_250_readings, Kind::kContinuous)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

BENCHMARK_CAPTURE(BM_Push, raster_2106_samples, Kind::kRaster)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_Push, continuous_11000_readings, Kind::kContinuous)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace

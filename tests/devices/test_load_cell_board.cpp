#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <vector>

#include "fake_transport.hpp"
#include "palp/devices/load_cell_board.hpp"

namespace palp::devices {
namespace {

using namespace std::chrono_literals;
using Chunk = FakeTransport::Chunk;
using ::testing::HasSubstr;

TEST(LoadCellLine, ParsesReadingsInfoAndRejectsJunk) {
  auto r = parse_load_cell_line("1023,-17,2048");
  ASSERT_EQ(r.kind, LoadCellLineKind::kReading);
  EXPECT_EQ(r.counts, (RawCounts{1023, -17, 2048}));
  auto spaced = parse_load_cell_line(" 1 , +2,\t-3 \r");
  ASSERT_EQ(spaced.kind, LoadCellLineKind::kReading);
  EXPECT_EQ(spaced.counts, (RawCounts{1, 2, -3}));
  auto info = parse_load_cell_line("# palpate-hx711x3 1.0 rate=80");
  ASSERT_EQ(info.kind, LoadCellLineKind::kInfo);
  EXPECT_EQ(info.text, "palpate-hx711x3 1.0 rate=80");
  EXPECT_DOUBLE_EQ(*parse_load_cell_rate_hz(info.text), 80.0);
  EXPECT_FALSE(parse_load_cell_rate_hz("rate=fast"));
  for (const char* bad :
       {"", "1,2", "1,2,3,4", "a,b,c", "1,,3", "99999999999,0,0", "1.5,2,3", "1 2 3", ",1,2"})
    EXPECT_EQ(parse_load_cell_line(bad).kind, LoadCellLineKind::kInvalid) << bad;
  EXPECT_EQ(format_load_cell_line({1, -2, 3}), "1,-2,3\r\n");
}

struct Board {
  FakeTransport* fake = nullptr;
  std::shared_ptr<ManualClock> clock = std::make_shared<ManualClock>();
  std::unique_ptr<LoadCellBoard> board;
  explicit Board(const LoadCellOptions& o = {}) {
    auto f = std::make_unique<FakeTransport>("loadcells");
    fake = f.get();
    board = std::make_unique<LoadCellBoard>(std::move(f), clock, o);
  }
  // Readings that arrive one by one, 1 ms (fake time) apart.
  void stream(const std::vector<RawCounts>& readings) {
    for (const auto& r : readings) fake->push(Chunk{format_load_cell_line(r), 1ms});
  }
};

TEST(LoadCellBoard, ConnectSkipsInfoLine) {
  Board b;
  b.fake->push({"# palpate-hx711x3 1.0 rate=80\r\n", "10,20,30\r\n"});
  ASSERT_TRUE(b.board->connect());
  EXPECT_EQ(b.board->info(), "# palpate-hx711x3 1.0 rate=80");
  EXPECT_DOUBLE_EQ(*b.board->reported_rate_hz(), 80.0);
}

TEST(LoadCellBoard, AverageDrainsStaleReadingsAndWaitsForTheSamples) {
  LoadCellOptions o;
  o.calibration[0] = {100.0, 0.5};
  o.calibration[1] = {0.0, -2.0};  // a cell mounted the other way round
  Board b(o);
  b.fake->push(Chunk{"9999,9999,9999\r\n9999,9999,9999\r\n"});  // stale, already buffered
  b.stream({{100, 10, 0}, {200, 20, 0}, {300, 30, 0}});
  auto a = b.board->average(3);
  ASSERT_TRUE(a) << a.error().describe();
  EXPECT_EQ(a->samples, 3);
  EXPECT_DOUBLE_EQ(a->mean_counts(0), 200.0);
  EXPECT_DOUBLE_EQ(a->mean_g(0), 50.0);   // (200 - 100) * 0.5
  EXPECT_DOUBLE_EQ(a->mean_g(1), -40.0);  // 20 * -2
  EXPECT_NEAR(a->std_g(0), 50.0, 1e-9);   // std counts 100 * 0.5
  EXPECT_NEAR(a->std_g(1), 20.0, 1e-9);   // std counts 10 * |-2|
  EXPECT_DOUBLE_EQ(a->std_g(2), 0.0);
  EXPECT_NEAR(a->mean_n()(0), 50.0 * 9.80665e-3, 1e-12);
  // One wait for the three sample periods, then the three readings.
  EXPECT_EQ(b.clock->sleeps(), 1);
  EXPECT_EQ(b.clock->total_slept(), 3 * std::chrono::nanoseconds(12500000));
  EXPECT_THROW((void)b.board->average(0), std::invalid_argument);
}

TEST(LoadCellBoard, TareAndKnownMassCalibration) {
  Board b;
  b.stream({{1000, -50, 7}, {1002, -52, 9}});
  ASSERT_TRUE(b.board->tare(2));
  EXPECT_DOUBLE_EQ(b.board->calibration()[0].offset_counts, 1001.0);
  EXPECT_DOUBLE_EQ(b.board->calibration()[1].offset_counts, -51.0);
  b.stream({{1501, -51, 8}, {1501, -50, 8}});
  auto g = b.board->calibrate_gain(0, 100.0, 2);
  ASSERT_TRUE(g) << g.error().describe();
  EXPECT_DOUBLE_EQ(*g, 0.2);  // 100 g over 500 counts
  b.stream({{2001, -51, 8}});
  auto a = b.board->average(1);
  ASSERT_TRUE(a);
  EXPECT_DOUBLE_EQ(a->mean_g(0), 200.0);
  b.stream({{1001, -51, 8}});
  auto none = b.board->calibrate_gain(1, 50.0, 1);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().kind, DeviceErrorKind::kProtocol);
  EXPECT_THROW((void)b.board->calibrate_gain(3, 50.0, 1), std::invalid_argument);
}

// A clock that raises a stop request once `stop_at` of its time has passed.
class StoppingClock final : public Clock {
 public:
  StoppingClock(std::atomic<bool>& stop, Duration stop_at) : stop_(stop), stop_at_(stop_at) {}
  Duration now() const override { return now_; }
  void sleep_for(Duration d) override {
    now_ += d;
    if (now_ >= stop_at_) stop_ = true;
  }

 private:
  std::atomic<bool>& stop_;
  Duration stop_at_;
  Duration now_{0};
};

std::vector<RawCounts> varying_readings(int n) {
  std::vector<RawCounts> r;
  r.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) r.push_back({100 + i, -i, 7});
  return r;
}

TEST(LoadCellBoard, AStopEndsAnAverageBetweenReadings) {
  // 80 Hz: the first batch of 32 readings waits 0.4 s; the stop comes during the wait for
  // the second batch, so the average ends there, with what it had read said.
  std::atomic<bool> stop{false};
  auto clock = std::make_shared<StoppingClock>(stop, 450ms);
  auto f = std::make_unique<FakeTransport>("loadcells");
  FakeTransport* fake = f.get();
  LoadCellBoard board(std::move(f), clock);
  for (const auto& r : varying_readings(60)) fake->push(Chunk{format_load_cell_line(r), 1ms});
  board.set_stop_request(&stop);
  auto a = board.average(40);
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().kind, DeviceErrorKind::kInterrupted);
  EXPECT_THAT(a.error().message, HasSubstr("after 32 of 40 readings"));
  EXPECT_LE(clock->now(), 450ms + 50ms) << "stopped within a slice of the wait";
  // Without the stop the board reads on.
  stop = false;
  board.set_stop_request(nullptr);
  for (const auto& r : varying_readings(3)) fake->push(Chunk{format_load_cell_line(r), 1ms});
  EXPECT_TRUE(board.average(3));
}

TEST(LoadCellBoard, AStopCutsALongWaitForReadingsShort) {
  // 1 Hz: one batch of 32 readings is a 32 s wait; a stop 2 s into it ends it there.
  std::atomic<bool> stop{false};
  auto clock = std::make_shared<StoppingClock>(stop, 2s);
  LoadCellOptions o;
  o.sample_period = 1s;
  auto f = std::make_unique<FakeTransport>("loadcells");
  LoadCellBoard board(std::move(f), clock, o);
  board.set_stop_request(&stop);
  auto a = board.average(32);
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().kind, DeviceErrorKind::kInterrupted);
  EXPECT_THAT(a.error().message, HasSubstr("after 0 of 32 readings"));
  EXPECT_LE(clock->now(), 2s + 50ms);
}

TEST(LoadCellBoard, SaturationNamesTheChannel) {
  LoadCellOptions o;
  o.adc_min = -2048;
  o.adc_max = 2047;  // a 12-bit board
  Board b(o);
  b.stream({{0, 2047, 0}});
  auto r = b.board->read_raw();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kSaturated);
  EXPECT_THAT(r.error().message, HasSubstr("load cell 2"));
  b.stream({{-2048, 0, 0}});
  EXPECT_EQ(b.board->read_raw().error().kind, DeviceErrorKind::kSaturated);
}

TEST(LoadCellBoard, SilentStreamIsStale) {
  Board b;
  b.fake->push(Chunk{"1,2,3\r\n", 2s});  // later than read_timeout (500 ms)
  auto r = b.board->read_raw();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kStale);
  EXPECT_EQ(r.error().device, "loadcells");
}

// A simulated board behind a socket on an instant clock: its reading is still on its way while
// the host's sleeps run the clock on. Once the reading is overdue the board waits for it on the
// transport rather than running the clock past it into a stale error.
TEST(LoadCellBoard, AStreamedReadingOnItsWayIsWaitedForNotDeclaredStale) {
  Board b;
  ASSERT_TRUE(b.board->start_stream());
  b.fake->push(Chunk{"5,6,7\r\n", 1ms});  // readable only after 1 ms of waiting on the transport
  const auto t0 = b.clock->now();
  auto r = b.board->next_reading();
  ASSERT_TRUE(r) << r.error().describe();
  // Stamped about when it was due (a period after the stream started), not hundreds of ms on.
  const LoadCellOptions o;
  EXPECT_LE(r->arrived - t0, o.sample_period + o.sample_period / 4);
  EXPECT_EQ(r->acted, r->arrived - o.latency);
}

TEST(LoadCellBoard, StuckReadingIsStale) {
  LoadCellOptions o;
  o.stale_repeat_limit = 5;
  Board b(o);
  b.stream(std::vector<RawCounts>(5, RawCounts{7, 7, 7}));
  auto a = b.board->average(5);  // 4 repeats: still fine
  ASSERT_TRUE(a) << a.error().describe();
  b.stream({{7, 7, 7}});
  auto r = b.board->read_raw();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kStale);
  EXPECT_THAT(r.error().message, HasSubstr("repeated"));
}

TEST(LoadCellBoard, GarbageLinesSkippedButOnlyGarbageIsProtocolError) {
  LoadCellOptions o;
  o.max_invalid_lines = 3;
  Board b(o);
  b.fake->push({"1,2\r\n", "\xff\xfe\r\n", "5,6,7\r\n"});
  auto r = b.board->read_raw();
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, (RawCounts{5, 6, 7}));
  b.fake->push({"x\r\n", "y\r\n", "z\r\n", "1,1,1\r\n"});
  auto bad = b.board->read_raw();
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().kind, DeviceErrorKind::kProtocol);
}

TEST(LoadCellBoard, DisconnectIsTyped) {
  Board b;
  b.fake->push(Chunk::drop());
  auto r = b.board->read_raw();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kDisconnected);
}

}  // namespace
}  // namespace palp::devices

#include <gtest/gtest.h>

#include "fake_transport.hpp"
#include "palp/devices/transport.hpp"

namespace palp::devices {
namespace {

using namespace std::chrono_literals;

TEST(LineFramer, SplitsMergedAndJoinsSplitLines) {
  LineFramer f;
  f.feed("ok\r\nerr");
  ASSERT_TRUE(f.has_line());
  EXPECT_EQ(f.pop(), "ok");
  EXPECT_FALSE(f.has_line());
  EXPECT_EQ(f.partial(), "err");
  f.feed("or:9\n<Idle|MPos:0,0,0>\r\n\r\n");
  EXPECT_EQ(f.pop(), "error:9");
  EXPECT_EQ(f.pop(), "<Idle|MPos:0,0,0>");
  EXPECT_FALSE(f.has_line());  // empty lines skipped
}

TEST(LineFramer, DropsGarbageBytesAndOverlongLines) {
  LineFramer f(16);
  f.feed(std::string("o\x01k\xff\x00\r\n", 7));
  EXPECT_EQ(f.pop(), "ok");
  f.feed(std::string(40, 'x') + "\nok\n");
  EXPECT_EQ(f.pop(), "ok");
  EXPECT_FALSE(f.has_line());
  EXPECT_EQ(f.discarded_lines(), 1u);
  EXPECT_GE(f.dropped_bytes(), 40u);
}

TEST(FakeTransport, RepliesToLinesAndBytes) {
  FakeTransport t("stage");
  t.expect_line("G4 P0", {"ok\r\n"}).on_byte('?', {"<Idle|MPos:1,2,3>\r\n"});
  ASSERT_TRUE(t.write_line("G4 P0"));
  ASSERT_TRUE(t.write_byte('?'));
  EXPECT_EQ(*t.read_line(10ms), "ok");
  EXPECT_EQ(*t.read_line(10ms), "<Idle|MPos:1,2,3>");
  ASSERT_TRUE(t.write_line("G4 P0"));  // expectation consumed: unmatched now
  EXPECT_EQ(t.unmatched().size(), 1u);
  auto r = t.read_line(50ms);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kTimeout);
  EXPECT_EQ(t.elapsed(), 50ms);  // only the waiting read consumed fake time
}

TEST(FakeTransport, DelaysAreFakeTimeAndSplitsReassemble) {
  FakeTransport t;
  t.push(
      {FakeTransport::Chunk{"o", 0ms}, FakeTransport::Chunk{"k\r", 100ms}, FakeTransport::Chunk{"\n", 0ms}});
  auto r = t.read_line(60ms);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kTimeout);
  auto r2 = t.read_line(60ms);
  ASSERT_TRUE(r2);
  EXPECT_EQ(*r2, "ok");
  EXPECT_EQ(t.elapsed(), 100ms);
}

TEST(FakeTransport, TrickledBytesDoNotExtendTheDeadline) {
  FakeTransport t;
  for (int i = 0; i < 100; ++i) t.push(FakeTransport::Chunk{"x", 3ms});  // never a line end
  auto r = t.read_line(20ms);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kTimeout);
  EXPECT_EQ(t.elapsed(), 20ms);        // the call ended at its deadline
  EXPECT_EQ(t.pending_chunks(), 94u);  // six bytes came within it, the rest still trickles
}

TEST(FakeTransport, DisconnectDeliversBufferedThenFails) {
  FakeTransport t;
  t.push({FakeTransport::Chunk{"a\nb\n"}, FakeTransport::Chunk::drop()});
  EXPECT_EQ(*t.read_line(1ms), "a");
  EXPECT_EQ(*t.read_line(1ms), "b");
  auto r = t.read_line(1ms);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kDisconnected);
  EXPECT_FALSE(t.write_line("x"));
  t.on_reconnect({"hello\n"});
  ASSERT_TRUE(t.reconnect());
  EXPECT_EQ(*t.read_line(1ms), "hello");
  t.refuse_reconnect(true);
  EXPECT_EQ(t.reconnect().error().kind, DeviceErrorKind::kConnectFailed);
}

TEST(FakeTransport, DrainDiscardsBufferedButNotDelayed) {
  FakeTransport t;
  t.push({FakeTransport::Chunk{"1,2,3\n4,5,6\n7,8"}, FakeTransport::Chunk{",9\n10,11,12\n", 5ms}});
  const auto stale = t.drain();
  ASSERT_EQ(stale.size(), 2u);
  EXPECT_EQ(stale[1], "4,5,6");
  // The partial "7,8" was dropped with the stale data; the continuation ",9" is garbage
  // to a parser, and the next full line is intact.
  EXPECT_EQ(*t.read_line(10ms), ",9");
  EXPECT_EQ(*t.read_line(10ms), "10,11,12");
}

TEST(FakeTransport, FailWritesAfter) {
  FakeTransport t;
  t.fail_writes_after(1);
  EXPECT_TRUE(t.write_line("a"));
  auto s = t.write_line("b");
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kDisconnected);
  EXPECT_FALSE(t.is_open());
}

}  // namespace
}  // namespace palp::devices

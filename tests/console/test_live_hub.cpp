// The live events: gathered and sent at most once per flush, and a client that stops reading
// is dropped once its queue is full, without ever blocking the scan that produces the events.

#include <gtest/gtest.h>

#include <atomic>
#include <memory>

#include <nlohmann/json.hpp>

#include "palp/console/control_lease.hpp"
#include "palp/console/live_hub.hpp"

namespace palp::console {
namespace {

class QueueClient : public LiveClient {
 public:
  explicit QueueClient(std::size_t limit) : queue(limit) {}
  bool offer(const LiveMessage& m) override { return queue.push(m); }
  void drop() override { dropped = true; }
  BoundedQueue queue;
  bool dropped = false;
};

TEST(LiveHub, GathersEventsIntoOneMessagePerKindPerFlush) {
  LiveHub hub;
  auto client = std::make_shared<QueueClient>(100);
  hub.subscribe(client);
  EXPECT_EQ(hub.flush(), 0u);  // nothing happened
  for (int i = 0; i < 50; ++i) {
    hub.sample(3, {{"ix", i}});
    hub.progress(3, {{"done", i + 1}, {"planned", 50}});
  }
  hub.state(3, "running");
  EXPECT_EQ(hub.flush(), 3u);
  ASSERT_EQ(client->queue.size(), 3u);
  const auto samples = nlohmann::json::parse(**client->queue.pop());
  EXPECT_EQ(samples["type"], "sample");
  EXPECT_EQ(samples["samples"].size(), 50u);
  const auto progress = nlohmann::json::parse(**client->queue.pop());
  EXPECT_EQ(progress["done"], 50);  // only the latest
  EXPECT_EQ(nlohmann::json::parse(**client->queue.pop())["state"], "running");
}

TEST(LiveHub, DropsAClientThatStopsReadingAndKeepsTheOthers) {
  LiveHub hub;
  auto stalled = std::make_shared<QueueClient>(4);  // never drained
  auto reader = std::make_shared<QueueClient>(4);
  hub.subscribe(stalled);
  hub.subscribe(reader);
  for (int i = 0; i < 10; ++i) {
    hub.sample(1, {{"ix", i}});
    hub.flush();
    while (reader->queue.pop()) {
    }
  }
  EXPECT_TRUE(stalled->dropped);
  EXPECT_FALSE(reader->dropped);
  EXPECT_EQ(hub.client_count(), 1u);
  EXPECT_EQ(stalled->queue.size(), 4u);  // bounded: it never grew past its limit
}

TEST(ControlLease, OneClientControlsUntilItFallsSilent) {
  ControlLease lease(std::chrono::seconds(10));
  const auto t0 = ControlLease::Clock::now();
  EXPECT_TRUE(lease.claim("A", t0));
  EXPECT_FALSE(lease.claim("B", t0 + std::chrono::seconds(5)));
  lease.touch("A", t0 + std::chrono::seconds(8));
  EXPECT_FALSE(lease.claim("B", t0 + std::chrono::seconds(15)));
  EXPECT_TRUE(lease.claim("B", t0 + std::chrono::seconds(19)));
  EXPECT_FALSE(lease.holds("A", t0 + std::chrono::seconds(19)));
}

}  // namespace
}  // namespace palp::console

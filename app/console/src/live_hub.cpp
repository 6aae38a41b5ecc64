#include "palp/console/live_hub.hpp"

#include <algorithm>
#include <utility>

namespace palp::console {

using nlohmann::json;

bool BoundedQueue::push(LiveMessage m) {
  std::lock_guard lock(mutex_);
  if (queue_.size() >= limit_) return false;
  queue_.push_back(std::move(m));
  return true;
}

std::optional<LiveMessage> BoundedQueue::pop() {
  std::lock_guard lock(mutex_);
  if (queue_.empty()) return std::nullopt;
  LiveMessage m = std::move(queue_.front());
  queue_.pop_front();
  return m;
}

std::size_t BoundedQueue::size() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

void LiveHub::subscribe(const std::shared_ptr<LiveClient>& client) {
  std::lock_guard lock(mutex_);
  clients_.push_back(client);
}

void LiveHub::unsubscribe(const LiveClient* client) {
  std::lock_guard lock(mutex_);
  std::erase_if(clients_, [client](const auto& c) { return c.get() == client; });
}

void LiveHub::clear() {
  std::lock_guard lock(mutex_);
  clients_.clear();
}

std::size_t LiveHub::client_count() const {
  std::lock_guard lock(mutex_);
  return clients_.size();
}

void LiveHub::sample(std::int64_t scan_id, json sample) {
  std::lock_guard lock(mutex_);
  pending_.scan_id = scan_id;
  pending_.samples.push_back(std::move(sample));
}

void LiveHub::progress(std::int64_t scan_id, json progress) {
  std::lock_guard lock(mutex_);
  pending_.scan_id = scan_id;
  pending_.progress = std::move(progress);
}

void LiveHub::state(std::int64_t scan_id, const std::string& state) {
  std::lock_guard lock(mutex_);
  pending_.scan_id = scan_id;
  pending_.state = state;
}

void LiveHub::alarm(std::int64_t scan_id, const std::string& kind, const std::string& message) {
  std::lock_guard lock(mutex_);
  pending_.scan_id = scan_id;
  pending_.alarms.push_back({{"type", "alarm"}, {"scan_id", scan_id}, {"kind", kind}, {"message", message}});
}

void LiveHub::event(std::int64_t scan_id, const std::string& at, const std::string& level,
                    const std::string& kind, const std::string& message) {
  std::lock_guard lock(mutex_);
  pending_.scan_id = scan_id;
  pending_.events.push_back({{"at", at}, {"level", level}, {"kind", kind}, {"message", message}});
}

void LiveHub::map_ready(std::int64_t scan_id, std::int64_t samples) {
  std::lock_guard lock(mutex_);
  pending_.scan_id = scan_id;
  pending_.map_samples = samples;
}

void LiveHub::rig_reading(json reading) {
  std::lock_guard lock(mutex_);
  auto& readings = pending_.rig_readings;
  if (readings.size() >= kMaxRigReadings) readings.erase(readings.begin());
  readings.push_back(std::move(reading));
}

std::size_t LiveHub::flush() {
  std::vector<LiveMessage> messages;
  std::vector<std::shared_ptr<LiveClient>> clients;
  {
    std::lock_guard lock(mutex_);
    Pending p = std::exchange(pending_, Pending{});
    clients = clients_;
    const auto add = [&messages](const json& j) {
      messages.push_back(std::make_shared<std::string>(j.dump()));
    };
    if (!p.rig_readings.empty()) add({{"type", "rig"}, {"readings", std::move(p.rig_readings)}});
    if (p.scan_id) {
      const std::int64_t id = *p.scan_id;
      // Events first, so that the log shows a stop before the state that follows from it.
      if (!p.events.empty()) add({{"type", "event"}, {"scan_id", id}, {"events", std::move(p.events)}});
      if (!p.samples.empty()) add({{"type", "sample"}, {"scan_id", id}, {"samples", std::move(p.samples)}});
      if (p.progress) {
        json j = std::move(*p.progress);
        j["type"] = "progress";
        j["scan_id"] = id;
        add(j);
      }
      for (const auto& a : p.alarms) add(a);
      if (p.state) add({{"type", "state"}, {"scan_id", id}, {"state", *p.state}});
      if (p.map_samples) add({{"type", "map"}, {"scan_id", id}, {"samples", *p.map_samples}});
    }
    if (messages.empty()) return 0;
  }
  std::vector<const LiveClient*> behind;
  for (const auto& client : clients) {
    for (const auto& m : messages) {
      if (!client->offer(m)) {
        behind.push_back(client.get());
        client->drop();
        break;
      }
    }
  }
  for (const LiveClient* c : behind) unsubscribe(c);
  return messages.size();
}

}  // namespace palp::console

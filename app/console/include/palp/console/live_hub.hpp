#pragma once
// What the WebSocket /api/live pushes: the scan's events gathered as they happen and sent to
// every client at most once per period, one JSON message per kind:
//   {"type":"sample","scan_id":N,"samples":[{ix,iy,x_mm,y_mm,stiffness_n_per_mm,normal_force_n,flags}]}
//   {"type":"progress","scan_id":N,"done","planned","physical_elapsed_s","wall_elapsed_s","points_per_s","eta_s"}
//   {"type":"state","scan_id":N,"state":"running|paused|complete|interrupted|failed"}
//   {"type":"alarm","scan_id":N,"kind","message"}   device failures, safety aborts
//   {"type":"event","scan_id":N,"events":[{at,level,kind,message}]}   the events log
//   {"type":"map","scan_id":N,"samples":K}   the map image has new samples (GET map.png)
//   {"type":"rig","readings":[{time_s,tip_force_n,position_mm,moving}]}   the forces a jog sensed
//     since the last message (at most kMaxRigReadings, the latest), scan or none
// Producers (the scan) never wait for a client: each client has a bounded queue, and one
// that falls that far behind is dropped.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace palp::console {

using LiveMessage = std::shared_ptr<const std::string>;

// One connected client, as the hub sees it.
class LiveClient {
 public:
  virtual ~LiveClient() = default;
  // Queues a message for sending, never blocking. False: the client is too far behind (or
  // gone) and is to be dropped.
  virtual bool offer(const LiveMessage& message) = 0;
  // Closes the connection (the hub dropped it).
  virtual void drop() = 0;
};

// A FIFO of at most `limit` messages: push fails, rather than grows, when full.
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t limit) : limit_(limit) {}
  bool push(LiveMessage m);
  std::optional<LiveMessage> pop();
  std::size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::deque<LiveMessage> queue_;
  std::size_t limit_;
};

class LiveHub {
 public:
  void subscribe(const std::shared_ptr<LiveClient>& client);
  void unsubscribe(const LiveClient* client);
  std::size_t client_count() const;
  // Forgets every client (the server is shutting down).
  void clear();

  // From the scan (any thread); cheap, never blocks on a client.
  void sample(std::int64_t scan_id, nlohmann::json sample);
  void progress(std::int64_t scan_id, nlohmann::json progress);
  void state(std::int64_t scan_id, const std::string& state);
  void alarm(std::int64_t scan_id, const std::string& kind, const std::string& message);
  void event(std::int64_t scan_id, const std::string& at, const std::string& level, const std::string& kind,
             const std::string& message);
  void map_ready(std::int64_t scan_id, std::int64_t samples);
  // From a jog of the rig panel, of no scan.
  void rig_reading(nlohmann::json reading);
  static constexpr std::size_t kMaxRigReadings = 256;

  // Sends what gathered since the last flush to every client (one message per kind), drops
  // the clients that cannot take it; returns how many messages were sent to each client.
  std::size_t flush();

 private:
  struct Pending {
    std::optional<std::int64_t> scan_id;
    nlohmann::json samples = nlohmann::json::array();
    std::optional<nlohmann::json> progress;
    std::optional<std::string> state;
    std::vector<nlohmann::json> alarms;
    nlohmann::json events = nlohmann::json::array();
    std::optional<std::int64_t> map_samples;
    nlohmann::json rig_readings = nlohmann::json::array();
  };
  mutable std::mutex mutex_;
  Pending pending_;
  std::vector<std::shared_ptr<LiveClient>> clients_;
};

}  // namespace palp::console

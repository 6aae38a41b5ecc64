#pragma once
// The console's share of the process's file descriptors. Connections are capped (a slot per
// open connection, HTTP or WebSocket) so that the running scan keeps descriptors for its
// database, devices and map files; and when the process has none left (EMFILE, ENFILE) the
// listener waits, longer each time, instead of retrying at once.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <memory>

namespace palp::console {

// Descriptors kept for everything but connections: the database and its journal files, the
// devices, the map images, the rig lock, the listener itself.
inline constexpr std::size_t kReservedDescriptors = 64;

// The cap used when none is given: half the descriptor limit (RLIMIT_NOFILE) but at most 256,
// and no more than the limit less kReservedDescriptors (at least 4).
std::size_t default_max_connections();

class ConnectionSlots {
 public:
  explicit ConnectionSlots(std::size_t limit) : limit_(limit) {}

  // Held by a connection for as long as it is open.
  class Slot {
   public:
    explicit Slot(ConnectionSlots& owner) : owner_(&owner) {}
    ~Slot() {
      if (owner_ != nullptr) owner_->in_use_.fetch_sub(1);
    }
    Slot(Slot&& other) noexcept : owner_(other.owner_) { other.owner_ = nullptr; }
    Slot& operator=(Slot&&) = delete;
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;

   private:
    ConnectionSlots* owner_;
  };

  // A slot, or nullptr when `limit` connections are open.
  std::unique_ptr<Slot> try_take();
  std::size_t in_use() const { return in_use_.load(); }
  std::size_t limit() const { return limit_; }

 private:
  std::size_t limit_;
  std::atomic<std::size_t> in_use_{0};
};

// The wait before the next accept after one failed for want of descriptors: 10 ms, doubling
// to 1 s; an accept that succeeds starts again at 10 ms.
class AcceptBackoff {
 public:
  std::chrono::milliseconds next();
  void reset() { wait_ = std::chrono::milliseconds(0); }

 private:
  std::chrono::milliseconds wait_{0};
};

}  // namespace palp::console

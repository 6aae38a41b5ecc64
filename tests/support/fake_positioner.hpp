#pragma once
// A Positioner test double: an ideal stage that is wherever it was last sent, at once.
// Travel and max rates are given; it refuses what a controller refuses before moving
// (kLimit: a target outside the travel, a feed that is not positive; kPositionLost after
// emergency_stop() until home(), which puts it at the travel's minimum) and records every
// move, so scan code can be driven and checked without any controller protocol.
//
//   FakePositioner stage({0, 0, 0}, {0.1, 0.1, 0.05}, {1000, 1000, 500});
//   stage.on_moved([&](const core::Vector3& p_S_m) { ... });  // e.g. a simulated contact

#include <functional>
#include <optional>
#include <vector>

#include "palp/devices/positioner.hpp"

namespace palp::devices {

class FakePositioner final : public Positioner {
 public:
  struct Move {
    core::Vector3 target_m = core::Vector3::Zero();  // absolute, frame S
    double feed_mm_per_min = 0.0;
    bool relative = false;  // asked for as move_by
  };

  FakePositioner(const core::Vector3& min_m, const core::Vector3& max_m,
                 const core::Vector3& max_rate_mm_per_min,
                 const core::Vector3& start_m = core::Vector3::Zero());

  // Positioner
  Status connect() override;
  Expected<core::Vector3> position_m() override;
  Status move_to(const core::Vector3& p_S_m, double feed_mm_per_min) override;
  Status move_by(const core::Vector3& d_S_m, double feed_mm_per_min) override;
  // A started move is over at once, as every move of this fake: report() says Idle there.
  Status start_move_to(const core::Vector3& p_S_m, double feed_mm_per_min) override;
  Expected<StageReport> report() override;
  Status halt() override;
  std::pair<core::Vector3, core::Vector3> travel_m() const override { return {min_m_, max_m_}; }
  core::Vector3 max_rate_mm_per_min() const override { return max_rate_mm_per_min_; }
  Status feed_hold() override;
  Status resume() override;
  Status home() override;
  Status unlock() override;
  Status emergency_stop() override;
  std::uint64_t holds_seen() const override { return holds_seen_; }
  Expected<bool> poll_hold() override;
  void set_hold_observer(HoldObserver* observer) override { observer_ = observer; }
  void set_stop_request(const std::atomic<bool>* stop) override { stop_ = stop; }
  // A move asked for while *request is true stops the stage first (emergency_stop(), counted).
  void set_emergency_request(const std::atomic<bool>* request) override { emergency_ = request; }

  // The operator presses feed hold / cycle start (e.g. from on_moved, i.e. during a move):
  // counted and told to the observer as a controller's report would be. A move asked for
  // while held runs once the operator releases, which this fake does at once (observer
  // told), unless a stop is requested: then the move is abandoned (kInterrupted, not moved).
  void operator_hold();
  void operator_release();

  // Called after every completed move with the new position.
  void on_moved(std::function<void(const core::Vector3& p_S_m)> f) { on_moved_ = std::move(f); }
  // The next call fails with `e` (once).
  void fail_next(DeviceError e) { fail_next_ = std::move(e); }

  const core::Vector3& p_S_m() const { return p_S_m_; }
  const std::vector<Move>& moves() const { return moves_; }
  int connects() const { return connects_; }
  int feed_holds() const { return feed_holds_; }
  int resumes() const { return resumes_; }
  int homes() const { return homes_; }
  int unlocks() const { return unlocks_; }
  int emergency_stops() const { return emergency_stops_; }
  int halts() const { return halts_; }
  bool held() const { return held_; }
  bool position_lost() const { return position_lost_; }

 private:
  std::optional<DeviceError> take_failure();
  Status move(const core::Vector3& target_m, double feed_mm_per_min, bool relative);

  core::Vector3 min_m_, max_m_, max_rate_mm_per_min_, p_S_m_;
  std::function<void(const core::Vector3&)> on_moved_;
  std::optional<DeviceError> fail_next_;
  std::vector<Move> moves_;
  int halts_ = 0;
  int connects_ = 0, feed_holds_ = 0, resumes_ = 0, homes_ = 0, unlocks_ = 0, emergency_stops_ = 0;
  bool held_ = false;
  bool position_lost_ = false;
  std::uint64_t holds_seen_ = 0;
  HoldObserver* observer_ = nullptr;
  const std::atomic<bool>* stop_ = nullptr;
  const std::atomic<bool>* emergency_ = nullptr;
};

}  // namespace palp::devices

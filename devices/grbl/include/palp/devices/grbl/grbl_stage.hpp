#pragma once
// The XYZ stage carrying the sample as a GRBL 1.1 controller: the Positioner of this rig
// (positioner.hpp). Machine position (MPos) is the stage frame S (core/notation.hpp). The
// API is in metres; millimetres only at the GRBL edge (feed keeps its unit suffix).
// controller() exposes the GRBL specifics ($$ settings, status reports, jog) to code that
// speaks GRBL on purpose, such as the `palpate stage` command.

#include <memory>
#include <string_view>

#include "palp/core/types.hpp"
#include "palp/devices/clock.hpp"
#include "palp/devices/grbl/grbl_controller.hpp"
#include "palp/devices/positioner.hpp"
#include "palp/devices/transport_factory.hpp"

namespace palp::devices::grbl {

struct GrblStageOptions {
  GrblControllerOptions grbl = default_grbl();  // device "stage", TravelSpan::kPositive
  double default_feed_mm_per_min = 600.0;

  static GrblControllerOptions default_grbl() {
    GrblControllerOptions o;
    o.device = "stage";
    o.travel_span = TravelSpan::kPositive;
    return o;
  }
};

class GrblStage final : public Positioner {
 public:
  GrblStage(std::unique_ptr<LineTransport> transport, std::shared_ptr<Clock> clock,
            GrblStageOptions options = {});

  // Soft reset, banner, boot-alarm policy, `$$` (GrblController::connect).
  Status connect() override { return grbl_.connect(); }
  // From MPos.
  Expected<core::Vector3> position_m() override;
  Status move_to(const core::Vector3& p_S_m, double feed_mm_per_min) override;
  Status move_to(const core::Vector3& p_S_m) { return move_to(p_S_m, options_.default_feed_mm_per_min); }
  Status move_by(const core::Vector3& d_S_m, double feed_mm_per_min) override;
  Status move_by(const core::Vector3& d_S_m) { return move_by(d_S_m, options_.default_feed_mm_per_min); }
  Status start_move_to(const core::Vector3& p_S_m, double feed_mm_per_min) override;
  // '?' and its report; Run/Jog/Home are kMoving, Hold/Door kHeld.
  Expected<StageReport> report() override;
  Status halt() override { return grbl_.halt(); }
  // From $130-$132 and the TravelSpan.
  std::pair<core::Vector3, core::Vector3> travel_m() const override;
  // $110-$112.
  core::Vector3 max_rate_mm_per_min() const override;
  Status feed_hold() override { return grbl_.feed_hold(); }
  Status resume() override { return grbl_.resume(); }
  Status home() override { return grbl_.home(); }
  Status unlock() override { return grbl_.unlock(); }
  Status emergency_stop() override { return grbl_.emergency_stop(); }
  std::uint64_t holds_seen() const override { return grbl_.holds_seen(); }
  // '?' and its report.
  Expected<bool> poll_hold() override;
  void set_hold_observer(HoldObserver* observer) override { grbl_.set_hold_observer(observer); }
  void set_stop_request(const std::atomic<bool>* stop) override { grbl_.set_stop_request(stop); }
  void set_emergency_request(const std::atomic<bool>* request) override {
    grbl_.set_emergency_request(request);
  }

  GrblController& controller() { return grbl_; }
  const GrblStageOptions& options() const { return options_; }

 private:
  GrblStageOptions options_;
  GrblController grbl_;
};

// Opens the transport `opener` makes of `uri` (device "stage") and connects. Clock: the
// opener's for the device (a simulator's for `sim`), else `clock` (steady when null).
// Throws core::ConfigError on a malformed URI; device failures come back as the error.
Expected<std::unique_ptr<GrblStage>> open_grbl_stage(
    std::string_view uri, GrblStageOptions options = {}, const std::shared_ptr<Clock>& clock = nullptr,
    const TransportOpener& opener = default_transport_opener());

}  // namespace palp::devices::grbl

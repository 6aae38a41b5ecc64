#pragma once
// The XYZ stage carrying the sample: a GRBL 1.1 controller whose machine position (MPos)
// is the stage frame S (core/notation.hpp). The API is in metres; millimetres and mm/min
// only at the GRBL edge (feed keeps its unit suffix).

#include <memory>
#include <string_view>

#include "palp/core/types.hpp"
#include "palp/devices/clock.hpp"
#include "palp/devices/grbl_controller.hpp"

namespace palp::devices {

struct StageOptions {
  GrblControllerOptions grbl = default_grbl();  // device "stage", TravelSpan::kPositive
  double default_feed_mm_per_min = 600.0;

  static GrblControllerOptions default_grbl() {
    GrblControllerOptions o;
    o.device = "stage";
    o.travel_span = TravelSpan::kPositive;
    return o;
  }
};

class Stage {
 public:
  Stage(std::unique_ptr<LineTransport> transport, std::shared_ptr<Clock> clock, StageOptions options = {});

  Status connect() { return grbl_.connect(); }
  // p_SO_S: the stage's position (MPos) in metres.
  Expected<core::Vector3> position_m();
  // Absolute move of all three axes (metres, stage frame S), waits until done.
  Status move_to(const core::Vector3& p_S_m, double feed_mm_per_min);
  Status move_to(const core::Vector3& p_S_m) { return move_to(p_S_m, options_.default_feed_mm_per_min); }
  // Relative move (metres), waits until done.
  Status move_by(const core::Vector3& d_S_m, double feed_mm_per_min);
  Status move_by(const core::Vector3& d_S_m) { return move_by(d_S_m, options_.default_feed_mm_per_min); }
  Status home() { return grbl_.home(); }
  Status unlock() { return grbl_.unlock(); }
  Status emergency_stop() { return grbl_.emergency_stop(); }
  // Travel range per axis in metres: {min, max}.
  std::pair<core::Vector3, core::Vector3> travel_m() const;

  GrblController& controller() { return grbl_; }
  const StageOptions& options() const { return options_; }

 private:
  StageOptions options_;
  GrblController grbl_;
};

// Opens the transport named by `uri` (device "stage") and connects. Clock: the
// simulator's for `sim`, else `clock` (steady when null). Throws core::ConfigError on a
// malformed URI; device failures come back as the error.
Expected<std::unique_ptr<Stage>> open_stage(std::string_view uri, StageOptions options = {},
                                            std::shared_ptr<Clock> clock = nullptr);

}  // namespace palp::devices

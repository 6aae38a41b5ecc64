#pragma once
// What a configuration may ask of a GRBL controller and of a load-cell board. Every config
// reader (the scan's, the simulated world's) holds its keys to these ranges, so that a value
// that would make a plan absurd (a feed of 1e-300 mm/min, a step GRBL cannot make, a reading
// every 30 years) is refused with its key before anything runs, rather than failing at the
// device after a scan has started.

namespace palp::devices {

// GRBL takes and reports positions with three decimals: a step or distance below this does
// not move the machine.
inline constexpr double kGrblResolutionMm = 0.001;
// Travel limits within +-100 m: beyond any lab stage, and a G-code line stays short.
inline constexpr double kGrblMaxPositionMm = 100000.0;
// Feeds and max rates ($110-$112).
inline constexpr double kGrblMinFeedMmPerMin = 1.0;
inline constexpr double kGrblMaxFeedMmPerMin = 100000.0;
// Accelerations ($120-$122).
inline constexpr double kGrblMinAccelerationMmPerS2 = 1.0;
inline constexpr double kGrblMaxAccelerationMmPerS2 = 100000.0;
// Load-cell readings per second (an HX711 gives 10 or 80).
inline constexpr double kLoadCellMinRateHz = 1.0;
inline constexpr double kLoadCellMaxRateHz = 1000.0;

}  // namespace palp::devices

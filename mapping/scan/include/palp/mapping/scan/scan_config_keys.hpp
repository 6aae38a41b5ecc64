#pragma once
// The key lists of the scan's own tables ([region], [probe], [tare], [scan], [calibration],
// [continuous]; the rig's are rig_config_keys.hpp, [adaptive]'s adaptive_config.cpp): name,
// type, unit, range, default, doc. Each default is written here once: the structs of
// scan_config.hpp initialise their members from these keys, the reader (scan_config.cpp)
// takes an absent key's default from them, and docs/configuration-reference.md prints them.
// No toml++ here.

#include <string_view>

#include "palp/config/key_list.hpp"
#include "palp/devices/motion_limits.hpp"
#include "palp/mapping/rig/rig_config_keys.hpp"

namespace palp::scan {

// No motion step or distance of the probe cycle (probe.approach_step_mm, depth_mm,
// clearance_mm, search_range_mm) may be below what the stage can move.
inline constexpr double kStageResolutionMm = devices::kGrblResolutionMm;
// The fastest slide of a continuous scan (continuous.speed_mm_per_s): the load cells' 80 Hz
// then give a reading every 1.25 mm, already more than a 1 mm grid step.
inline constexpr double kMaxSlidingSpeedMmPerS = 100.0;
// The longest scan.max_hold_s: a day.
inline constexpr double kMaxHoldLimitS = 86400.0;

namespace keys {

using config::Key;
using config::KeyTable;
using config::Range;
using config::Type;

using rig::keys::kFeed;
using rig::keys::kPosition;
// Forces the probe acts on: up to 10 kg, beyond the load cells of a tissue probe (a few kg)
// and far beyond what tissue takes; a limit above them would never stop anything.
inline constexpr Range kProbeForceG{0.0, 10000.0, true, false};

inline constexpr Key kRegionTableKey{
    .name = "region", .type = Type::kTable, .doc = "the grid to scan (required)"};
inline constexpr Key kProbeTableKey{.name = "probe", .type = Type::kTable, .doc = "the probe cycle"};
inline constexpr Key kTareTableKey{
    .name = "tare", .type = Type::kTable, .doc = "when the load cells are tared"};
inline constexpr Key kScanTableKey{
    .name = "scan", .type = Type::kTable, .doc = "the session: who, what, which strategy"};
inline constexpr Key kCalibrationTableKey{
    .name = "calibration",
    .type = Type::kTable,
    .doc = "which calibration and registration records the scan runs with"};
inline constexpr Key kAdaptiveTableKey{
    .name = "adaptive", .type = Type::kTable, .doc = "the adaptive (Gaussian-process) strategy's options"};
inline constexpr Key kContinuousTableKey{
    .name = "continuous", .type = Type::kTable, .doc = "the continuous (sliding) strategy's options"};
inline constexpr Key kSampleTableKey{
    .name = "sample", .type = Type::kTable, .doc = "the sample's layer, for the modulus fit"};
inline constexpr Key kScanRootKeys[] = {kRegionTableKey,     kProbeTableKey,       kTareTableKey,
                                        kScanTableKey,       kCalibrationTableKey, kAdaptiveTableKey,
                                        kContinuousTableKey, kSampleTableKey};

inline constexpr Key kOriginMm{
    .name = "origin_mm",
    .type = Type::kNumbers,
    .unit = "mm",
    .range = kPosition,
    .default_text = "(required)",
    .doc = "[x, y] of grid point (0, 0): stage MPos, or sample coordinates with calibration.registration",
    .range_note = "inside the stage's travel (without a registration)",
    .size = 2};
inline constexpr Key kSizeMm{.name = "size_mm",
                             .type = Type::kNumbers,
                             .unit = "mm",
                             .range = Range::non_negative(2.0 * devices::kGrblMaxPositionMm),
                             .default_text = "(required)",
                             .doc = "[width, height]; nx = floor(width / step) + 1",
                             .range_note = "inside the travel; nx * ny <= 4,000,000",
                             .size = 2};
inline constexpr Key kStepMm{
    .name = "step_mm", .unit = "mm", .range = {0.05, 50.0}, .fallback = 1.0, .doc = "grid step"};
inline constexpr Key kSafeZMm{
    .name = "safe_z_mm",
    .unit = "mm",
    .default_text = "(required)",
    .doc = "stage Z known to be clear of the sample: first lateral moves and first search start here",
    .range_note = "inside the stage's Z travel"};
inline constexpr Key kRegionKeys[] = {kOriginMm, kSizeMm, kStepMm, kSafeZMm};
inline constexpr KeyTable kRegionTable{"region", "the grid of points to probe (required)", kRegionKeys};

inline constexpr std::string_view kSafetyChoices[] = {"skip", "abort"};
inline constexpr Key kClearanceMm{.name = "clearance_mm",
                                  .unit = "mm",
                                  .range = {0.0, 50.0, true, false},
                                  .fallback = 2.0,
                                  .doc = "lift below the last contact height for lateral moves",
                                  .range_note = ">= 0.001 (the stage's resolution)"};
inline constexpr Key kApproachFeed{.name = "approach_feed_mm_per_min",
                                   .unit = "mm/min",
                                   .range = kFeed,
                                   .fallback = 60.0,
                                   .doc = "contact search and indentation feed",
                                   .range_note = "<= the stage's Z max rate"};
inline constexpr Key kApproachStep{.name = "approach_step_mm",
                                   .unit = "mm",
                                   .range = Range::positive(),
                                   .fallback = 0.05,
                                   .doc = "contact search step",
                                   .range_note = "<= clearance_mm, >= 0.001"};
inline constexpr Key kSearchRange{.name = "search_range_mm",
                                  .unit = "mm",
                                  .range = {0.0, 100.0, true, false},
                                  .fallback = 10.0,
                                  .doc = "search beyond the start before flagging no_contact",
                                  .range_note = ">= 0.001"};
inline constexpr Key kContactThreshold{.name = "contact_threshold_g",
                                       .unit = "g",
                                       .range = kProbeForceG,
                                       .fallback = 5.0,
                                       .doc = "sensed normal force that means contact"};
inline constexpr Key kDepthMm{.name = "depth_mm",
                              .unit = "mm",
                              .range = {0.0, 5.0, true, false},
                              .fallback = 0.5,
                              .doc = "indentation from contact",
                              .range_note = ">= 0.001"};
inline constexpr Key kSettleS{.name = "settle_s",
                              .unit = "s",
                              .range = {0.0, 60.0},
                              .fallback = 0.2,
                              .doc = "threshold method: wait after indenting"};
inline constexpr Key kProbeReadings{
    .name = "readings",
    .type = Type::kInteger,
    .range = {1.0, 1000.0},
    .fallback = 8.0,
    .doc = "threshold method: load-cell readings averaged (the contact search reads up to 4 a step)"};
inline constexpr Key kSafetyLimit{.name = "safety_force_limit_g",
                                  .unit = "g",
                                  .range = kProbeForceG,
                                  .fallback = 500.0,
                                  .doc = "any sensed force above it stops, retracts, flags",
                                  .range_note = "> contact_threshold_g"};
inline constexpr Key kOnSafetyLimit{.name = "on_safety_limit",
                                    .type = Type::kChoice,
                                    .default_text = "\"skip\"",
                                    .doc = "skip (flag the point, go on) or abort (end the scan as failed)",
                                    .choices = kSafetyChoices};
inline constexpr Key kJogLimit{.name = "jog_force_limit_g",
                               .unit = "g",
                               .range = Range::positive(),
                               .fallback = 100.0,
                               .default_text = "min({}, safety_force_limit_g / 2)",
                               .doc = "a console jog towards the sample stops at this sensed force",
                               .range_note = "<= safety_force_limit_g"};
inline constexpr std::string_view kProbeMethodChoices[] = {"curve", "threshold"};
inline constexpr Key kProbeMethod{
    .name = "method",
    .type = Type::kChoice,
    .default_text = "\"curve\"",
    .doc =
        "curve (fit each probe's force-indentation curve: docs/measurement.md) or threshold (read at "
        "depth_mm past the threshold crossing)",
    .choices = kProbeMethodChoices};
inline constexpr Key kCurveFeed{.name = "curve_feed_mm_per_min",
                                .unit = "mm/min",
                                .range = {1.0, 1e5},
                                .fallback = 70.0,
                                .doc = "curve method: the constant feed of the indentation stroke",
                                .range_note = "<= the stage's Z max rate"};
inline constexpr Key kCurveLead{
    .name = "curve_lead_mm",
    .unit = "mm",
    .range = {0.05, 5.0},
    .fallback = 0.25,
    .doc = "curve method: the stroke starts this far above the expected contact (the baseline)"};
inline constexpr Key kCurveContactSigma{
    .name = "curve_contact_sigma_mm",
    .unit = "mm",
    .range = {0.0, 1.0},
    .fallback = 0.0,
    .doc =
        "curve method: strokes slow down (to curve_min_feed_mm_per_min) until a fitted contact is known to "
        "about this; 0: every stroke at curve_feed_mm_per_min (docs/measurement.md)"};
inline constexpr Key kCurveMinFeed{
    .name = "curve_min_feed_mm_per_min",
    .unit = "mm/min",
    .range = {0.5, 1e5},
    .fallback = 3.0,
    .default_text = "min({}, curve_feed_mm_per_min)",
    .doc = "curve method: the slowest stroke curve_contact_sigma_mm may ask for",
    .range_note = "<= curve_feed_mm_per_min"};
inline constexpr Key kProbeKeys[] = {kClearanceMm,      kApproachFeed,  kApproachStep,      kSearchRange,
                                     kContactThreshold, kDepthMm,       kSettleS,           kProbeReadings,
                                     kSafetyLimit,      kOnSafetyLimit, kJogLimit,          kProbeMethod,
                                     kCurveFeed,        kCurveLead,     kCurveContactSigma, kCurveMinFeed};
inline constexpr KeyTable kProbeTable{"probe", "one probe cycle: search, indent, read, retract", kProbeKeys};

inline constexpr std::string_view kTareChoices[] = {"every_point", "every_row", "once", "never"};
inline constexpr Key kTarePolicy{.name = "policy",
                                 .type = Type::kChoice,
                                 .default_text = "\"every_row\"",
                                 .doc = "when the load cells are tared",
                                 .choices = kTareChoices};
inline constexpr Key kTareReadings{.name = "readings",
                                   .type = Type::kInteger,
                                   .range = {1.0, 1000.0},
                                   .fallback = 16.0,
                                   .doc = "readings averaged for a tare"};
inline constexpr Key kTareKeys[] = {kTarePolicy, kTareReadings};
inline constexpr KeyTable kTareTable{"tare", "the load cells' tare", kTareKeys};

inline constexpr std::string_view kStrategyChoices[] = {"raster", "adaptive", "continuous"};
inline constexpr Key kOperator{.name = "operator",
                               .type = Type::kString,
                               .default_text = "\"\"",
                               .doc = "who runs the scan",
                               .range_note = "no control characters"};
inline constexpr Key kSample{.name = "sample",
                             .type = Type::kString,
                             .default_text = "\"\"",
                             .doc = "sample name (image title, listings)",
                             .range_note = "no control characters"};
inline constexpr Key kNotes{.name = "notes",
                            .type = Type::kString,
                            .default_text = "\"\"",
                            .doc = "free text",
                            .range_note = "tabs and line breaks, no other control characters"};
inline constexpr Key kStrategy{.name = "strategy",
                               .type = Type::kChoice,
                               .default_text = "\"raster\"",
                               .doc = "raster, adaptive or continuous (sliding palpation)",
                               .choices = kStrategyChoices};
inline constexpr Key kMaxHoldS{
    .name = "max_hold_s",
    .unit = "s",
    .range = {0.0, kMaxHoldLimitS},
    .fallback = 300.0,
    .doc = "a feed hold longer than this ends the scan once released (0: any hold)"};
inline constexpr Key kScanRig{.name = "rig",
                              .type = Type::kString,
                              .default_text = "the host name",
                              .doc = "the rig's name stored with each scan, for several rigs on one database",
                              .range_note = "not empty, no control characters"};
inline constexpr Key kScanKeys[] = {kScanRig, kOperator, kSample, kNotes, kStrategy, kMaxHoldS};
inline constexpr KeyTable kScanTable{"scan", "the session", kScanKeys};

inline constexpr Key kCalibrationRig{.name = "rig",
                                     .type = Type::kString,
                                     .default_text = "\"default\"",
                                     .doc = "the rig's name the calibration records were stored under",
                                     .range_note = "not empty, no control characters"};
inline constexpr Key kKinematicsChoice{.name = "kinematics",
                                       .type = Type::kVariant,
                                       .default_text = "(none)",
                                       .doc = "kappa, theta_c from `palpate calibrate kinematics`",
                                       .range_note = "\"latest\" or a record id >= 1"};
inline constexpr Key kLoadCellsChoice{.name = "loadcells",
                                      .type = Type::kVariant,
                                      .default_text = "(none)",
                                      .doc = "gains, offsets from `palpate calibrate loadcells`",
                                      .range_note = "\"latest\" or a record id >= 1"};
inline constexpr Key kRegistrationChoice{
    .name = "registration",
    .type = Type::kVariant,
    .default_text = "(none)",
    .doc = "the sample's registration (`palpate register`): the region is in sample coordinates",
    .range_note = "\"latest\" or a record id >= 1"};
inline constexpr Key kCalibrationKeys[] = {kCalibrationRig, kKinematicsChoice, kLoadCellsChoice,
                                           kRegistrationChoice};
inline constexpr KeyTable kCalibrationTable{"calibration", "the calibration records a scan runs with",
                                            kCalibrationKeys};

inline constexpr Key kSpeed{
    .name = "speed_mm_per_s",
    .unit = "mm/s",
    .range = {devices::kGrblMinFeedMmPerMin / 60.0, kMaxSlidingSpeedMmPerS},
    .fallback = 38.0,
    .doc =
        "sliding speed along the lines (the default is capped at the stage's X/Y max rate; at 80 Hz a "
        "reading every 0.475 mm, so that every 0.5 mm bin gets one, on a board up to 5 % slow too)",
    .range_note = "<= the stage's X/Y max rate"};
inline constexpr Key kBinMm{
    .name = "bin_mm",
    .unit = "mm",
    .range = {kStageResolutionMm, 50.0},
    .fallback = 0.5,
    .default_text = "min({}, region.step_mm)",
    .doc = "along-line bin of the map: a grid point's value is the mean of the readings within half a bin",
    .range_note = "<= region.step_mm",
    .range_checked_on_read = false};
inline constexpr Key kRegistrationStep{.name = "registration_step_mm",
                                       .unit = "mm",
                                       .range = {0.5, 200.0},
                                       .fallback = 10.0,
                                       .doc = "largest spacing of the surface registration's contact lattice",
                                       .range_note = "a lattice of at most 2,500 points"};
inline constexpr std::string_view kRegistrationChoices[] = {"adaptive", "lattice"};
inline constexpr Key kRegistrationMode{
    .name = "registration",
    .type = Type::kChoice,
    .default_text = "\"adaptive\"",
    .doc =
        "adaptive (a coarse lattice first; the full one only where its contacts do not lie on one plane "
        "within max_depth_error_mm) or lattice (the full lattice at registration_step_mm)",
    .choices = kRegistrationChoices};
inline constexpr Key kRegistrationContactSigma{
    .name = "registration_contact_sigma_mm",
    .unit = "mm",
    .range = {0.0, 1.0},
    .fallback = 0.03,
    .doc =
        "the registration's strokes slow down until its contacts are known to about this, the lines' "
        "depth resting on them (as probe.curve_contact_sigma_mm; the tighter of the two; 0: the probe's)"};
inline constexpr Key kMaxDepthError{
    .name = "max_depth_error_mm",
    .unit = "mm",
    .range = {kStageResolutionMm, 5.0},
    .fallback = 0.05,
    .doc =
        "lines are split into straight segments until the fitted surface departs from each by at most this; "
        "an adaptive registration's coarse contacts lie this close to their plane"};
inline constexpr Key kTareInterval{
    .name = "tare_interval_s",
    .unit = "s",
    .range = {0.0, 86400.0},
    .fallback = 30.0,
    .doc =
        "the first line to end this long after the last baseline lifts just clear for a new one (0: every "
        "line): the load cells' drift (docs/measurement.md)"};
inline constexpr Key kLineTareReadings{
    .name = "tare_readings",
    .type = Type::kInteger,
    .range = {1.0, 1000.0},
    .fallback = 64.0,
    .doc =
        "readings averaged for a baseline between lines: the baselines' own noise sets what the lines' "
        "forces are known to, so a few long ones beat many short ones"};
inline constexpr Key kContinuousKeys[] = {
    kSpeed,         kBinMm,        kRegistrationStep, kRegistrationMode, kRegistrationContactSigma,
    kMaxDepthError, kTareInterval, kLineTareReadings};
inline constexpr KeyTable kContinuousTable{
    "continuous", "the sliding-palpation strategy (read whatever the strategy)", kContinuousKeys};

// [sample]: what the modulus fit needs to know of the sample (core/indentation.hpp).
inline constexpr Key kThicknessMm{
    .name = "thickness_mm",
    .unit = "mm",
    .range = Range::positive(1e4),
    .default_text = "(a half-space)",
    .doc = "the layer's thickness over a rigid substrate (the thin-layer correction)"};
inline constexpr Key kPoissonRatio{.name = "poisson_ratio",
                                   .range = {0.0, 0.5},
                                   .fallback = 0.5,
                                   .doc = "the sample's Poisson ratio (silicone and tissue: about 0.5)"};
inline constexpr Key kBonded{.name = "bonded",
                             .type = Type::kBoolean,
                             .default_text = "true",
                             .doc = "the layer is bonded to its substrate (cast on it), else it lies on it"};
inline constexpr Key kSampleKeys[] = {kThicknessMm, kPoissonRatio, kBonded};
inline constexpr KeyTable kSampleTable{
    "sample", "the probed sample, for the modulus fit (docs/measurement.md)", kSampleKeys};

}  // namespace keys
}  // namespace palp::scan

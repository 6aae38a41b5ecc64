// The key lists of the scan's own tables (the rig's: mapping/rig/src/rig_config.cpp; [adaptive]:
// adaptive_config.cpp). Included once, by scan_config.cpp, inside its anonymous namespace.

constexpr Key kRegionTableKey{.name = "region", .type = Type::kTable, .doc = "the grid to scan (required)"};
constexpr Key kProbeTableKey{.name = "probe", .type = Type::kTable, .doc = "the probe cycle"};
constexpr Key kTareTableKey{.name = "tare", .type = Type::kTable, .doc = "when the load cells are tared"};
constexpr Key kScanTableKey{
    .name = "scan", .type = Type::kTable, .doc = "the session: who, what, which strategy"};
constexpr Key kCalibrationTableKey{.name = "calibration",
                                   .type = Type::kTable,
                                   .doc = "which calibration and registration records the scan runs with"};
constexpr Key kAdaptiveTableKey{
    .name = "adaptive", .type = Type::kTable, .doc = "the adaptive (Gaussian-process) strategy's options"};
constexpr Key kContinuousTableKey{
    .name = "continuous", .type = Type::kTable, .doc = "the continuous (sliding) strategy's options"};
constexpr Key kScanRootKeys[] = {kRegionTableKey,      kProbeTableKey,    kTareTableKey,      kScanTableKey,
                                 kCalibrationTableKey, kAdaptiveTableKey, kContinuousTableKey};

// The file's root: the rig's tables and the scan's.
const KeyTable& root_table() {
  static const std::vector<Key> keys = [] {
    std::vector<Key> k(rig::rig_table_keys().begin(), rig::rig_table_keys().end());
    k.insert(k.end(), std::begin(kScanRootKeys), std::end(kScanRootKeys));
    return k;
  }();
  static const KeyTable table{"", "a scan configuration's tables", keys};
  return table;
}

constexpr Key kOriginMm{
    .name = "origin_mm",
    .type = Type::kNumbers,
    .unit = "mm",
    .range = kPosition,
    .default_text = "(required)",
    .doc = "[x, y] of grid point (0, 0): stage MPos, or sample coordinates with calibration.registration",
    .range_note = "inside the stage's travel (without a registration)",
    .size = 2};
constexpr Key kSizeMm{.name = "size_mm",
                      .type = Type::kNumbers,
                      .unit = "mm",
                      .range = Range::non_negative(2.0 * devices::kGrblMaxPositionMm),
                      .default_text = "(required)",
                      .doc = "[width, height]; nx = floor(width / step) + 1",
                      .range_note = "inside the travel; nx * ny <= 4,000,000",
                      .size = 2};
constexpr Key kStepMm{.name = "step_mm",
                      .unit = "mm",
                      .range = {0.05, 50.0},
                      .fallback = 1.0,
                      .default_text = "1",
                      .doc = "grid step"};
constexpr Key kSafeZMm{
    .name = "safe_z_mm",
    .unit = "mm",
    .default_text = "(required)",
    .doc = "stage Z known to be clear of the sample: first lateral moves and first search start here",
    .range_note = "inside the stage's Z travel"};
constexpr Key kRegionKeys[] = {kOriginMm, kSizeMm, kStepMm, kSafeZMm};
constexpr KeyTable kRegionTable{"region", "the grid of points to probe (required)", kRegionKeys};

constexpr std::string_view kSafetyChoices[] = {"skip", "abort"};
constexpr Key kClearanceMm{.name = "clearance_mm",
                           .unit = "mm",
                           .range = {0.0, 50.0, true, false},
                           .fallback = 2.0,
                           .default_text = "2",
                           .doc = "lift below the last contact height for lateral moves",
                           .range_note = ">= 0.001 (the stage's resolution)"};
constexpr Key kApproachFeed{.name = "approach_feed_mm_per_min",
                            .unit = "mm/min",
                            .range = kFeed,
                            .fallback = 60.0,
                            .default_text = "60",
                            .doc = "contact search and indentation feed",
                            .range_note = "<= the stage's Z max rate"};
constexpr Key kApproachStep{.name = "approach_step_mm",
                            .unit = "mm",
                            .range = Range::positive(),
                            .fallback = 0.05,
                            .default_text = "0.05",
                            .doc = "contact search step",
                            .range_note = "<= clearance_mm, >= 0.001"};
constexpr Key kSearchRange{.name = "search_range_mm",
                           .unit = "mm",
                           .range = {0.0, 100.0, true, false},
                           .fallback = 10.0,
                           .default_text = "10",
                           .doc = "search beyond the start before flagging no_contact",
                           .range_note = ">= 0.001"};
constexpr Key kContactThreshold{.name = "contact_threshold_g",
                                .unit = "g",
                                .range = kProbeForceG,
                                .fallback = 5.0,
                                .default_text = "5",
                                .doc = "sensed normal force that means contact"};
constexpr Key kDepthMm{.name = "depth_mm",
                       .unit = "mm",
                       .range = {0.0, 5.0, true, false},
                       .fallback = 0.5,
                       .default_text = "0.5",
                       .doc = "indentation from contact",
                       .range_note = ">= 0.001"};
constexpr Key kSettleS{.name = "settle_s",
                       .unit = "s",
                       .range = {0.0, 60.0},
                       .fallback = 0.2,
                       .default_text = "0.2",
                       .doc = "wait after indenting"};
constexpr Key kProbeReadings{.name = "readings",
                             .type = Type::kInteger,
                             .range = {1.0, 1000.0},
                             .fallback = 8.0,
                             .default_text = "8",
                             .doc = "load-cell readings averaged"};
constexpr Key kSafetyLimit{.name = "safety_force_limit_g",
                           .unit = "g",
                           .range = kProbeForceG,
                           .fallback = 500.0,
                           .default_text = "500",
                           .doc = "any sensed force above it stops, retracts, flags",
                           .range_note = "> contact_threshold_g"};
constexpr Key kOnSafetyLimit{.name = "on_safety_limit",
                             .type = Type::kChoice,
                             .default_text = "\"skip\"",
                             .doc = "skip (flag the point, go on) or abort (end the scan as failed)",
                             .choices = kSafetyChoices};
constexpr Key kJogLimit{.name = "jog_force_limit_g",
                        .unit = "g",
                        .range = Range::positive(),
                        .default_text = "min(100, safety_force_limit_g / 2)",
                        .doc = "a console jog towards the sample stops at this sensed force",
                        .range_note = "<= safety_force_limit_g"};
constexpr Key kProbeKeys[] = {kClearanceMm,      kApproachFeed,  kApproachStep, kSearchRange,
                              kContactThreshold, kDepthMm,       kSettleS,      kProbeReadings,
                              kSafetyLimit,      kOnSafetyLimit, kJogLimit};
constexpr KeyTable kProbeTable{"probe", "one probe cycle: search, indent, read, retract", kProbeKeys};

constexpr std::string_view kTareChoices[] = {"every_point", "every_row", "once", "never"};
constexpr Key kTarePolicy{.name = "policy",
                          .type = Type::kChoice,
                          .default_text = "\"every_row\"",
                          .doc = "when the load cells are tared",
                          .choices = kTareChoices};
constexpr Key kTareReadings{.name = "readings",
                            .type = Type::kInteger,
                            .range = {1.0, 1000.0},
                            .fallback = 16.0,
                            .default_text = "16",
                            .doc = "readings averaged for a tare"};
constexpr Key kTareKeys[] = {kTarePolicy, kTareReadings};
constexpr KeyTable kTareTable{"tare", "the load cells' tare", kTareKeys};

constexpr std::string_view kStrategyChoices[] = {"raster", "adaptive", "continuous"};
constexpr Key kOperator{.name = "operator",
                        .type = Type::kString,
                        .default_text = "\"\"",
                        .doc = "who runs the scan",
                        .range_note = "no control characters"};
constexpr Key kSample{.name = "sample",
                      .type = Type::kString,
                      .default_text = "\"\"",
                      .doc = "sample name (image title, listings)",
                      .range_note = "no control characters"};
constexpr Key kNotes{.name = "notes",
                     .type = Type::kString,
                     .default_text = "\"\"",
                     .doc = "free text",
                     .range_note = "tabs and line breaks, no other control characters"};
constexpr Key kStrategy{.name = "strategy",
                        .type = Type::kChoice,
                        .default_text = "\"raster\"",
                        .doc = "raster, adaptive or continuous (sliding palpation)",
                        .choices = kStrategyChoices};
constexpr Key kMaxHoldS{.name = "max_hold_s",
                        .unit = "s",
                        .range = {0.0, kMaxHoldLimitS},
                        .fallback = 300.0,
                        .default_text = "300",
                        .doc = "a feed hold longer than this ends the scan once released (0: any hold)"};
constexpr Key kScanKeys[] = {kOperator, kSample, kNotes, kStrategy, kMaxHoldS};
constexpr KeyTable kScanTable{"scan", "the session", kScanKeys};

constexpr Key kCalibrationRig{.name = "rig",
                              .type = Type::kString,
                              .default_text = "\"default\"",
                              .doc = "the rig's name the calibration records were stored under",
                              .range_note = "not empty, no control characters"};
constexpr Key kKinematicsChoice{.name = "kinematics",
                                .type = Type::kVariant,
                                .default_text = "(none)",
                                .doc = "kappa, theta_c from `palpate calibrate kinematics`",
                                .range_note = "\"latest\" or a record id >= 1"};
constexpr Key kLoadCellsChoice{.name = "loadcells",
                               .type = Type::kVariant,
                               .default_text = "(none)",
                               .doc = "gains, offsets from `palpate calibrate loadcells`",
                               .range_note = "\"latest\" or a record id >= 1"};
constexpr Key kRegistrationChoice{
    .name = "registration",
    .type = Type::kVariant,
    .default_text = "(none)",
    .doc = "the sample's registration (`palpate register`): the region is in sample coordinates",
    .range_note = "\"latest\" or a record id >= 1"};
constexpr Key kCalibrationKeys[] = {kCalibrationRig, kKinematicsChoice, kLoadCellsChoice,
                                    kRegistrationChoice};
constexpr KeyTable kCalibrationTable{"calibration", "the calibration records a scan runs with",
                                     kCalibrationKeys};

constexpr Key kSpeed{
    .name = "speed_mm_per_s",
    .unit = "mm/s",
    .range = {devices::kGrblMinFeedMmPerMin / 60.0, kMaxSlidingSpeedMmPerS},
    .fallback = 15.0,
    .default_text = "15",
    .doc = "sliding speed along the lines (the default is capped at the stage's X/Y max rate)",
    .range_note = "<= the stage's X/Y max rate"};
constexpr Key kBinMm{
    .name = "bin_mm",
    .unit = "mm",
    .range = {kStageResolutionMm, 50.0},
    .fallback = 0.5,
    .default_text = "min(0.5, region.step_mm)",
    .doc = "along-line bin of the map: a grid point's value is the mean of the readings within half a bin",
    .range_note = "<= region.step_mm",
    .range_checked_on_read = false};
constexpr Key kRegistrationStep{.name = "registration_step_mm",
                                .unit = "mm",
                                .range = {0.5, 200.0},
                                .fallback = 10.0,
                                .default_text = "10",
                                .doc = "largest spacing of the surface registration's contact lattice",
                                .range_note = "a lattice of at most 2,500 points"};
constexpr Key kMaxDepthError{
    .name = "max_depth_error_mm",
    .unit = "mm",
    .range = {kStageResolutionMm, 5.0},
    .fallback = 0.05,
    .default_text = "0.05",
    .doc =
        "lines are split into straight segments until the fitted surface departs from each by at most this"};
constexpr Key kContinuousKeys[] = {kSpeed, kBinMm, kRegistrationStep, kMaxDepthError};
constexpr KeyTable kContinuousTable{
    "continuous", "the sliding-palpation strategy (read whatever the strategy)", kContinuousKeys};

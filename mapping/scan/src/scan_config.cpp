#include "palp/mapping/scan/scan_config.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "adaptive_config_toml.hpp"
#include "palp/config/config_file.hpp"
#include "palp/config/document.hpp"
#include "palp/config/strict_table.hpp"
#include "palp/config/toml_document.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/scan/adaptive_config.hpp"
#include "palp/mapping/scan/registration_lattice.hpp"

namespace palp::scan {

namespace {

using config::Key;
using config::KeyTable;
using config::StrictTable;
using core::ConfigError;
using namespace keys;

// Rounding slack when counting grid points (80 mm / 0.1 mm must give 801, not 800).
constexpr double kGridTolerance = 1e-9;

// In floating point, so that any size can be checked before it is turned into an int.
double grid_count_exact(double size_mm, double step_mm) {
  return std::floor(size_mm / step_mm + kGridTolerance) + 1.0;
}

int grid_count(double size_mm, double step_mm) {
  return static_cast<int>(grid_count_exact(size_mm, step_mm));
}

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

// A distance the stage is asked to move in one go: a step below its resolution is no move at
// all (a contact search in such steps would never advance).
void require_resolvable(const StrictTable& t, const Key& k, double mm) {
  if (mm < kStageResolutionMm) {
    throw ConfigError(
        t.key(k), fmt::format("{:g} mm is below the stage's resolution of {:g} mm", mm, kStageResolutionMm));
  }
}

// Text shown in listings, image titles and terminals, where a control character would act
// (an escape sequence) or vanish (NUL). Notes may hold tabs and line breaks.
std::string plain_text(StrictTable& t, const Key& k, bool multiline) {
  const std::string text = t.string_value(k);
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    unsigned code = c;
    bool control = c < 0x20 || c == 0x7f;
    // C1 controls U+0080..U+009F (TOML text is valid UTF-8: C2 80..C2 9F).
    if (c == 0xc2 && i + 1 < text.size()) {
      const auto next = static_cast<unsigned char>(text[i + 1]);
      if (next >= 0x80 && next <= 0x9f) {
        control = true;
        code = next;
      }
    }
    if (multiline && (c == '\t' || c == '\n')) control = false;
    if (control) {
      throw ConfigError(t.key(k),
                        fmt::format("must not contain a control character (U+{:04X} at byte {}){}", code, i,
                                    multiline ? "; tabs and line breaks are allowed" : ""));
    }
  }
  return text;
}

// `in_stage_frame` false: the region is the sample's (a registration), checked against the
// travel once the registration is known (check_region_in_travel).
RegionConfig read_region(StrictTable t, const rig::StageLimits& stage, bool in_stage_frame) {
  RegionConfig r;
  // Within the travel's own bound, in stage or in sample coordinates.
  r.origin_mm = t.required_numbers<2>(kOriginMm);
  // No wider than the widest travel a stage may have (+-100 m), in either frame.
  r.size_mm = t.required_numbers<2>(kSizeMm);
  r.step_mm = t.value(kStepMm);
  r.safe_z_mm = t.required_number(kSafeZMm);
  t.finish();
  static constexpr const char* kAxis[] = {"x", "y"};
  std::array<double, 2> count{};
  for (std::size_t i = 0; i < 2; ++i) {
    const double lo = r.origin_mm[i];
    count[i] = grid_count_exact(r.size_mm[i], r.step_mm);
    if (!in_stage_frame) {
      // Bounded as a travel would bound it, so that the counts below fit a long long.
      if (count[i] > static_cast<double>(kMaxGridPoints))
        count[i] = static_cast<double>(kMaxGridPoints) + 1.0;
      continue;
    }
    const double hi = lo + (count[i] - 1.0) * r.step_mm;
    if (lo < stage.min_mm[i] || lo > stage.max_mm[i]) {
      throw ConfigError(fmt::format("{}[{}]", t.key(kOriginMm), i),
                        fmt::format("{} = {:g} mm is outside the stage's travel [{:g}, {:g}] mm", kAxis[i],
                                    lo, stage.min_mm[i], stage.max_mm[i]));
    }
    if (hi > stage.max_mm[i]) {
      throw ConfigError(
          fmt::format("{}[{}]", t.key(kSizeMm), i),
          fmt::format("the region reaches {} = {:g} mm, beyond the stage's travel [{:g}, {:g}] mm", kAxis[i],
                      hi, stage.min_mm[i], stage.max_mm[i]));
    }
  }
  // Inside a bounded travel at a bounded step, each count fits a long long, and so does nx * ny.
  const auto nx = static_cast<long long>(count[0]);
  const auto ny = static_cast<long long>(count[1]);
  if (nx * ny > kMaxGridPoints) {
    throw ConfigError(
        t.key(kSizeMm),
        fmt::format("{} x {} = {} grid points, more than the maximum of {} (a smaller region or a "
                    "larger region.step_mm)",
                    nx, ny, nx * ny, kMaxGridPoints));
  }
  if (r.safe_z_mm < stage.min_mm[2] || r.safe_z_mm > stage.max_mm[2]) {
    throw ConfigError(t.key(kSafeZMm), fmt::format("{:g} mm is outside the stage's Z travel [{:g}, {:g}] mm",
                                                   r.safe_z_mm, stage.min_mm[2], stage.max_mm[2]));
  }
  return r;
}

ProbeConfig read_probe(StrictTable t, const rig::StageLimits& stage) {
  ProbeConfig p;
  p.clearance_mm = t.value(kClearanceMm);
  require_resolvable(t, kClearanceMm, p.clearance_mm);
  p.approach_feed_mm_per_min = t.value(kApproachFeed);
  p.approach_step_mm = t.value(kApproachStep);
  require_resolvable(t, kApproachStep, p.approach_step_mm);
  p.search_range_mm = t.value(kSearchRange);
  require_resolvable(t, kSearchRange, p.search_range_mm);
  p.contact_threshold_g = t.value(kContactThreshold);
  p.depth_mm = t.value(kDepthMm);
  require_resolvable(t, kDepthMm, p.depth_mm);
  p.settle_s = t.value(kSettleS);
  p.readings = t.integer_value(kProbeReadings);
  p.safety_force_limit_g = t.value(kSafetyLimit);
  p.on_safety_limit = t.choice(kOnSafetyLimit) == "abort" ? SafetyPolicy::kAbort : SafetyPolicy::kSkip;
  p.jog_force_limit_g =
      t.number(kJogLimit).value_or(std::min(kJogLimit.fallback, p.safety_force_limit_g / 2.0));
  p.method = t.choice(kProbeMethod) == "curve" ? ProbeMethod::kCurve : ProbeMethod::kThreshold;
  p.curve_feed_mm_per_min = t.value(kCurveFeed);
  p.curve_lead_mm = t.value(kCurveLead);
  p.curve_contact_sigma_mm = t.value(kCurveContactSigma);
  p.curve_min_feed_mm_per_min =
      t.number(kCurveMinFeed).value_or(std::min(kCurveMinFeed.fallback, p.curve_feed_mm_per_min));
  t.finish();
  if (p.curve_min_feed_mm_per_min > p.curve_feed_mm_per_min) {
    throw ConfigError(t.key(kCurveMinFeed),
                      fmt::format("must be at most curve_feed_mm_per_min ({:g}), got {:g}",
                                  p.curve_feed_mm_per_min, p.curve_min_feed_mm_per_min));
  }
  if (p.curve_feed_mm_per_min > stage.max_rate_mm_per_min[2]) {
    throw ConfigError(t.key(kCurveFeed),
                      fmt::format("must be at most the stage's Z max rate ({:g} mm/min), got {:g}",
                                  stage.max_rate_mm_per_min[2], p.curve_feed_mm_per_min));
  }
  if (p.approach_feed_mm_per_min > stage.max_rate_mm_per_min[2]) {
    throw ConfigError(t.key(kApproachFeed),
                      fmt::format("must be at most the stage's Z max rate ({:g} mm/min), got {:g}",
                                  stage.max_rate_mm_per_min[2], p.approach_feed_mm_per_min));
  }
  if (p.approach_step_mm > p.clearance_mm) {
    throw ConfigError(t.key(kApproachStep), fmt::format("{:g} mm is larger than probe.clearance_mm ({:g} mm)",
                                                        p.approach_step_mm, p.clearance_mm));
  }
  if (p.jog_force_limit_g > p.safety_force_limit_g) {
    throw ConfigError(t.key(kJogLimit),
                      fmt::format("must be at most probe.safety_force_limit_g ({:g} g), got {:g}",
                                  p.safety_force_limit_g, p.jog_force_limit_g));
  }
  if (p.safety_force_limit_g <= p.contact_threshold_g) {
    throw ConfigError(t.key(kSafetyLimit),
                      fmt::format("{:g} g must be above probe.contact_threshold_g ({:g} g)",
                                  p.safety_force_limit_g, p.contact_threshold_g));
  }
  return p;
}

TareConfig read_tare(StrictTable t) {
  TareConfig c;
  const std::string policy = t.choice(kTarePolicy);
  c.policy = policy == "every_point" ? TarePolicy::kEveryPoint
             : policy == "every_row" ? TarePolicy::kEveryRow
             : policy == "once"      ? TarePolicy::kOnce
                                     : TarePolicy::kNever;
  c.readings = t.integer_value(kTareReadings);
  t.finish();
  return c;
}

// The default rig name: the computer that drives the rig is the rig as a lab tells them apart.
std::string host_name() {
  std::array<char, 256> buffer{};
  if (::gethostname(buffer.data(), buffer.size() - 1) != 0 || buffer[0] == '\0') return "localhost";
  return buffer.data();
}

SessionConfig read_session(StrictTable t) {
  SessionConfig s;
  s.rig = t.string(kScanRig) ? plain_text(t, kScanRig, false) : host_name();
  if (s.rig.empty()) throw ConfigError(t.key(kScanRig), "must not be empty, got \"\"");
  s.operator_name = plain_text(t, kOperator, false);
  s.sample_name = plain_text(t, kSample, false);
  s.notes = plain_text(t, kNotes, true);
  const std::string strategy = t.choice(kStrategy);
  s.strategy = strategy == "adaptive"     ? Strategy::kAdaptive
               : strategy == "continuous" ? Strategy::kContinuous
                                          : Strategy::kRaster;
  s.max_hold_s = t.value(kMaxHoldS);
  t.finish();
  return s;
}

SampleConfig read_sample(StrictTable t) {
  SampleConfig s;
  s.thickness_mm = t.number(kThicknessMm);
  s.poisson_ratio = t.value(kPoissonRatio);
  s.bonded = t.boolean(kBonded).value_or(s.bonded);
  t.finish();
  return s;
}

ContinuousConfig read_continuous(StrictTable t, const RegionConfig& region, const rig::StageLimits& stage,
                                 Strategy strategy) {
  ContinuousConfig c;
  // The slide is one feed move of X and Y: GRBL refuses a feed below its floor of 1 mm/min
  // (after the registration, on every resume again), and the stage slides no faster than its
  // X/Y max rate. Left out, the default is capped at that rate; given, a speed outside the
  // two is refused here.
  const double xy_rate_mm_per_min = std::min(stage.max_rate_mm_per_min[0], stage.max_rate_mm_per_min[1]);
  const double stage_cap_mm_per_s = core::per_min_to_per_s(xy_rate_mm_per_min);
  if (const auto given = t.number(kSpeed)) {
    if (*given > stage_cap_mm_per_s) {
      throw ConfigError(
          t.key(kSpeed),
          fmt::format("must be at most the stage's X/Y max rate ({:g} mm/min = {:g} mm/s), got {:g}",
                      xy_rate_mm_per_min, stage_cap_mm_per_s, *given));
    }
    c.speed_mm_per_s = *given;
  } else {
    c.speed_mm_per_s = std::min(c.speed_mm_per_s, stage_cap_mm_per_s);
  }
  // A bin wider than the step would give one reading to two grid points; a bin narrower than
  // the stage's resolution would sort readings by the rounding of their positions.
  c.bin_mm = t.number(kBinMm).value_or(std::min(kBinMm.fallback, region.step_mm));
  if (!(c.bin_mm >= kStageResolutionMm && c.bin_mm <= region.step_mm)) {
    throw ConfigError(t.key(kBinMm), fmt::format("must be in [{:g}, {:g}], got {:g}", kStageResolutionMm,
                                                 region.step_mm, c.bin_mm));
  }
  c.registration_step_mm = t.value(kRegistrationStep);
  c.adaptive_registration = t.choice(kRegistrationMode) == "adaptive";
  c.registration_contact_sigma_mm = t.value(kRegistrationContactSigma);
  // Only a continuous scan registers: a raster scan's region may be larger than a lattice.
  if (strategy == Strategy::kContinuous) {
    if (auto problem = registration_lattice_size_problem(region.size_mm, c.registration_step_mm))
      throw ConfigError(t.key(kRegistrationStep), *problem);
  }
  // At most the deepest indentation (probe.depth_mm <= 5 mm); at least what the stage can
  // place the tip to: a finer tolerance only splits the lines into more segments.
  c.max_depth_error_mm = t.value(kMaxDepthError);
  c.tare_interval_s = t.value(kTareInterval);
  c.tare_readings = t.integer_value(kLineTareReadings);
  t.finish();
  return c;
}

}  // namespace

int RegionConfig::nx() const { return grid_count(size_mm[0], step_mm); }
int RegionConfig::ny() const { return grid_count(size_mm[1], step_mm); }

const char* to_string(SafetyPolicy policy) { return policy == SafetyPolicy::kAbort ? "abort" : "skip"; }

const char* to_string(TarePolicy policy) {
  switch (policy) {
    case TarePolicy::kEveryPoint: return "every_point";
    case TarePolicy::kEveryRow: return "every_row";
    case TarePolicy::kOnce: return "once";
    case TarePolicy::kNever: return "never";
  }
  return "never";
}

namespace {

CalibrationChoice read_choice(StrictTable& t, const Key& name) {
  CalibrationChoice c;
  const toml::node* n = t.node(name);
  if (!n) return c;
  if (const auto text = n->value_exact<std::string>()) {
    if (*text != "latest") {
      throw ConfigError(t.key(name),
                        fmt::format("must be \"latest\" or a calibration id, got \"{}\"", *text));
    }
    c.mode = CalibrationChoice::Mode::kLatest;
  } else if (const auto id = n->value_exact<std::int64_t>()) {
    if (*id < 1)
      throw ConfigError(t.key(name), fmt::format("must be a calibration id of at least 1, got {}", *id));
    c.mode = CalibrationChoice::Mode::kId;
    c.id = *id;
  } else {
    throw ConfigError(t.key(name),
                      fmt::format("must be \"latest\" or a calibration id, got {}", config::type_name(*n)));
  }
  return c;
}

// The calibration given in one place: a record choice and explicit values of the same
// calibration would leave the reader guessing which one the scan used.
void refuse_conflict(const toml::table& root, const char* choice_key, const char* table,
                     std::initializer_list<const char*> keys) {
  const toml::table* t = root[table].as_table();
  if (!t) return;
  for (const char* key : keys) {
    if (t->contains(key)) {
      throw ConfigError(choice_key,
                        fmt::format("conflicts with {}.{}: give this calibration either as a record "
                                    "([calibration]) or as values, not both",
                                    table, key));
    }
  }
}

CalibrationConfig read_calibration(StrictTable t, const toml::table& root) {
  CalibrationConfig c;
  c.rig = plain_text(t, kCalibrationRig, false);
  if (c.rig.empty()) throw ConfigError(t.key(kCalibrationRig), "must not be empty, got \"\"");
  c.kinematics = read_choice(t, kKinematicsChoice);
  c.loadcells = read_choice(t, kLoadCellsChoice);
  c.registration = read_choice(t, kRegistrationChoice);
  t.finish();
  if (c.kinematics.selected())
    refuse_conflict(root, "calibration.kinematics", "robot", {"kappa", "theta_c_deg"});
  if (c.loadcells.selected()) {
    refuse_conflict(root, "calibration.loadcells", "loadcells", {"gain_g_per_count", "offset_counts"});
  }
  return c;
}

}  // namespace

rig::Array2 stage_xy_mm(const CalibrationConfig& calibration, double x_mm, double y_mm) {
  if (!calibration.sample_frame) return {x_mm, y_mm};
  const Eigen::Vector2d s =
      core::m_to_mm(calibration.sample_frame->stage_xy_m(core::mm_to_m(Eigen::Vector2d(x_mm, y_mm))));
  return {s.x(), s.y()};
}

rig::Array2 scan_xy_mm(const CalibrationConfig& calibration, double stage_x_mm, double stage_y_mm) {
  if (!calibration.sample_frame) return {stage_x_mm, stage_y_mm};
  const Eigen::Vector2d k = core::m_to_mm(
      calibration.sample_frame->sample_xy_m(core::mm_to_m(Eigen::Vector2d(stage_x_mm, stage_y_mm))));
  return {k.x(), k.y()};
}

void check_region_in_travel(const RegionConfig& region, const rig::StageLimits& stage,
                            const CalibrationConfig& calibration) {
  static constexpr const char* kAxis[] = {"x", "y"};
  const double hi_x = region.origin_mm[0] + (region.nx() - 1) * region.step_mm;
  const double hi_y = region.origin_mm[1] + (region.ny() - 1) * region.step_mm;
  if (!calibration.sample_frame) return;  // read_region checked it
  // Registered: the region is the sample's; its corners must land inside the travel.
  const std::array<rig::Array2, 4> corners = {
      rig::Array2{region.origin_mm[0], region.origin_mm[1]}, rig::Array2{hi_x, region.origin_mm[1]},
      rig::Array2{region.origin_mm[0], hi_y}, rig::Array2{hi_x, hi_y}};
  for (const rig::Array2& c : corners) {
    const rig::Array2 s = stage_xy_mm(calibration, c[0], c[1]);
    for (std::size_t i = 0; i < 2; ++i) {
      if (s[i] < stage.min_mm[i] - 1e-9 || s[i] > stage.max_mm[i] + 1e-9) {
        throw ConfigError(
            "region.size_mm",
            fmt::format(
                "the region's corner at sample ({:g}, {:g}) mm is at stage {} = {:g} mm with registration "
                "{}, outside the stage's travel [{:g}, {:g}] mm",
                c[0], c[1], kAxis[i], s[i], calibration.registration_id.value_or(0), stage.min_mm[i],
                stage.max_mm[i]));
      }
    }
  }
}

const char* to_string(Strategy strategy) {
  switch (strategy) {
    case Strategy::kRaster: return "raster";
    case Strategy::kAdaptive: return "adaptive";
    case Strategy::kContinuous: return "continuous";
  }
  return "raster";
}

ScanConfig parse_scan_config(std::string text, std::string source) {
  const config::Document document = config::parse_toml(std::move(text), std::move(source));
  const toml::table& root = config::toml_root(document);
  ScanConfig cfg;
  static_cast<rig::RigConfig&>(cfg) = rig::read_rig_config(document);
  cfg.text = document.text();
  cfg.source = document.source();

  StrictTable top(&root, root_table());
  const toml::table* region = top.table(kRegionTableKey);
  if (!region) throw ConfigError("region", "required table is missing");
  const toml::node* registration = root["calibration"]["registration"].node();
  cfg.region = read_region(StrictTable(region, kRegionTable), cfg.stage, registration == nullptr);
  cfg.probe = read_probe(StrictTable(top.table(kProbeTableKey), kProbeTable), cfg.stage);
  cfg.tare = read_tare(StrictTable(top.table(kTareTableKey), kTareTable));
  cfg.scan = read_session(StrictTable(top.table(kScanTableKey), kScanTable));
  cfg.calibration = read_calibration(StrictTable(top.table(kCalibrationTableKey), kCalibrationTable), root);
  // Read once, here: `plan` and `scan` refuse a bad [adaptive] table before anything runs.
  cfg.adaptive = read_adaptive_options(top.table(kAdaptiveTableKey), cfg.region.step_mm);
  cfg.continuous = read_continuous(StrictTable(top.table(kContinuousTableKey), kContinuousTable), cfg.region,
                                   cfg.stage, cfg.scan.strategy);
  cfg.sample = read_sample(StrictTable(top.table(kSampleTableKey), kSampleTable));
  top.finish();
  return cfg;
}

ScanConfig load_scan_config(const std::filesystem::path& path) {
  return parse_scan_config(config::read_config_file(path, "configuration file"), path.string());
}

std::vector<const config::KeyTable*> scan_config_key_tables() {
  std::vector<const config::KeyTable*> tables = {&root_table()};
  const std::vector<const config::KeyTable*> rig = rig::rig_key_tables();
  tables.insert(tables.end(), rig.begin(), rig.end());
  tables.insert(tables.end(), {&kRegionTable, &kProbeTable, &kTareTable, &kScanTable, &kCalibrationTable,
                               &adaptive_key_table(), &kContinuousTable, &kSampleTable});
  return tables;
}

}  // namespace palp::scan

namespace palp::scan {

const char* to_string(ProbeMethod method) { return method == ProbeMethod::kCurve ? "curve" : "threshold"; }

core::IndentedSample ScanConfig::indented_sample() const {
  core::IndentedSample s;
  s.tip_radius_m = robot.tip_radius_m;
  s.poisson_ratio = sample.poisson_ratio;
  if (sample.thickness_mm) s.thickness_m = core::mm_to_m(*sample.thickness_mm);
  s.bonded = sample.bonded;
  return s;
}

core::ContactFitOptions ScanConfig::curve_fit_options() const {
  core::ContactFitOptions o;
  o.min_rise_n = core::grams_to_newtons(probe.contact_threshold_g);
  // A contact more uncertain than a fifth of the depth leaves the modulus uncertain by about a
  // third (dE / E ~ 1.5 dz / d): too noisy to report.
  o.max_contact_sigma_m = 0.2 * core::mm_to_m(probe.depth_mm);
  return o;
}

}  // namespace palp::scan

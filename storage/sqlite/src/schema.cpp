#include "schema.hpp"

namespace palp::storage::detail {

namespace {

// Version 1: scan sessions. Times are UTC ISO 8601 text; measurements that do
// not exist are NULL. Units are in the column names.
constexpr std::string_view kV1 = R"sql(
PRAGMA application_id = 1346456656;
CREATE TABLE scans (
  id               INTEGER PRIMARY KEY AUTOINCREMENT,
  uuid             TEXT NOT NULL UNIQUE,
  started_at       TEXT NOT NULL,
  finished_at      TEXT,
  status           TEXT NOT NULL CHECK (status IN ('running', 'complete', 'interrupted', 'failed')),
  operator         TEXT NOT NULL DEFAULT '',
  sample           TEXT NOT NULL DEFAULT '',
  notes            TEXT NOT NULL DEFAULT '',
  strategy         TEXT NOT NULL DEFAULT 'raster',
  config_text      TEXT NOT NULL,
  config_hash      TEXT NOT NULL,
  software_version TEXT NOT NULL,
  planned_points   INTEGER NOT NULL DEFAULT 0 CHECK (planned_points >= 0)
);
CREATE TABLE samples (
  id                 INTEGER PRIMARY KEY,
  scan_id            INTEGER NOT NULL REFERENCES scans(id) ON DELETE CASCADE,
  ix                 INTEGER NOT NULL CHECK (ix >= 0),
  iy                 INTEGER NOT NULL CHECK (iy >= 0),
  x_mm               REAL,
  y_mm               REAL,
  contact_z_mm       REAL,
  depth_mm           REAL,
  tau_before_1_g     REAL,
  tau_before_2_g     REAL,
  tau_before_3_g     REAL,
  tau_contact_1_g    REAL,
  tau_contact_2_g    REAL,
  tau_contact_3_g    REAL,
  theta_l_rad        REAL,
  delta_rad          REAL,
  force_x_n          REAL,
  force_y_n          REAL,
  force_z_n          REAL,
  normal_force_n     REAL,
  stiffness_n_per_mm REAL,
  residual           REAL,
  flags              INTEGER NOT NULL DEFAULT 0 CHECK (flags >= 0),
  probe_order        INTEGER NOT NULL CHECK (probe_order >= 0),
  strategy           TEXT NOT NULL DEFAULT 'raster',
  started_s          REAL,
  finished_s         REAL,
  recorded_at        TEXT NOT NULL,
  UNIQUE (scan_id, ix, iy)
);
CREATE INDEX samples_by_order ON samples (scan_id, probe_order);
CREATE TABLE events (
  id      INTEGER PRIMARY KEY,
  scan_id INTEGER REFERENCES scans(id) ON DELETE CASCADE,
  time    TEXT NOT NULL,
  level   TEXT NOT NULL CHECK (level IN ('debug', 'info', 'warning', 'error')),
  kind    TEXT NOT NULL,
  message TEXT NOT NULL
);
CREATE INDEX events_by_scan ON events (scan_id, id);
)sql";

// Version 2: stiffness maps and their peaks.
constexpr std::string_view kV2 = R"sql(
CREATE TABLE maps (
  id            INTEGER PRIMARY KEY,
  scan_id       INTEGER NOT NULL REFERENCES scans(id) ON DELETE CASCADE,
  kind          TEXT NOT NULL DEFAULT 'stiffness',
  resolution_mm REAL NOT NULL CHECK (resolution_mm > 0),
  image_path    TEXT NOT NULL,
  grid_csv_path TEXT NOT NULL DEFAULT '',
  grid_raw_path TEXT NOT NULL DEFAULT '',
  created_at    TEXT NOT NULL
);
CREATE INDEX maps_by_scan ON maps (scan_id, id);
CREATE TABLE peaks (
  id                  INTEGER PRIMARY KEY,
  map_id              INTEGER NOT NULL REFERENCES maps(id) ON DELETE CASCADE,
  rank                INTEGER NOT NULL CHECK (rank >= 1),
  x_mm                REAL NOT NULL,
  y_mm                REAL NOT NULL,
  stiffness_n_per_mm  REAL NOT NULL,
  prominence_n_per_mm REAL NOT NULL,
  area_mm2            REAL NOT NULL,
  diameter_mm         REAL NOT NULL,
  UNIQUE (map_id, rank)
);
)sql";

// Version 3: calibrations of a rig (the robot's kinematics, the load cells, the sample's
// registration), and the calibrations each scan ran with. The values, their fit quality and
// the raw measurements are JSON objects, so that a kind can grow fields without a migration;
// `rig` names the rig they belong to (calibrations of one rig never apply to another).
constexpr std::string_view kV3 = R"sql(
CREATE TABLE calibrations (
  id                INTEGER PRIMARY KEY AUTOINCREMENT,
  kind              TEXT NOT NULL CHECK (kind IN ('kinematics', 'loadcells', 'registration')),
  created_at        TEXT NOT NULL,
  operator          TEXT NOT NULL DEFAULT '',
  software_version  TEXT NOT NULL,
  rig               TEXT NOT NULL,
  values_json       TEXT NOT NULL CHECK (json_valid(values_json)),
  quality_json      TEXT NOT NULL CHECK (json_valid(quality_json)),
  measurements_json TEXT NOT NULL CHECK (json_valid(measurements_json))
);
CREATE INDEX calibrations_by_kind_and_rig ON calibrations (kind, rig, id);
ALTER TABLE scans ADD COLUMN kinematics_calibration_id INTEGER REFERENCES calibrations(id);
ALTER TABLE scans ADD COLUMN loadcells_calibration_id INTEGER REFERENCES calibrations(id);
)sql";

// Version 4: validations of the intrinsic force sensing against known tip loads (the paper's
// Experiment I), one row per load and configuration with the averages over the repeats. The
// calibration ids say which calibration records were in force (NULL: the config's own values).
constexpr std::string_view kV4 = R"sql(
CREATE TABLE validations (
  id                        INTEGER PRIMARY KEY,
  created_at                TEXT NOT NULL,
  operator                  TEXT NOT NULL DEFAULT '',
  software_version          TEXT NOT NULL,
  config_text               TEXT NOT NULL,
  plan_text                 TEXT NOT NULL,
  weights                   TEXT NOT NULL,
  kinematics_calibration_id INTEGER REFERENCES calibrations(id),
  loadcells_calibration_id  INTEGER REFERENCES calibrations(id),
  model_kappa               REAL NOT NULL,
  model_theta_c_deg         REAL NOT NULL,
  repeats                   INTEGER NOT NULL CHECK (repeats >= 1),
  error_mean_g              REAL NOT NULL,
  error_std_g               REAL NOT NULL,
  image_path                TEXT NOT NULL DEFAULT ''
);
CREATE TABLE validation_rows (
  id            INTEGER PRIMARY KEY,
  validation_id INTEGER NOT NULL REFERENCES validations(id) ON DELETE CASCADE,
  row_index     INTEGER NOT NULL CHECK (row_index >= 0),
  theta_deg     REAL NOT NULL,
  delta_deg     REAL NOT NULL,
  direction_deg REAL NOT NULL,
  load_g        REAL NOT NULL,
  actual_x_g    REAL NOT NULL,
  actual_y_g    REAL NOT NULL,
  sensed_x_g    REAL NOT NULL,
  sensed_y_g    REAL NOT NULL,
  error_x_g     REAL NOT NULL,
  error_y_g     REAL NOT NULL,
  spread_x_g    REAL NOT NULL,
  spread_y_g    REAL NOT NULL,
  UNIQUE (validation_id, row_index)
);
)sql";

// Version 5: the sample's registration. A scan run with a registration record plans and
// stores its points in sample coordinates (x_mm, y_mm: frame K); the stage position each was
// probed at is kept beside them (stage_x_mm, stage_y_mm). NULL stage coordinates (every
// sample of an older or unregistered scan) mean x_mm, y_mm are the stage's.
constexpr std::string_view kV5 = R"sql(
ALTER TABLE scans ADD COLUMN registration_calibration_id INTEGER REFERENCES calibrations(id);
ALTER TABLE samples ADD COLUMN stage_x_mm REAL;
ALTER TABLE samples ADD COLUMN stage_y_mm REAL;
)sql";

// Version 6: continuous (sliding) palpation. The surface registration's lattice contacts are
// stored once per scan, so that a resumed scan refits the surface without probing again
// (contact_z_mm NULL: no contact found there, flagged). Each slid line is one scan_lines row
// stored together with all its readings in one transaction: a line either has its row and
// every reading or neither, and a resume redoes exactly the lines without a row. Readings
// carry the scan coordinates (x_mm, y_mm: the sample's with a registration, else the
// stage's) and the stage position beside them, as samples do; forces are the sensed tip
// force F_T_B and its normal and friction components.
constexpr std::string_view kV6 = R"sql(
CREATE TABLE surface_contacts (
  id           INTEGER PRIMARY KEY,
  scan_id      INTEGER NOT NULL REFERENCES scans(id) ON DELETE CASCADE,
  point_order  INTEGER NOT NULL CHECK (point_order >= 0),
  ix           INTEGER NOT NULL CHECK (ix >= 0),
  iy           INTEGER NOT NULL CHECK (iy >= 0),
  x_mm         REAL NOT NULL,
  y_mm         REAL NOT NULL,
  stage_x_mm   REAL NOT NULL,
  stage_y_mm   REAL NOT NULL,
  contact_z_mm REAL,
  UNIQUE (scan_id, point_order)
);
CREATE TABLE scan_lines (
  id          INTEGER PRIMARY KEY,
  scan_id     INTEGER NOT NULL REFERENCES scans(id) ON DELETE CASCADE,
  line_index  INTEGER NOT NULL CHECK (line_index >= 0),
  axis        TEXT NOT NULL CHECK (axis IN ('x', 'y')),
  segments    INTEGER NOT NULL CHECK (segments >= 0),
  flags       INTEGER NOT NULL DEFAULT 0 CHECK (flags >= 0),
  started_s   REAL,
  finished_s  REAL,
  recorded_at TEXT NOT NULL,
  UNIQUE (scan_id, line_index)
);
CREATE TABLE readings (
  id               INTEGER PRIMARY KEY,
  line_id          INTEGER NOT NULL REFERENCES scan_lines(id) ON DELETE CASCADE,
  time_s           REAL NOT NULL,
  x_mm             REAL NOT NULL,
  y_mm             REAL NOT NULL,
  stage_x_mm       REAL NOT NULL,
  stage_y_mm       REAL NOT NULL,
  stage_z_mm       REAL NOT NULL,
  tau_1_g          REAL NOT NULL,
  tau_2_g          REAL NOT NULL,
  tau_3_g          REAL NOT NULL,
  force_x_n        REAL NOT NULL,
  force_y_n        REAL NOT NULL,
  force_z_n        REAL NOT NULL,
  normal_force_n   REAL NOT NULL,
  friction_force_n REAL NOT NULL,
  residual         REAL NOT NULL,
  flags            INTEGER NOT NULL DEFAULT 0 CHECK (flags >= 0)
);
CREATE INDEX readings_by_line ON readings (line_id, id);
)sql";

// Version 7: the registration's contacts are stored one by one as they are found, each in its
// own transaction, and a resumed scan searches only the lattice points without a row (it refits
// once the lattice is complete). recorded_at is each contact's commit time (NULL for contacts
// stored by version 6, which wrote the whole lattice at once). The version is raised for the
// change in meaning as much as for the column: an older palpate would take a partly stored
// lattice for a whole registration, so it must refuse such a file rather than resume it.
constexpr std::string_view kV7 = R"sql(
ALTER TABLE surface_contacts ADD COLUMN recorded_at TEXT;
)sql";

// Version 8: force-indentation curves. Each probe keeps its curve (curve_readings, stored in
// the sample's own transaction), its contact is the point fitted to the curve, and its modulus
// comes from a Hertz fit of it. contact_method says which contact a sample has: 'fit', or
// 'threshold' for samples of older scans (NULL, read as 'threshold'), whose contact is the
// threshold crossing.
constexpr std::string_view kV8 = R"sql(
ALTER TABLE samples ADD COLUMN contact_method TEXT CHECK (contact_method IN ('fit', 'threshold'));
ALTER TABLE samples ADD COLUMN contact_sigma_mm REAL;
ALTER TABLE samples ADD COLUMN modulus_kpa REAL;
ALTER TABLE samples ADD COLUMN baseline_n REAL;
ALTER TABLE samples ADD COLUMN fit_rms_n REAL;
CREATE TABLE curve_readings (
  id             INTEGER PRIMARY KEY,
  sample_id      INTEGER NOT NULL REFERENCES samples(id) ON DELETE CASCADE,
  time_s         REAL NOT NULL,
  stage_z_mm     REAL NOT NULL,
  tau_1_g        REAL NOT NULL,
  tau_2_g        REAL NOT NULL,
  tau_3_g        REAL NOT NULL,
  normal_force_n REAL NOT NULL
);
CREATE INDEX curve_readings_by_sample ON curve_readings (sample_id, id);
)sql";

// Version 9: a continuous scan with probe.method = "curve" registers its surface through contacts
// fitted to curves; each keeps the fit's stated uncertainty (NULL: a threshold crossing, no
// contact, or a contact stored before).
constexpr std::string_view kV9 = R"sql(
ALTER TABLE surface_contacts ADD COLUMN contact_sigma_mm REAL;
)sql";

// Version 10: several rigs write scans into one database, and each scan names the rig that ran
// it ([scan] rig). Scans stored before have none (empty text): which rig ran them is not known.
constexpr std::string_view kV10 = R"sql(
ALTER TABLE scans ADD COLUMN rig TEXT NOT NULL DEFAULT '';
CREATE INDEX scans_by_rig ON scans (rig, id);
)sql";

// Version 11: the surface through a raster or adaptive scan's fitted contacts
// (mapping/scan/maps/stiffness_surface.hpp). surface_z_mm is its stage Z at the sample's point
// and surface_sigma_mm its standard uncertainty there; when set, the sample's normal force,
// stiffness, modulus, baseline and fit residual are read at that contact from its curve, while
// contact_z_mm stays the curve's own fitted contact. NULL: the numbers are read at contact_z_mm
// (no surface held, a threshold scan, a continuous scan, or a sample stored before).
constexpr std::string_view kV11 = R"sql(
ALTER TABLE samples ADD COLUMN surface_z_mm REAL;
ALTER TABLE samples ADD COLUMN surface_sigma_mm REAL;
)sql";

}  // namespace

const std::vector<std::string_view>& migrations() {
  static const std::vector<std::string_view> all = {kV1, kV2, kV3, kV4, kV5, kV6, kV7, kV8, kV9, kV10, kV11};
  return all;
}

}  // namespace palp::storage::detail

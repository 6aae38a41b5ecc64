#!/usr/bin/env python3
"""Fails when a source file includes a header of a layer above its own, or a library its
layer must not use. The layers, lowest first:

  core              kinematics, statics, sensing             Eigen only
  devices           capability interfaces, transports,       core, Boost.Asio
                    rig lock, the load-cell board
  devices/grbl      the GRBL 1.1 family (protocol, link,     devices, core
                    controller, stage, actuation unit)
  devices/operator_io the operator in the loop (weights,     devices, core
                    marks, angles; the terminal, the pulley)
  devices/factory   opens a rig by URI as capabilities       grbl, devices, core
  devices/config    strict TOML tables                       core, toml++
  devices/sim       the physics simulator and emulators      grbl, operator_io, devices, config, toml++
  storage/sql       the neutral SQL seam, StorageError       nothing
  storage/sqlite    the SQLite backend                       sql, SQLiteCpp
  storage/postgres  the PostgreSQL backend                   sql, libpq
  storage           repositories, run lock, open by target   sql, the backends (repositories: the seam only)
  mapping/field     map making                               core, OpenCV
  mapping/adaptive  adaptive sampling                        field, Eigen
  mapping/scan      the scan's configuration                 adaptive, devices, config
  mapping/rig       the rig's devices opened, the Rig        scan config, devices, the simulator
  mapping/scan/probe    probe cycle, registration, sliding   rig, scan config, field, storage
  mapping/scan/plan     planners, sequences, estimates       probe, adaptive
  mapping/scan/maps     stored scans to map files            plan
  mapping/scan/session  the lifecycle and the strategies     maps
  mapping/procedures    calibration, registration, validation  session, rig
  mapping/compare       strategies scored on the phantom     procedures, the simulator
  app/console       the operator console (HTTP, WebSocket)   procedures and below, Boost.Beast
  app               the palpate program                      everything

Only rig, compare, app and tests may include the simulator (palp/devices/sim/). The device rooms
go one way: grbl and operator_io sit on the base (devices) and never on each other; the factory,
the one place that picks a driver family for a URI, sits on grbl and the base; nothing above the
factory but the simulator and the app names a family.

The device rooms go one way: grbl and operator_io sit on the base (devices) and never on each
other; the factory, the one place that picks a driver family for a URI, sits on grbl and the
base; nothing above the factory but the simulator (and the app) names a family.

Usage: check_layers.py SOURCE_ROOT. Prints every violation and exits 1 if there is one.
"""
import pathlib
import re
import sys

# Room of a source file, by its folder (longest prefix wins).
ROOMS = {
    "core": "core",
    "devices": "devices",
    "devices/config": "config",
    "devices/grbl": "grbl",
    "devices/factory": "factory",
    "devices/operator_io": "operator_io",
    "devices/grbl": "grbl",
    "devices/factory": "factory",
    "devices/operator_io": "operator_io",
    "devices/sim": "sim",
    "storage": "storage",
    "storage/sql": "storage_sql",
    "storage/sqlite": "storage_sqlite",
    "storage/postgres": "storage_pg",
    "mapping/field": "field",
    "mapping/adaptive": "adaptive",
    "mapping/scan": "scan_config",
    "mapping/rig": "rig",
    "mapping/scan/probe": "probe",
    "mapping/scan/plan": "plan",
    "mapping/scan/maps": "maps",
    "mapping/scan/session": "session",
    "mapping/procedures": "procedures",
    "mapping/compare": "compare",
    "app": "app",
    "app/console": "console",
}

# Room of an included project header, by its include path (first match wins).
HEADER_ROOMS = [
    ("palp/devices/sim/", "sim"),
    ("palp/devices/operator_io/", "operator_io"),
    ("palp/devices/grbl/", "grbl"),
    ("palp/devices/factory/", "factory"),
    ("palp/devices/operator_io/", "operator_io"),
    ("palp/devices/grbl/", "grbl"),
    ("palp/devices/factory/", "factory"),
    ("palp/devices/", "devices"),
    ("palp/core/", "core"),
    ("palp/config/", "config"),
    # The storage error sits with the seam, below every storage room, and is seen by all.
    ("palp/storage/storage_error.hpp", "storage_error"),
    ("palp/storage/sql/", "storage_sql"),
    ("palp/storage/sqlite/", "storage_sqlite"),
    ("palp/storage/postgres/", "storage_pg"),
    ("palp/storage/", "storage"),
    ("palp/mapping/field/", "field"),
    ("palp/mapping/adaptive/", "adaptive"),
    ("palp/mapping/rig/", "rig"),
    ("palp/mapping/scan/probe/", "probe"),
    ("palp/mapping/scan/plan/", "plan"),
    ("palp/mapping/scan/maps/", "maps"),
    ("palp/mapping/scan/session/", "session"),
    ("palp/mapping/scan/", "scan_config"),
    ("palp/mapping/procedures/", "procedures"),
    ("palp/mapping/compare/", "compare"),
    ("palp/console/", "console"),
]

_BASE = {"devices", "factory", "operator_io", "storage", "storage_error", "core"}
_PROBE = {"probe", "scan_config", "rig", "field", "adaptive"} | _BASE
_PLAN = {"plan"} | _PROBE
_MAPS = {"maps"} | _PLAN
_SESSION = {"session"} | _MAPS
_PROCEDURES = {"procedures", "config"} | _SESSION

ALLOWED = {
    "core": {"core"},
    "devices": {"devices", "core"},
    "config": {"config", "core"},
    "grbl": {"grbl", "devices", "core"},
    "operator_io": {"operator_io", "devices", "core"},
    "factory": {"factory", "grbl", "devices", "core"},
    "sim": {"sim", "config", "grbl", "operator_io", "devices", "core"},
    "storage_sql": {"storage_sql", "storage_error"},
    "storage_sqlite": {"storage_sqlite", "storage_sql", "storage_error"},
    "storage_pg": {"storage_pg", "storage_sql", "storage_error"},
    "storage": {"storage", "storage_sql", "storage_sqlite", "storage_pg", "storage_error"},
    "field": {"field", "core"},
    "adaptive": {"adaptive", "field", "core"},
    "rig": {"rig", "devices", "factory", "operator_io", "sim", "config", "core"},
    "scan_config": {"scan_config", "rig", "adaptive", "field", "devices", "config", "core"},
    "probe": _PROBE,
    "plan": _PLAN,
    "maps": _MAPS,
    "session": _SESSION,
    "procedures": _PROCEDURES,
    # Besides rig, the one room that reads the simulator: its phantom's truth scores the maps.
    "compare": {"compare", "sim"} | _PROCEDURES,
    # The console drives the rig through the rig room and the device interfaces, never a
    # simulator or a driver family directly.
    "console": {"console"} | _PROCEDURES,
    "app": {"app", "console", "compare", "sim", "grbl"} | _PROCEDURES,
}

# Third-party headers a room must not include.
# The rig and the scan read configuration through palp::config_reader (StrictTable,
# toml_document.hpp), never toml++ itself.
# Above storage nothing talks SQL: no SQL library, no seam (palp/storage/sql/), no backend.
_SQL = ["sqlite", "SQLiteCpp/", "libpq", "pqxx/", "palp/storage/sql/", "palp/storage/sqlite/",
        "palp/storage/postgres/"]
_SCAN_FORBIDDEN = ["CLI/", "toml++/"] + _SQL
FORBIDDEN_LIBRARIES = {
    "core": ["boost/", "opencv2/", "toml++/", "sqlite", "SQLiteCpp/", "nlohmann/", "fmt/", "CLI/"],
    "devices": ["opencv2/", "toml++/", "sqlite", "SQLiteCpp/", "CLI/"],
    "config": ["opencv2/", "sqlite", "SQLiteCpp/", "CLI/"],
    "grbl": ["opencv2/", "toml++/", "sqlite", "SQLiteCpp/", "CLI/"],
    "operator_io": ["opencv2/", "toml++/", "sqlite", "SQLiteCpp/", "CLI/"],
    "factory": ["opencv2/", "toml++/", "sqlite", "SQLiteCpp/", "CLI/"],
    "grbl": ["opencv2/", "toml++/", "sqlite", "SQLiteCpp/", "CLI/"],
    "operator_io": ["opencv2/", "toml++/", "sqlite", "SQLiteCpp/", "CLI/"],
    "factory": ["opencv2/", "toml++/", "sqlite", "SQLiteCpp/", "CLI/"],
    "sim": ["opencv2/", "sqlite", "SQLiteCpp/", "CLI/"],
    "storage_sql": ["opencv2/", "toml++/", "boost/asio", "CLI/", "sqlite", "SQLiteCpp/", "libpq", "pqxx/"],
    "storage_sqlite": ["opencv2/", "toml++/", "boost/asio", "CLI/", "libpq", "pqxx/"],
    "storage_pg": ["opencv2/", "toml++/", "boost/asio", "CLI/", "sqlite", "SQLiteCpp/"],
    # The repositories and the run lock reach SQL through the seam only (database.cpp, which
    # includes the backends' own headers, picks one).
    "storage": ["opencv2/", "toml++/", "boost/asio", "CLI/", "sqlite", "SQLiteCpp/", "libpq", "pqxx/"],
    "field": ["boost/asio", "toml++/", "CLI/"] + _SQL,
    "adaptive": ["opencv2/", "boost/asio", "toml++/", "CLI/"] + _SQL,
    # The scan drives devices through their capability interfaces only: a new controller family
    # is a new driver and emulator, never an edit of the scan.
    "scan_config": _SCAN_FORBIDDEN,
    "rig": ["CLI/", "toml++/", "opencv2/"] + _SQL,  # grbl is not in its rooms: it opens devices by URI
    "probe": _SCAN_FORBIDDEN,
    "plan": _SCAN_FORBIDDEN,
    "maps": _SCAN_FORBIDDEN,
    "session": _SCAN_FORBIDDEN,
    "procedures": _SCAN_FORBIDDEN,
    "compare": _SCAN_FORBIDDEN,
    "console": ["CLI/", "palp/devices/grbl/", "palp/devices/sim/"] + _SQL,
    "app": _SQL,
}

# Public headers (a room's include/ folder) of these rooms must not pull in toml++, directly or
# through the config reader's headers: their users see configuration as data (key_list.hpp,
# document.hpp), never a TOML tree.
TOML_FREE_PUBLIC_HEADERS = {"config", "rig", "scan"}
TOML_HEADERS = ["toml++/", "palp/config/strict_table.hpp", "palp/config/toml_document.hpp"]

# Public headers (a room's include/ folder) of these rooms must not pull in toml++, directly or
# through the config reader's headers: their users see configuration as data (key_list.hpp,
# document.hpp), never a TOML tree.
TOML_FREE_PUBLIC_HEADERS = {"config", "rig", "scan_config", "probe", "plan", "maps", "session"}
TOML_HEADERS = ["toml++/", "palp/config/strict_table.hpp", "palp/config/toml_document.hpp"]

INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]')


def room_of_file(relative: str):
    best = None
    for folder, room in ROOMS.items():
        if relative == folder or relative.startswith(folder + "/"):
            if best is None or len(folder) > len(best[0]):
                best = (folder, room)
    return best[1] if best else None


def room_of_header(include: str):
    for prefix, room in HEADER_ROOMS:
        if include.startswith(prefix):
            return room
    return None


def main() -> int:
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
    violations = []
    checked = 0
    for path in sorted(root.rglob("*")):
        if path.suffix not in (".cpp", ".hpp", ".h") or "build" in path.relative_to(root).parts[:1]:
            continue
        relative = path.relative_to(root).as_posix()
        room = room_of_file(relative)
        if room is None:
            continue
        checked += 1
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), start=1):
            match = INCLUDE.match(line)
            if not match:
                continue
            header = match.group(1)
            target = room_of_header(header)
            if target is not None and target not in ALLOWED[room]:
                violations.append(f"{relative}:{number}: {room} must not include {header} ({target} is above it)")
            for library in FORBIDDEN_LIBRARIES[room]:
                if header.startswith(library):
                    violations.append(f"{relative}:{number}: {room} must not use {header}")
            if room in TOML_FREE_PUBLIC_HEADERS and "/include/" in f"/{relative}":
                for toml in TOML_HEADERS:
                    if header.startswith(toml):
                        violations.append(f"{relative}:{number}: a public header of {room} must not include {header}")
            if room in TOML_FREE_PUBLIC_HEADERS and "/include/" in f"/{relative}":
                for toml in TOML_HEADERS:
                    if header.startswith(toml):
                        violations.append(f"{relative}:{number}: a public header of {room} must not include {header}")
    for v in violations:
        print(v)
    print(f"check_layers: {checked} files, {len(violations)} violations")
    return 1 if violations or checked == 0 else 0


if __name__ == "__main__":
    sys.exit(main())

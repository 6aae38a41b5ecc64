#!/usr/bin/env python3
"""Fails when a source file includes a header of a layer above its own, or a library its
layer must not use. The layers, lowest first:

  core            kinematics, statics, sensing           Eigen only
  devices         drivers over transports                core, Boost.Asio
  devices/config  key lists, parse_toml, strict tables   core, toml++ (in reader/ and src/ only)
  devices/sim     the physics simulator and emulators    devices, config, toml++
  storage         SQLite schema and repositories         SQLiteCpp
  mapping/field   map making                             core, OpenCV
  mapping/adaptive adaptive sampling                     field, Eigen
  mapping/rig     the rig's configuration, the simulator devices, sim, config (no toml++)
  mapping/scan    config, planners, probe cycle, sessions all of the above (no toml++)
  app/console     the operator console (HTTP, WebSocket) scan, storage, field, devices, Boost.Beast
  app             the palpate program                    everything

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
    "devices/sim": "sim",
    "storage": "storage",
    "mapping/field": "field",
    "mapping/adaptive": "adaptive",
    "mapping/rig": "rig",
    "mapping/scan": "scan",
    "app": "app",
    "app/console": "console",
}

# Room of an included project header, by its include path.
HEADER_ROOMS = [
    ("palp/devices/sim/", "sim"),
    ("palp/devices/", "devices"),
    ("palp/core/", "core"),
    ("palp/config/", "config"),
    ("palp/storage/", "storage"),
    ("palp/mapping/field/", "field"),
    ("palp/mapping/adaptive/", "adaptive"),
    ("palp/mapping/rig/", "rig"),
    ("palp/mapping/scan/", "scan"),
    ("palp/console/", "console"),
]

ALLOWED = {
    "core": {"core"},
    "devices": {"devices", "core"},
    "config": {"config", "core"},
    "sim": {"sim", "config", "devices", "core"},
    "storage": {"storage"},
    "field": {"field", "core"},
    "adaptive": {"adaptive", "field", "core"},
    "rig": {"rig", "sim", "devices", "config", "core"},
    "scan": {"scan", "rig", "adaptive", "field", "devices", "sim", "config", "storage", "core"},
    # The console drives the rig through the scan's rig and the device interfaces, never a
    # simulator or a driver family directly.
    "console": {"console", "scan", "adaptive", "field", "devices", "config", "storage", "core"},
    "app": {"app", "console", "scan", "rig", "adaptive", "field", "devices", "sim", "config", "storage", "core"},
}

# Third-party headers a room must not include.
FORBIDDEN_LIBRARIES = {
    "core": ["boost/", "opencv2/", "toml++/", "sqlite", "SQLiteCpp/", "nlohmann/", "fmt/", "CLI/"],
    "devices": ["opencv2/", "toml++/", "sqlite", "SQLiteCpp/", "CLI/"],
    "config": ["opencv2/", "sqlite", "SQLiteCpp/", "CLI/"],
    "sim": ["opencv2/", "sqlite", "SQLiteCpp/", "CLI/"],
    "storage": ["opencv2/", "toml++/", "boost/asio", "CLI/"],
    "field": ["boost/asio", "toml++/", "sqlite", "SQLiteCpp/", "CLI/"],
    "adaptive": ["opencv2/", "boost/asio", "toml++/", "sqlite", "SQLiteCpp/", "CLI/"],
    # The scan drives devices through their capability interfaces only: a new controller family
    # is a new driver and emulator, never an edit of the scan.
    # The rig and the scan read configuration through palp::config_reader (StrictTable,
    # toml_document.hpp), never toml++ itself.
    "rig": ["CLI/", "toml++/", "opencv2/", "sqlite", "SQLiteCpp/", "palp/devices/grbl_"],
    "scan": ["CLI/", "toml++/", "palp/devices/grbl_"],
    "console": ["CLI/", "palp/devices/grbl_", "palp/devices/sim/"],
    "app": [],
}

# Public headers (a room's include/ folder) of these rooms must not pull in toml++, directly or
# through the config reader's headers: their users see configuration as data (key_list.hpp,
# document.hpp), never a TOML tree.
TOML_FREE_PUBLIC_HEADERS = {"config", "rig", "scan"}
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
    for v in violations:
        print(v)
    print(f"check_layers: {checked} files, {len(violations)} violations")
    return 1 if violations or checked == 0 else 0


if __name__ == "__main__":
    sys.exit(main())

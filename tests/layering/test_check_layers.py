#!/usr/bin/env python3
"""The layering check must be able to fail: a core file that includes a device header, a
driver that includes toml++, and the config reader or a driver reaching past their rooms are
all reported, as are the device rooms reaching sideways or down past the factory (the base
naming GRBL, GRBL and the operator rooms naming each other); a clean tree passes."""
import pathlib
import subprocess
import sys
import tempfile

CHECK = pathlib.Path(__file__).with_name("check_layers.py")


def run(tree: dict) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory() as root:
        for name, text in tree.items():
            path = pathlib.Path(root, name)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
        return subprocess.run([sys.executable, str(CHECK), root], capture_output=True, text=True)


clean = run({"core/src/a.cpp": '#include "palp/core/a.hpp"\n#include <Eigen/Core>\n',
             "mapping/rig/src/r.cpp": '#include "palp/config/strict_table.hpp"\n#include "palp/devices/sim/simulator.hpp"\n',
             "devices/config/reader/palp/config/strict_table.hpp": '#include <toml++/toml.h>\n',
             "mapping/scan/src/t.cpp": '#include "palp/mapping/rig/rig_config.hpp"\n',
             "mapping/scan/session/src/s.cpp": '#include "palp/mapping/scan/maps/scan_map.hpp"\n',
             "devices/sim/src/w.cpp": '#include "palp/config/strict_table.hpp"\n',
             "devices/config/src/c.cpp": '#include "palp/core/config_error.hpp"\n#include <toml++/toml.h>\n',
             "devices/grbl/src/g.cpp": '#include "palp/devices/transport.hpp"\n',
             "devices/operator_io/src/o.cpp": '#include "palp/devices/positioner.hpp"\n',
             "devices/factory/src/f.cpp": '#include "palp/devices/grbl/grbl_stage.hpp"\n',
             "devices/sim/src/e.cpp": '#include "palp/devices/grbl/grbl_protocol.hpp"\n',
             "mapping/rig/src/f.cpp": '#include "palp/devices/factory/device_factory.hpp"\n'})
assert clean.returncode == 0, clean.stdout

upward = run({"core/src/a.cpp": '#include "palp/devices/stage.hpp"\n'})
assert upward.returncode == 1 and "core must not include palp/devices/stage.hpp" in upward.stdout, upward.stdout

library = run({"devices/src/d.cpp": "#include <toml++/toml.hpp>\n"})
assert library.returncode == 1 and "devices must not use toml++/toml.hpp" in library.stdout, library.stdout

config_up = run({"devices/config/src/c.cpp": '#include "palp/devices/transport.hpp"\n'})
assert config_up.returncode == 1 and "config must not include palp/devices/transport.hpp" in config_up.stdout, \
    config_up.stdout

driver_config = run({"devices/src/d.cpp": '#include "palp/config/strict_table.hpp"\n'})
assert driver_config.returncode == 1, driver_config.stdout

sideways = run({"mapping/field/src/f.cpp": '#include "palp/mapping/adaptive/gp_kernel.hpp"\n'})
assert sideways.returncode == 1, sideways.stdout
grbl_in_scan = run({"mapping/scan/probe/src/s.cpp": '#include "palp/devices/grbl/grbl_stage.hpp"\n'})
assert grbl_in_scan.returncode == 1 and "probe must not include palp/devices/grbl/grbl_stage.hpp" in \
    grbl_in_scan.stdout

sim_in_session = run({"mapping/scan/session/src/s.cpp": '#include "palp/devices/sim/simulator.hpp"\n'})
assert sim_in_session.returncode == 1 and "session must not include palp/devices/sim/simulator.hpp" in \
    sim_in_session.stdout, sim_in_session.stdout

maps_up = run({"mapping/scan/maps/src/m.cpp": '#include "palp/mapping/scan/session/scan_session.hpp"\n'})
assert maps_up.returncode == 1, maps_up.stdout

scan_up_to_procedures = run({"mapping/scan/plan/src/p.cpp": '#include "palp/mapping/procedures/validation.hpp"\n'})
assert scan_up_to_procedures.returncode == 1, scan_up_to_procedures.stdout
base_grbl = run({"devices/src/d.cpp": '#include "palp/devices/grbl/grbl_stage.hpp"\n'})
assert base_grbl.returncode == 1 and "devices must not include palp/devices/grbl/grbl_stage.hpp" in base_grbl.stdout, \
    base_grbl.stdout
grbl_operator = run({"devices/grbl/src/g.cpp": '#include "palp/devices/operator_io/tip_loader.hpp"\n'})
assert grbl_operator.returncode == 1 and "grbl must not include" in grbl_operator.stdout, grbl_operator.stdout
operator_grbl = run({"devices/operator_io/src/o.cpp": '#include "palp/devices/grbl/grbl_controller.hpp"\n'})
assert operator_grbl.returncode == 1 and "operator_io must not include" in operator_grbl.stdout, operator_grbl.stdout
grbl_factory = run({"devices/grbl/src/g.cpp": '#include "palp/devices/factory/device_factory.hpp"\n'})
assert grbl_factory.returncode == 1 and "grbl must not include" in grbl_factory.stdout, grbl_factory.stdout
grbl_in_console = run({"app/console/src/c.cpp": '#include "palp/devices/grbl/grbl_stage.hpp"\n'})
assert grbl_in_console.returncode == 1 and "console must not use palp/devices/grbl/" in grbl_in_console.stdout, \
    grbl_in_console.stdout
toml_in_scan = run({"mapping/scan/src/s.cpp": "#include <toml++/toml.h>\n"})
assert toml_in_scan.returncode == 1 and "scan_config must not use toml++/toml.h" in toml_in_scan.stdout, toml_in_scan.stdout
toml_in_rig = run({"mapping/rig/src/r.cpp": "#include <toml++/toml.h>\n"})
assert toml_in_rig.returncode == 1 and "rig must not use toml++/toml.h" in toml_in_rig.stdout, toml_in_rig.stdout
reader_in_header = run({"mapping/rig/include/palp/mapping/rig/r.hpp": '#include "palp/config/strict_table.hpp"\n'})
assert reader_in_header.returncode == 1 and \
    "a public header of rig must not include palp/config/strict_table.hpp" in reader_in_header.stdout, \
    reader_in_header.stdout
toml_in_config_header = run({"devices/config/include/palp/config/k.hpp": "#include <toml++/toml.h>\n"})
assert toml_in_config_header.returncode == 1, toml_in_config_header.stdout
rig_up = run({"mapping/rig/src/r.cpp": '#include "palp/mapping/scan/scan_config.hpp"\n'})
assert rig_up.returncode == 1 and "rig must not include palp/mapping/scan/scan_config.hpp" in rig_up.stdout, \
    rig_up.stdout
seam_in_session = run({"mapping/scan/session/src/s.cpp": '#include "palp/storage/sql/statement.hpp"\n'})
assert seam_in_session.returncode == 1 and "session must not use palp/storage/sql/statement.hpp" in \
    seam_in_session.stdout, seam_in_session.stdout
libpq_in_cli = run({"app/cli/c.cpp": "#include <libpq-fe.h>\n"})
assert libpq_in_cli.returncode == 1 and "app must not use libpq-fe.h" in libpq_in_cli.stdout, libpq_in_cli.stdout
sqlite_in_repositories = run({"storage/src/r.cpp": "#include <SQLiteCpp/Statement.h>\n"})
assert sqlite_in_repositories.returncode == 1, sqlite_in_repositories.stdout
backend_below_seam = run({"storage/sql/src/s.cpp": '#include "palp/storage/sqlite/sqlite_database.hpp"\n'})
assert backend_below_seam.returncode == 1 and "storage_sql must not include" in backend_below_seam.stdout, \
    backend_below_seam.stdout
backends_apart = run({"storage/postgres/src/p.cpp": '#include "palp/storage/sqlite/sqlite_database.hpp"\n'})
assert backends_apart.returncode == 1 and "storage_pg must not include" in backends_apart.stdout, \
    backends_apart.stdout
error_everywhere = run({"mapping/scan/session/src/s.cpp": '#include "palp/storage/storage_error.hpp"\n',
                        "storage/sqlite/src/e.cpp": '#include "palp/storage/storage_error.hpp"\n'})
assert error_everywhere.returncode == 0, error_everywhere.stdout
print("test_check_layers: 26 passed, 0 failed")

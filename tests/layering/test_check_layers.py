#!/usr/bin/env python3
"""The layering check must be able to fail: a core file that includes a device header, a
driver that includes toml++, and the config reader or a driver reaching past their rooms are
all reported; a clean tree passes."""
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
             "mapping/scan/src/s.cpp": '#include "palp/devices/sim/simulator.hpp"\n',
             "devices/sim/src/w.cpp": '#include "palp/config/strict_table.hpp"\n',
             "devices/config/src/c.cpp": '#include "palp/core/config_error.hpp"\n#include <toml++/toml.h>\n',
             "devices/config/reader/palp/config/strict_table.hpp": '#include <toml++/toml.h>\n',
             "mapping/rig/src/r.cpp": '#include "palp/config/strict_table.hpp"\n#include "palp/devices/sim/simulator.hpp"\n',
             "mapping/scan/src/t.cpp": '#include "palp/mapping/rig/rig_config.hpp"\n'})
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
grbl_in_scan = run({"mapping/scan/src/s.cpp": '#include "palp/devices/grbl_stage.hpp"\n'})
assert grbl_in_scan.returncode == 1 and "scan must not use palp/devices/grbl_stage.hpp" in grbl_in_scan.stdout, \
    grbl_in_scan.stdout
toml_in_scan = run({"mapping/scan/src/s.cpp": "#include <toml++/toml.h>\n"})
assert toml_in_scan.returncode == 1 and "scan must not use toml++/toml.h" in toml_in_scan.stdout, toml_in_scan.stdout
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
print("test_check_layers: 12 passed, 0 failed")

"""The scenario's bounds in Python (codegen/scenario.py) and in C (runtime_c/params.c,
ctl_params.c): one table of cases, each fed to the Python validator and to the C parser through
``fbm_sil --check``; both must accept or refuse it, as the bounds of runtime_c/params.h say."""

from __future__ import annotations

import copy
import subprocess
import tomllib

import pytest

from codegen.errors import ModelError
from codegen.scenario import load_scenario, render_params, scenario_path, validate_scenario
from codegen.sim.simulate import sil_executable

from helpers import require_built

BASE = "planar3/slow_vs"  # duration 9 s, rest 1 s, dt 1 ms, t_in 0, t_out 10 s; guards 0.1 m and
# 100 m/s, the plant's bounds 0.05 m and 50 m/s

#: (changes to the base scenario, by parameter key; accepted?). The expectations follow from
#: the bounds as documented, not from a run of either validator.
CASES = [
    ({}, True),
    ({"dt": 1e-6}, True),
    ({"dt": 9.99e-7}, False),
    ({"dt": 1e-19}, False),
    ({"dt": 0.0}, False),
    ({"dt": -1e-3}, False),
    ({"dt": 0.1}, True),
    ({"dt": 0.1000001}, False),
    # dt at most the motion (t_in, t_out moved inside the shorter run)
    ({"duration": 0.05, "dt": 0.05, "t_out": 0.5}, True),
    ({"duration": 0.05, "dt": 0.06, "t_out": 0.5}, False),
    # at most 1e8 steps over duration + rest
    ({"duration": 1e4, "rest": 1e4, "dt": 2.5e-4}, True),
    ({"duration": 1e4, "rest": 1e4, "dt": 1.5e-4}, False),
    ({"duration": 1e4}, True),
    ({"duration": 10000.001}, False),
    ({"duration": 0.0}, False),
    ({"rest": 1e4}, True),
    ({"rest": 1e5}, False),
    ({"rest": -1.0}, False),
    # t_in before the end of the run (duration + rest = 10 s); t_out may be after it
    ({"t_in": 9.99, "t_out": 20.0}, True),
    ({"t_in": 10.0, "t_out": 20.0}, False),
    ({"t_in": 11.0, "t_out": 20.0}, False),
    ({"t_in": -0.1}, False),
    ({"t_out": 0.0}, False),
    # the initial deflection inside the plant's bound and the controller's guard
    ({"initial_deflection": [0.049]}, True),
    ({"initial_deflection": [-0.049]}, True),
    ({"initial_deflection": [0.05]}, False),
    ({"initial_deflection": [0.5]}, False),
    ({"initial_deflection": [0.045], "max_deflection": 0.04}, False),
    # the controller's guard not below the plant's breakdown bound
    ({"max_deflection": 0.05}, True),
    ({"max_deflection": 0.049}, False),
    ({"max_rate": 50.0}, True),
    ({"max_rate": 49.0}, False),
    ({"plant_max_deflection": 0.1}, True),
    ({"plant_max_deflection": 0.11}, False),
    # the other ranges
    ({"a_max": 0.0}, False),
    ({"d_max": -1.0}, False),
    ({"kl": -1.0}, False),
    ({"margin_in": 0.0}, False),
    ({"margin_in": 0.6}, False),  # above margin_out = 0.5
    ({"margin_in": 0.4}, True),
    ({"max_hold_steps": 1000000}, True),
    ({"max_hold_steps": 1000001}, False),
    ({"max_entries": 0}, False),
]

#: Parameter keys whose TOML entry has another section or name.
_TOML = {"inside_mode": ("neighbourhood", "inside"), "initial_deflection": ("initial", "deflection")}


def _toml_place(doc, key):
    if key in _TOML:
        return _TOML[key]
    return next((section, key) for section, table in doc.items() if isinstance(table, dict) and key in table)


def _with(scenario, changes):
    """The scenario's TOML document with ``changes`` (by parameter key)."""
    doc = copy.deepcopy(tomllib.loads(scenario.path.read_text()))
    for key, value in changes.items():
        section, name = _toml_place(doc, key)
        doc[section][name] = value
    return doc


def _python_accepts(scenario, changes):
    try:
        validate_scenario(scenario.model, scenario.path, _with(scenario, changes))
    except ModelError:
        return False
    return True


def _c_accepts(sil, scenario, changes, path):
    lines = []
    for line in render_params(scenario).splitlines():
        key = line.partition("=")[0].strip()
        if key in changes:
            value = changes[key]
            line = f"{key} = " + (" ".join(repr(float(x)) for x in value) if isinstance(value, list)
                                  else repr(float(value)) if isinstance(value, float) else str(value))
        lines.append(line)
    path.write_text("\n".join(lines) + "\n")
    result = subprocess.run([str(sil), "--check", str(path)], capture_output=True, text=True, timeout=60)
    assert result.returncode in (0, 2), result.stderr
    assert (result.returncode == 0) == result.stdout.startswith("ok: ")
    return result.returncode == 0


@pytest.mark.parametrize("changes,accepted", CASES, ids=[repr(c) for c, _ in CASES])
def test_python_and_c_agree_on_the_bounds(changes, accepted, tmp_path):
    sil = require_built(sil_executable("planar3"), "make runtime")
    scenario = load_scenario(BASE)
    assert scenario_path(BASE) == scenario.path
    assert _python_accepts(scenario, changes) == accepted, "Python"
    assert _c_accepts(sil, scenario, changes, tmp_path / "case.params") == accepted, "C"


_CHECK_DT = r"""
#include <stdio.h>
#include <stdlib.h>
#include "ctl.h"
int main(int argc, char **argv)
{
    ctl_params_t p;
    const char *what = NULL;
    int status;
    ctl_params_default(&p);
    p.duration = 1.0;
    p.dt = argc > 1 ? strtod(argv[1], NULL) : 1e-3;
    status = (int)ctl_params_check(&p, &what);
    printf("%d %s\n", status, what ? what : "");
    return 0;
}
"""


def _c_check_dt(tmp_path, header_dir, dt):
    """``ctl_params_check`` of the default table with ``dt``, compiled against ``header_dir``'s
    planar3_model.h: (status, message)."""
    from codegen.paths import REPO_ROOT

    main, exe = tmp_path / "check_dt.c", tmp_path / f"check_dt_{header_dir.parent.name}"
    main.write_text(_CHECK_DT)
    subprocess.run(["cc", "-std=c99", "-DFBM_MODEL_HEADER=\"planar3_model.h\"", f"-I{header_dir}",
                    f"-I{REPO_ROOT / 'runtime_c'}", str(main), str(REPO_ROOT / "runtime_c" / "ctl_params.c"),
                    "-o", str(exe), "-lm"], check=True, capture_output=True)
    status, _, message = subprocess.run([str(exe), repr(dt)], capture_output=True, text=True,
                                        check=True).stdout.strip().partition(" ")
    return int(status), message


def test_a_range_is_one_edit_in_python_plus_regeneration(tmp_path, monkeypatch):
    # The top of dt's range lowered to 0.05 s in codegen/contract.py alone: the Python validator
    # and the C compiled against the regenerated header both refuse dt = 0.07 s with the same
    # words, and both still take 0.04 s; the shipped header, the control, still takes 0.07 s.
    from codegen import contract
    from codegen.contract import STATUSES, Range
    from codegen.emit.generate import generate
    from codegen.paths import generated_dir

    status = {name: value for name, value, _ in STATUSES}
    scenario = load_scenario(BASE)
    assert _c_check_dt(tmp_path, generated_dir("planar3"), 0.07) == (status["OK"], "")
    monkeypatch.setitem(contract.PARAMETER_RANGES, "dt", Range(1e-6, 0.05, unit="s"))
    other = generate("planar3", destination=tmp_path / "other" / "planar3")
    assert _c_check_dt(tmp_path, other, 0.07) == (status["ERR_PARAMS"], "dt must be in [1e-6, 0.05] s")
    assert _c_check_dt(tmp_path, other, 0.04) == (status["OK"], "")
    assert not _python_accepts(scenario, {"dt": 0.07}) and _python_accepts(scenario, {"dt": 0.04})
    with pytest.raises(ModelError, match=r"\[motion\]\.dt must be in \[1e-6, 0\.05\] s"):
        validate_scenario(scenario.model, scenario.path, _with(scenario, {"dt": 0.07}))


def test_every_bounded_key_of_the_c_parser_takes_its_own_range_from_the_contract():
    # runtime_c/params.c names a range per key (REAL("dt", 1u, DT) reads FBM_RANGE_DT); a key
    # given another key's range, or a range in the contract that no key reads, is a copy gone stale.
    import re

    from codegen.contract import PARAMETER_RANGES
    from codegen.paths import REPO_ROOT

    source = (REPO_ROOT / "runtime_c" / "params.c").read_text()
    rows = re.findall(r'^\s*(?:REAL\("(\w+)", [^\n]*?, (\w+)\)|INT\("(\w+)", (\w+)\))', source, re.M)
    keys = {(real or integer): (r1 or r2) for real, r1, integer, r2 in rows}
    assert keys and all(rng == key.upper() for key, rng in keys.items()), keys
    assert set(keys) == set(PARAMETER_RANGES)

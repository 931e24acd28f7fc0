"""The Python module against the CLI: same numbers, right shapes and units, clear errors.

Run after `pip install .[test]` (or `maturin develop`): `pytest tests/python`. The CLI comparison
uses the Rust binary `target/release/bimix` (built by `cargo test --release` / `cargo build
--release`), or $BIMIX_BIN.
"""

import json
import math
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import bimix

ROOT = Path(__file__).resolve().parents[2]
# Timing and thread fields are the only ones allowed to differ between two runs of a case.
VOLATILE = {"wall_seconds", "particle_steps_per_second", "threads"}


def rust_binary():
    b = os.environ.get("BIMIX_BIN") or str(ROOT / "target" / "release" / "bimix")
    if not Path(b).exists():
        pytest.fail(
            f"the Rust binary {b} is missing: run `cargo build --release` first (or set BIMIX_BIN); "
            "the Python-vs-CLI comparison needs it"
        )
    return b


def small_2d(seed=3):
    return bimix.Scene(2, alpha=2.0, p=50, box_mm=24, seed=seed)


def test_prepare_from_python_equals_the_cli(tmp_path):
    cli_out = tmp_path / "cli"
    subprocess.run(
        [rust_binary(), "prepare", "--dim", "2", "--alpha", "2", "--p", "50", "--box-mm", "24", "--seed", "3",
         "--threads", "1", "--out", str(cli_out)],
        check=True, capture_output=True,
    )
    res = bimix.prepare(small_2d(), threads=2, out=tmp_path / "py")
    cli = json.loads((cli_out / "summary.json").read_text())
    py = res.summary
    assert set(py) == set(cli)
    for k in cli:
        if k not in VOLATILE:
            assert py[k] == cli[k], f"summary field {k}: Python {py[k]!r} vs CLI {cli[k]!r}"
    # 1 thread (CLI) and 2 threads (Python): bitwise the same particles.
    assert (tmp_path / "py" / "particles.csv").read_bytes() == (cli_out / "particles.csv").read_bytes()
    assert (tmp_path / "py" / "contacts.csv").read_bytes() == (cli_out / "contacts.csv").read_bytes()
    rows = np.genfromtxt(cli_out / "particles.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert np.array_equal(res.positions[:, 0], rows["x"])
    assert np.array_equal(res.positions[:, 1], rows["y"])
    assert np.array_equal(res.radii, rows["radius"])


def test_arrays_have_the_right_shapes_units_and_counts():
    res = bimix.prepare(small_2d(seed=4))
    m = res.summary
    n = m["n_small"] + m["n_large"]
    assert res.positions.shape == (n, 2) and res.positions.dtype == np.float64
    assert res.radii.shape == (n,)
    assert res.kinds.shape == (n,)
    assert int((res.kinds == 1).sum()) == m["n_large"]
    # Radii in metres: DS = 1 mm, DL = alpha DS, each +-12.5 %.
    assert res.scene.to_dict()["mixture"]["d_small"] == "1 mm"  # quantities keep their units, as in the TOML
    ds = 1e-3
    small, large = res.radii[res.kinds == 0], res.radii[res.kinds == 1]
    assert small.min() >= 0.5 * ds * 0.875 - 1e-15 and small.max() <= 0.5 * ds * 1.125 + 1e-15
    assert large.min() >= ds * 0.875 - 1e-15 and large.max() <= ds * 1.125 + 1e-15
    # Every centre inside the 12 mm box and below the top wall.
    assert res.positions[:, 0].min() > 0 and res.positions[:, 0].max() < 24e-3
    assert res.positions[:, 1].max() < m["sample_height_mm"] * 1e-3
    c = res.contacts
    mtot = len(c["i"])
    assert all(len(c[k]) == mtot for k in ("j", "type", "overlap", "normal_force", "shear_force"))
    assert mtot == m["c_ll"] + m["c_ls"] + m["c_ss"] + m["c_pw"]
    assert int((c["type"] == 2).sum()) == m["c_ll"] and int((c["type"] == 0).sum()) == m["c_ss"]
    # No tension, compressive overlaps, frictionless preparation: no shear force (to rounding).
    assert (c["normal_force"] > 0).all() and (c["overlap"] > 0).all()
    assert np.abs(c["shear_force"]).max() <= 1e-12 * c["normal_force"].max()
    # The top wall's contact forces carry the measured stress (2D disks: unit thickness).
    top = (c["type"] == 3) & (c["j"] == 1)
    assert math.isclose(c["normal_force"][top].sum() / 24e-3, m["stress_top_pa"], rel_tol=1e-9)
    # ZL = 2 C_LL / N_L, from the arrays themselves.
    assert math.isclose(m["zl"], 2 * m["c_ll"] / m["n_large"])


def test_3d_positions_have_three_columns():
    res = bimix.prepare(bimix.Scene(3, alpha=1.0, p=50, box_mm=6, seed=1))
    assert res.positions.shape == (len(res.radii), 3)
    assert 0.25 < res.summary["porosity"] < 0.5


def test_scene_round_trips_through_toml_and_keywords_override():
    s = small_2d()
    t = bimix.Scene(toml=s.to_toml())
    assert t.to_dict() == s.to_dict()
    u = t.replace(p=30, seed=9)
    assert (u.p, u.seed, u.alpha, u.box_mm) == (30, 9, 2.0, 24.0)


def with_field(toml, name, value):
    """The scene text with one field's value replaced (whatever the default is)."""
    out, n = re.subn(rf"(?m)^{name} = .*$", f"{name} = {value}", toml)
    assert n == 1, f"{name} not found once in the scene"
    return out


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: bimix.Scene(2, alpha=0.5, p=50), "alpha"),
        (lambda: bimix.Scene(4, alpha=2, p=50), "dim"),
        (lambda: bimix.Scene(2, alpha=2), "p"),
        (lambda: bimix.Scene(2, alpha=2, p=150), "p_percent"),
        (lambda: bimix.Scene(2, alpha=2, p=50, box_mm=-3), "box"),
        (lambda: bimix.Scene(2, alpha=2, p=50, box_mm=12), "measure.clearance_large_diameters"),
        (lambda: bimix.Scene(toml=with_field(small_2d().to_toml(), "dt_fraction", "5.0")),
         "integration.dt_fraction"),
        (lambda: bimix.Scene(toml="dim = 2\n[mixture]\nalpha = 'two'\n"), "mixture"),
    ],
)
def test_bad_input_raises_value_error_naming_the_field(make, field):
    with pytest.raises(ValueError) as e:
        make()
    assert field in str(e.value)


def test_sweep_returns_the_curve_and_resumes(tmp_path):
    s = bimix.Scene(2, alpha=2.0, p=0, box_mm=20, seed=1)
    a = bimix.sweep(s, [0, 100], out=tmp_path / "sw")
    assert [c["p_percent"] for c in a["curve"]] == [0, 100]
    assert a["curve"][0]["zl"] == 0.0 and a["curve"][1]["zl"] > 3.0  # no large disks / all large
    assert (tmp_path / "sw" / "curves.csv").exists()
    t0 = time.monotonic()
    b = bimix.sweep(s, [0, 100], out=tmp_path / "sw")  # finished cases are read back, not rerun
    assert time.monotonic() - t0 < 5
    assert b["cases"] == a["cases"]


def test_the_cli_entry_runs_in_process():
    assert bimix.cli(["scene", "--dim", "2", "--alpha", "2", "--p", "50"]) == 0
    assert bimix.cli(["scene", "--dim", "7", "--alpha", "2", "--p", "50"]) == 2


def test_ctrl_c_interrupts_a_long_run_with_keyboard_interrupt(tmp_path):
    # A 3D case that takes far longer than the test waits; SIGINT must end it promptly.
    code = textwrap.dedent(
        """
        import sys, bimix
        s = bimix.Scene(3, alpha=1.4, p=50, box_mm=20, seed=1)
        print("started", flush=True)
        try:
            bimix.prepare(s, out=sys.argv[1])
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(42)
        sys.exit(0)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", code, str(tmp_path / "never")], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.5)
    t0 = time.monotonic()
    p.send_signal(signal.SIGINT)
    rc = p.wait(timeout=30)
    assert rc == 42, "prepare should raise KeyboardInterrupt on Ctrl-C"
    assert time.monotonic() - t0 < 10
    assert not (tmp_path / "never").exists(), "an interrupted run must not leave an output folder"


def test_shear_from_python_equals_the_cli(tmp_path):
    res = bimix.prepare(small_2d(seed=5), out=tmp_path / "p")
    py = bimix.shear(tmp_path / "p", 4, displacement_mm=0.4, out=tmp_path / "py")
    subprocess.run(
        [rust_binary(), "shear", "--from", str(tmp_path / "p"), "--case", "4", "--displacement-mm", "0.4",
         "--threads", "1", "--out", str(tmp_path / "cli")],
        check=True, capture_output=True,
    )
    cli = json.loads((tmp_path / "cli" / "summary.json").read_text())
    for k in cli:
        if k not in VOLATILE:
            assert py["summary"][k] == cli[k], k
    assert (tmp_path / "py" / "shear.csv").read_bytes() == (tmp_path / "cli" / "shear.csv").read_bytes()
    s = py["series"]
    assert s["ratio"].shape == s["displacement_m"].shape and len(s["ratio"]) > 20
    assert np.allclose(np.tan(np.radians(s["phi_deg"])), s["ratio"])
    assert py["summary"]["f_ll"] == 0.5 and py["summary"]["case"] == 4
    with pytest.raises(ValueError, match="--case"):
        bimix.shear(tmp_path / "p", 7)

"""The stockline Python module against the CLI and against closed-form values."""
import math
import os
import subprocess

import numpy as np
import pytest

import stockline
from conftest import BINARY

GROWTH = "configs/growth/wu2024-scaled-furnace.toml"


def test_growth_from_file_matches_cli(source_dir, tmp_path):
    cfg = os.path.join(source_dir, GROWTH)
    g = stockline.run_growth(cfg, out=tmp_path / "py.h5")
    subprocess.run([BINARY, "growth", cfg, "-q", "--out", str(tmp_path / "cli.h5")], check=True)
    cli = stockline.read(tmp_path / "cli.h5")
    assert cli["kind"] == "growth"
    sa = g["models"]["self-adaption"]
    n = len(sa["phi_in_deg"])
    assert n == 15 and len(sa["stock_lines"]) == n
    # The same numbers as the CLI's file, bit for bit (same code, same inputs).
    np.testing.assert_array_equal(sa["phi_in_deg"], cli["data"]["models"]["self-adaption"]["phi_in"])
    np.testing.assert_array_equal(sa["packing_height_m"], cli["data"]["models"]["self-adaption"]["packing_height"])
    last = cli["data"]["models"]["self-adaption"]["circles"][f"{n:03d}"]
    np.testing.assert_array_equal(sa["stock_lines"][-1]["z_m"], last["stock_line_z"])
    assert cli["units"]["/models/self-adaption/phi_in"] == "deg"
    # The growth model places each circle's charged volume, to its solver's tolerance (the CLI prints the
    # largest |V - V_k| / V_k: 8.8e-4 for this config).
    np.testing.assert_allclose(sa["volume_m3"], sa["set_volume_m3"], rtol=2e-3)
    # The file written through out= holds the same result.
    py = stockline.read(tmp_path / "py.h5")
    np.testing.assert_array_equal(py["data"]["models"]["one-line"]["phi_out"], g["models"]["one-line"]["phi_out_deg"])


def test_growth_from_dict_with_overrides(source_dir):
    import tomllib

    with open(os.path.join(source_dir, GROWTH), "rb") as f:
        cfg = tomllib.load(f)
    # The dict form, relative paths resolved against base_dir; 4 circles instead of 15 through the dict.
    cfg["charging"]["rings"][0]["circles"] = 4
    g = stockline.run_growth(cfg, base_dir=os.path.join(source_dir, "configs/growth"))
    ref = stockline.run_growth(os.path.join(source_dir, GROWTH))
    sa, ra = g["models"]["self-adaption"], ref["models"]["self-adaption"]
    assert len(sa["phi_in_deg"]) == 4
    # Circle by circle the same growth: the first 4 circles of the 15-circle run, bit for bit.
    np.testing.assert_array_equal(sa["phi_in_deg"], ra["phi_in_deg"][:4])
    np.testing.assert_array_equal(sa["stock_lines"][3]["z_m"], ra["stock_lines"][3]["z_m"])
    # --set-style overrides work on files too.
    s = stockline.run_growth(os.path.join(source_dir, GROWTH), set=["stock_line.nodes=250"])
    assert len(s["initial"]["r_m"]) == 250


def test_bad_config_raises_the_cli_message(source_dir, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('kind = "growth"\n[furnace]\nthroat_radius_mm = -5\n')
    with pytest.raises(stockline.InputError) as e:
        stockline.run_growth(bad)
    cli = subprocess.run([BINARY, "growth", str(bad), "-q", "--out", str(tmp_path / "x.h5")], capture_output=True,
                         text=True)
    assert cli.returncode == 2
    assert str(e.value) in cli.stderr
    assert issubclass(stockline.InputError, ValueError)
    with pytest.raises(stockline.InputError, match="no such file"):
        stockline.read(tmp_path / "missing.h5")


def test_volume_error_closed_form():
    # Two flat lines 0.01 m apart over r in [0, 1] m: V_n = pi r^2 dz = 0.01 pi; Er = V_n / V.
    r = np.linspace(0.0, 1.0, 201)
    v = stockline.volume_error(r, np.full_like(r, 0.02), r, np.full_like(r, 0.03), charged_volume_m3=0.01 * math.pi)
    assert v["enclosed_volume_m3"] == pytest.approx(0.01 * math.pi, rel=1e-12)
    assert v["er"] == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(stockline.InputError, match="charged_volume_m3"):
        stockline.volume_error(r, r, r, r, 0.0)


def test_validate_matches_cli(source_dir, golden_dem, tmp_path):
    model = tmp_path / "model.h5"
    stockline.run_growth(os.path.join(source_dir, GROWTH), out=model)
    v = stockline.validate(model, golden_dem)
    subprocess.run([BINARY, "validate", str(model), golden_dem, "-q", "--out", str(tmp_path / "v.h5")], check=True)
    cli = stockline.read(tmp_path / "v.h5")
    er = v["models"]["self-adaption"]["er"]
    assert len(er) == v["circles"] == 2
    # The CLI's validation file: /er/<model>, one value per circle; the same numbers bit for bit.
    np.testing.assert_array_equal(cli["data"]["er"]["self-adaption"], er)
    np.testing.assert_array_equal(cli["data"]["charged_volume"], v["charged_volume_m3"])
    assert np.all(np.isfinite(er)) and np.all(er > 0)


def test_fit_flank_recovers_a_law_and_its_errors():
    rng = np.random.default_rng(1)
    h = np.linspace(0.05, 0.6, 40)
    phi = -40.0 * h * h + 60.0 * h + rng.normal(0.0, 0.3, h.size)
    f = stockline.fit_flank(h, phi)
    # Least squares without intercept: se from the residual variance; the truth within 4 se.
    assert abs(f["a"] + 40.0) < 4 * f["se_a"] and abs(f["b"] - 60.0) < 4 * f["se_b"]
    assert 0 < f["se_a"] < 5 and 0 < f["se_b"] < 5
    assert f["n"] == 40 and f["r2"] > 0.99
    X = np.column_stack([h * h, h])
    coef, *_ = np.linalg.lstsq(X, phi, rcond=None)
    assert f["a"] == pytest.approx(coef[0], rel=1e-9) and f["b"] == pytest.approx(coef[1], rel=1e-9)
    with pytest.raises(stockline.InputError):
        stockline.fit_flank([0.1], [5.0])


def test_refit_on_arrays_and_files(golden_dem, source_dir):
    h = np.linspace(0.05, 0.5, 12)
    case = dict(name="synthetic", phi0_deg=34.5, theta_ch_deg=35.0, stock_line_depth_m=1.8, h_in_m=h,
                phi_in_deg=-50 * h * h + 70 * h, h_out_m=h, phi_out_deg=-10 * h * h + 30 * h)
    r = stockline.refit([case])
    c = r["cases"][0]
    assert c["name"] == "synthetic"
    assert c["inner"]["a"] == pytest.approx(-50, abs=1e-6) and c["outer"]["b"] == pytest.approx(30, abs=1e-6)
    assert "surfaces" not in r and r["surfaces_note"]  # one case: no surfaces, and it says why
    # The 16 published cases as refit input files: per-case fits and the surfaces, as the CLI's report.
    rf = stockline.refit(files=[os.path.join(source_dir, "tests/fit/data/wu2024_16cases.csv")])
    rep = stockline.read(os.path.join(source_dir, "tests/golden/data/refit.h5"))
    assert len(rf["cases"]) == 16
    np.testing.assert_allclose(rf["surfaces"]["a_in"]["coefficients"],
                               rep["data"]["surfaces"]["a_in"]["coefficients"], rtol=1e-12)
    np.testing.assert_allclose(rf["surfaces"]["b_out"]["stderr"], rep["data"]["surfaces"]["b_out"]["stderr"],
                               rtol=1e-12)
    assert rf["cases"][0]["inner"]["se_a"] == pytest.approx(float(rep["data"]["cases"]["001"]["inner"]["se_a"]),
                                                            rel=1e-12)
    # A DEM result with too few circles: the CLI's message as an InputError.
    with pytest.raises(stockline.InputError, match="at least 3 points are needed"):
        stockline.refit(files=[golden_dem], skip_nonfinite=True)


def test_read_charging_result(golden_dem):
    d = stockline.read(golden_dem)
    assert d["kind"] == "charging"
    assert d["attrs"]["seed"] == 3
    c1 = d["data"]["circles"]["001"]
    assert c1["stock_line_r"].shape == c1["stock_line_z"].shape
    assert d["units"]["/circles/001/phi_in"] == "deg"
    assert d["units"]["/circles/001/stock_line_z"] == "m"
    assert float(c1["mass_charged"]) > 0


def test_read_snapshot_and_refit_report(source_dir):
    s = stockline.read(os.path.join(source_dir, "tests/golden/data/charging-periodic_particles_001.h5"))
    assert s["kind"] == "snapshot"
    pos = s["data"]["position"]
    assert pos.ndim == 2 and pos.shape[1] == 3 and pos.shape[0] == s["data"]["id"].shape[0]
    assert s["units"]["/position"] == "m" and s["units"]["/speed"] == "m/s"
    np.testing.assert_allclose(s["data"]["speed"], np.linalg.norm(s["data"]["velocity"], axis=1), rtol=1e-14)
    assert set(np.unique(s["data"]["circle"])) == {1, 2}
    assert "config_text" in s["attrs"] and s["attrs"]["seed"] == 3
    r = stockline.read(os.path.join(source_dir, "tests/golden/data/refit.h5"))
    assert r["kind"] == "refit" and r["data"]["case_params"].shape == (16, 3)
    assert isinstance(r["data"]["case_names"][0], str)

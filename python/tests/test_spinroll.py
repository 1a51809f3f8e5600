"""The Python package against the command line: the same numbers from the same log, the
step-by-step estimator against the batch, errors as exceptions with file and line.

Run by ctest (test `python`), which sets PYTHONPATH to build/python and SPINROLL_BINARY,
SPINROLL_SOURCE_DIR; by hand:
    PYTHONPATH=build/python SPINROLL_BINARY=build/spinroll python3 -m pytest python/tests
"""

import json
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

import spinroll

SOURCE = pathlib.Path(os.environ.get("SPINROLL_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("SPINROLL_BINARY", str(SOURCE / "build" / "spinroll"))
PAPER = SOURCE / "scenarios" / "paper-fig3-magnetometer.toml"
OPTICAL = SOURCE / "scenarios" / "paper-fig4-optical.toml"


def cli(*args, check=True):
    r = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError("spinroll %s: exit %d\n%s" % (" ".join(map(str, args)), r.returncode, r.stderr))
    return r


def read_csv(path):
    """A CSV file with a header as a dict of float arrays (empty cells NaN)."""
    lines = [l for l in pathlib.Path(path).read_text().splitlines() if l and not l.startswith("#")]
    names = lines[0].split(",")
    health = {"ok": 0.0, "coasting": 1.0, "inconsistent": 2.0, "lost": 3.0}
    rows = [[health[c] if c in health else float(c) if c else np.nan for c in l.split(",")]
            for l in lines[1:]]
    data = np.array(rows, dtype=float).reshape(len(rows), len(names))
    return {n: data[:, i] for i, n in enumerate(names)}


def wrapped_difference(a, b):
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    """The paper's magnetometer log and the command line's estimate of it."""
    d = tmp_path_factory.mktemp("paper")
    log, est = d / "log.csv", d / "est.csv"
    cli("simulate", PAPER, "-o", log)
    cli("estimate", log, "-o", est)
    return log, est


@pytest.fixture(scope="module")
def optical(tmp_path_factory):
    d = tmp_path_factory.mktemp("optical")
    log, est = d / "log.csv", d / "est.csv"
    cli("simulate", OPTICAL, "-o", log)
    cli("estimate", log, "-o", est)
    return log, est


def assert_rounded(py, ref, decimals, name):
    """`ref` is `py` written with `decimals` decimals: within half the last decimal (and
    the double's own rounding of the written number)."""
    err = np.abs(py - ref) - (0.5 * 10.0 ** -decimals + 4e-16 * np.abs(ref))
    assert err.max() <= 0.0, "%s: %g beyond its rounding" % (name, err.max())


def assert_same_estimate(py, ref, roll_tol=1e-9):
    assert len(py["t"]) == len(ref["t"]) > 1000
    np.testing.assert_array_equal(py["t"], ref["t"])
    assert wrapped_difference(py["roll"], ref["roll"]).max() < roll_tol
    assert np.abs(py["roll_unwrapped"] - ref["roll_unwrapped"]).max() < roll_tol
    # The file's decimals: 6 for the rate, 9 for bias and scale factor, 12 for the sigmas.
    for k, decimals in (("roll", 9), ("rate", 6), ("gyro_bias", 9), ("gyro_scale_error", 9), ("roll_sigma", 12),
                        ("gyro_bias_sigma", 12), ("gyro_scale_error_sigma", 12)):
        if k == "roll":
            assert_rounded(py[k], py[k] - np.angle(np.exp(1j * (py[k] - ref[k]))), decimals, k)
        else:
            assert_rounded(py[k], ref[k], decimals, k)
    np.testing.assert_array_equal(py["sources"], ref["sources"])


@pytest.mark.parametrize("fixture", ["paper", "optical"])
def test_estimate_of_a_path_equals_the_command_line(fixture, request):
    log, est = request.getfixturevalue(fixture)
    assert_same_estimate(spinroll.estimate(log), read_csv(est))


def test_estimate_of_columns_equals_the_command_line(paper):
    log, est = paper
    columns = spinroll.read_log(log)
    assert set(columns) == {"t", "gyro_x", "mag_y", "mag_z", "roll_true", "rate_true", "gyro_bias_true",
                            "gyro_scale_error_true"}
    assert_same_estimate(spinroll.estimate(columns), read_csv(est))


def test_estimate_with_a_configuration_dict_equals_the_command_line(paper, tmp_path):
    log, _ = paper
    toml = tmp_path / "c.toml"
    toml.write_text("[gyro]\nnoise_sigma_rad_s = 0.05\n[gate]\nsigma = 4.0\n")
    est = tmp_path / "est.csv"
    cli("estimate", log, "-o", est, "--config", toml, "--diagnostics")
    py = spinroll.estimate(log, {"gyro": {"noise_sigma_rad_s": 0.05}, "gate": {"sigma": 4.0}}, diagnostics=True)
    ref = read_csv(est)
    assert_same_estimate(py, ref)
    for k in ("mag_innovation", "optical_innovation"):
        np.testing.assert_array_equal(np.isnan(py[k]), np.isnan(ref[k]))
        ok = ~np.isnan(ref[k])
        assert np.abs(py[k][ok] - ref[k][ok]).max(initial=0.0) <= 5e-10


def test_baselines_equal_the_command_line(paper, tmp_path):
    log, _ = paper
    for baseline in ("gyro", "magnetometer"):
        est = tmp_path / (baseline + ".csv")
        cli("estimate", log, "-o", est, "--baseline", baseline)
        assert_same_estimate(spinroll.estimate(log, baseline=baseline), read_csv(est))


def test_simulate_equals_the_command_line(paper):
    log, _ = paper
    py = spinroll.simulate(PAPER)
    ref = read_csv(log)
    assert list(py) == list(ref)
    np.testing.assert_array_equal(py["t"], ref["t"])
    for k in ref:
        if k == "t":
            continue
        # The log file rounds to 9 decimals (12 for roll_true).
        assert np.abs(py[k] - ref[k]).max() <= 5e-10, k
    other = spinroll.simulate(PAPER, seed=2)
    assert np.abs(other["gyro_x"] - py["gyro_x"]).max() > 0.01


def test_evaluate_gives_the_json_keys_of_the_command_line(paper):
    log, est = paper
    ref = json.loads(cli("evaluate", est, "--truth", log, "--json").stdout)
    for estimate in (est, spinroll.estimate(log)):
        py = spinroll.evaluate(estimate, log)
        assert set(py) == set(ref)
        for k, v in ref.items():
            if isinstance(v, str):
                assert py[k] == v
            else:
                # An estimate in memory is written with the file's decimals: the same numbers.
                assert py[k] == pytest.approx(v, rel=1e-6, abs=1e-9), k
    assert ref["rms_deg"] < 0.1  # the paper's result (README: 0.036 deg)
    short = spinroll.evaluate(est, log, settle_s=30.0)
    assert short["samples"] < ref["samples"]


def test_calibrate_equals_the_command_line(paper, tmp_path):
    log, _ = paper
    cal = tmp_path / "cal.toml"
    text = cli("calibrate", log, "-o", cal).stdout
    py = spinroll.calibrate(log)
    assert py["verdict"] in text
    offset = [float(x) for x in cal.read_text().split("offset = [")[1].split("]")[0].split(",")]
    assert py["offset"] == pytest.approx(offset, rel=1e-9, abs=1e-12)
    assert py["axis_ratio"] == pytest.approx(1.0, abs=0.01)  # a calibrated magnetometer
    in_memory = spinroll.calibrate(spinroll.read_log(log))
    assert in_memory["offset"] == pytest.approx(py["offset"], abs=1e-9)


def feed(estimator, log):
    """Feeds a log's rows sample by sample; the estimates of its gyro rows, as columns."""
    names = [k for k in ("gyro_x", "mag_y", "mag_z", "light_1", "light_2", "acc_y", "acc_z") if k in log]
    v = {k: log[k] for k in names}
    out = []
    for i, t in enumerate(log["t"]):
        has = lambda k: k in v and not np.isnan(v[k][i])
        if has("gyro_x"):
            estimator.gyro(t, v["gyro_x"][i])
        if has("mag_y") and has("mag_z"):
            estimator.magnetometer(t, v["mag_y"][i], v["mag_z"][i])
        if has("light_1") or has("light_2"):
            estimator.light(t, v["light_1"][i] if has("light_1") else None,
                            v["light_2"][i] if has("light_2") else None)
        if has("acc_y") and has("acc_z"):
            estimator.accelerometer(t, v["acc_y"][i], v["acc_z"][i])
        e = estimator.flush()
        if e is not None:
            out.append(e)
    return {k: np.array([e[k] for e in out]) for k in out[0]}


@pytest.mark.parametrize("fixture", ["paper", "optical"])
def test_step_by_step_equals_the_batch_stream(fixture, request):
    log, _ = request.getfixturevalue(fixture)
    columns = spinroll.read_log(log)
    n = 20000  # 20 s: enough for every source to act, quick in Python
    part = {k: v[:n] for k, v in columns.items()}
    steps = feed(spinroll.Estimator(), part)
    batch = spinroll.estimate(part, stream=True)
    for k in spinroll.ESTIMATE_COLUMNS:
        np.testing.assert_array_equal(steps[k], batch[k], err_msg=k)


def test_step_by_step_agrees_with_the_batch_when_the_noise_is_configured(paper):
    """Told the noise levels, the calibration and the delay, the batch still measures the
    field strength (the magnetometer's initial running value; the stream takes its first
    sample's) and the gyro interval: the two filters start a hair apart and converge. After
    2 s they differ by under 1 % of the filter's own 1-sigma in roll, bias and scale."""
    log, _ = paper
    columns = {k: v[:10000] for k, v in spinroll.read_log(log).items()}
    config = {"gyro": {"noise_sigma_rad_s": 0.0316}, "magnetometer": {"noise_sigma": 0.01, "calibration": "none",
                                                                      "delay_s": 0.0}}
    steps = feed(spinroll.Estimator(config), columns)
    batch = spinroll.estimate(columns, config)
    later = steps["t"] > 2.0
    assert (wrapped_difference(steps["roll"], batch["roll"]) / batch["roll_sigma"])[later].max() < 0.01
    assert (np.abs(steps["gyro_bias"] - batch["gyro_bias"]) / batch["gyro_bias_sigma"])[later].max() < 0.01
    assert (np.abs(steps["gyro_scale_error"] - batch["gyro_scale_error"]) /
            batch["gyro_scale_error_sigma"])[later].max() < 0.01
    # Without the noise configured, the stream's defaults make a different filter: the
    # comparison above is not empty.
    default = feed(spinroll.Estimator(), columns)
    assert (np.abs(default["gyro_bias"] - batch["gyro_bias"]) / batch["gyro_bias_sigma"])[later].max() > 0.01


def test_a_float_estimator_follows_the_double_one(paper):
    """estimator.scalar = "float": the filter in single precision, step by step and in a
    batch, within a small fraction of the filter's own error of the double run."""
    log, _ = paper
    columns = {k: v[:10000] for k, v in spinroll.read_log(log).items()}
    single = {"estimator": {"scalar": "float"}}
    batch_d = spinroll.estimate(columns)
    batch_f = spinroll.estimate(columns, single)
    assert not np.array_equal(batch_f["roll"], batch_d["roll"])
    later = batch_d["t"] > 2.0
    assert wrapped_difference(batch_f["roll"], batch_d["roll"])[later].max() < 0.05 * batch_d["roll_sigma"][later].min()
    steps_d = feed(spinroll.Estimator(), columns)
    steps_f = feed(spinroll.Estimator(single), columns)
    assert wrapped_difference(steps_f["roll"], steps_d["roll"])[later].max() < 0.05 * steps_d["roll_sigma"][later].min()
    e = spinroll.Estimator(single)
    e.gyro(0.0, 150.0)
    e.flush()
    assert e.covariance.shape == (3, 3)


def test_estimator_rows_and_state():
    e = spinroll.Estimator()
    assert e.estimate is None and e.covariance is None
    e.magnetometer(0.0, 1.0, 0.0)  # before the first gyro row: an absolute start
    assert e.flush() is None
    e.gyro(0.001, 150.0)
    e.magnetometer(0.001, 1.0, 0.0)  # the same time stamp: the same row
    row = e.flush()
    assert row["t"] == 0.001 and row["rate"] == pytest.approx(150.0)
    assert e.estimate["t"] == 0.001
    assert e.covariance.shape == (3, 3)
    with pytest.raises(ValueError, match="increase"):
        e.gyro(0.001, 150.0)
    with pytest.raises(ValueError, match="finite"):
        e.gyro(float("nan"), 150.0)
    assert e.summary()["counts"]["gyro_rows"] == 1


def test_errors_carry_file_and_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,gyro_x\n0.0,1.0\n0.001,abc\n")
    for call in (spinroll.read_log, spinroll.estimate):
        with pytest.raises(spinroll.InvalidDataError) as info:
            call(bad)
        assert info.value.file == str(bad)
        assert info.value.line == 3
        assert info.value.column == 2 and info.value.column_name == "gyro_x"
        assert str(bad) + ":3:2" in str(info.value)
    with pytest.raises(spinroll.FileError) as info:
        spinroll.estimate(tmp_path / "missing.csv")
    assert isinstance(info.value, OSError) and "missing.csv" in str(info.value)
    config = tmp_path / "c.toml"
    config.write_text("[gyro]\nnoise_sigma_rad_s = 0.1\nno_such_key = 1\n")
    with pytest.raises(spinroll.InvalidDataError) as info:
        spinroll.estimate(bad, config)
    assert info.value.line == 3 and "no_such_key" in str(info.value)


def test_errors_in_columns_name_the_row():
    log = {"t": np.array([0.0, 0.001, 0.001]), "gyro_x": np.array([1.0, 1.0, 1.0])}
    with pytest.raises(spinroll.InvalidDataError) as info:
        spinroll.estimate(log)
    assert info.value.file == "<columns>" and info.value.line == 3 and info.value.column_name == "t"
    with pytest.raises(spinroll.InvalidDataError, match="infinite"):
        spinroll.estimate({"t": np.array([0.0, 1.0]), "gyro_x": np.array([1.0, np.inf])})
    with pytest.raises(ValueError, match="values"):
        spinroll.estimate({"t": np.array([0.0, 1.0]), "gyro_x": np.array([1.0])})
    with pytest.warns(UserWarning, match="unknown column: speed"):
        est = spinroll.estimate({"t": np.array([0.0, 0.001]), "gyro_x": np.array([1.0, 1.0]),
                                 "speed": np.array([0.0, 0.0])})
    assert len(est["t"]) == 2


def test_estimate_releases_the_gil(paper, tmp_path):
    """An estimate reading a FIFO in a thread while the main thread writes the log into it:
    with the GIL held through the read, the writer could never run (a deadlock, caught by
    the time-out of the child process the test runs in)."""
    log, est = paper
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    script = """
import sys, threading, numpy as np, spinroll
result = {}
reader = threading.Thread(target=lambda: result.update(est=spinroll.estimate(sys.argv[1])))
reader.start()
with open(sys.argv[1], "w") as f:
    f.write(open(sys.argv[2]).read())
reader.join()
np.save(sys.argv[3], result["est"]["roll"])
"""
    out = tmp_path / "roll.npy"
    r = subprocess.run([sys.executable, "-c", script, str(fifo), str(log), str(out)], capture_output=True,
                       text=True, timeout=120, env=os.environ)
    assert r.returncode == 0, r.stderr
    assert wrapped_difference(np.load(out), read_csv(est)["roll"]).max() < 1e-9


def test_dataframes_when_pandas_is_there(paper):
    pd = pytest.importorskip("pandas")
    log, est = paper
    df = spinroll.read_log(log, as_dataframe=True)
    out = spinroll.estimate(df)
    assert isinstance(out, pd.DataFrame)
    assert_same_estimate({k: out[k].to_numpy() for k in out.columns}, read_csv(est))


def test_smoothed_estimate_equals_the_cli(paper, tmp_path):
    log, _ = paper
    est = tmp_path / "smooth.csv"
    cli("estimate", log, "-o", est, "--smooth")
    ref = read_csv(est)
    assert_same_estimate(spinroll.estimate(str(log), smooth=True), ref)
    assert_same_estimate(spinroll.estimate(spinroll.read_log(str(log)), smooth=True), ref)
    with pytest.raises(ValueError):
        spinroll.estimate(str(log), smooth=True, stream=True)


def test_read_estimate_reads_csv_and_binary_alike(paper, tmp_path):
    log, est = paper
    binary = tmp_path / "est.bin"
    cli("estimate", log, "-o", binary, "--format", "binary")
    a, b = spinroll.read_estimate(est), spinroll.read_estimate(binary)
    assert list(a) == list(b) == list(spinroll.ESTIMATE_COLUMNS)
    ref = read_csv(est)
    for name in a:
        assert len(a[name]) == len(b[name]) == len(ref[name])
        if name == "health":  # words, in the CSV and from the binary's codes alike
            np.testing.assert_array_equal(a[name], b[name])
            np.testing.assert_array_equal(a[name], np.array(spinroll.HEALTH_STATES)[ref[name].astype(int)])
            continue
        np.testing.assert_array_equal(a[name], ref[name].astype(a[name].dtype))
        # The CSV's rounding (at most 6 decimals, in `rate`) is all that differs.
        np.testing.assert_allclose(b[name], a[name], rtol=0, atol=5.1e-7, err_msg=name)
    assert b["sources"].dtype == np.uint8
    np.testing.assert_array_equal(b["t"], a["t"])


def test_read_estimate_of_a_cut_binary_file_raises(paper, tmp_path):
    log, _ = paper
    binary = tmp_path / "est.bin"
    cli("estimate", log, "-o", binary, "--format", "binary")
    data = binary.read_bytes()
    binary.write_bytes(data[:-3])
    with pytest.raises(spinroll.InvalidDataError, match="ends within record"):
        spinroll.read_estimate(binary)


def test_an_estimator_made_without_init_raises_instead_of_crashing():
    # The private class's __new__ alone leaves no C++ estimator behind the instance: every
    # method raises TypeError (the interpreter must survive whatever it is called with).
    from spinroll import _spinroll

    e = _spinroll.Estimator.__new__(_spinroll.Estimator)
    calls = [e.flush, e.summary, e.covariance, e.current,
             lambda: e.gyro(0.0, 1.0), lambda: e.magnetometer(0.0, 1.0, 0.0),
             lambda: e.light(0.0, 1.0), lambda: e.accelerometer(0.0, 0.0, 9.8)]
    for call in calls:
        with pytest.raises(TypeError, match="not initialised"):
            call()


def test_the_summary_lists_the_segments_of_a_throw():
    # Rest and handling, a spin, a catch and handling (scenarios/segments/throw.toml): the
    # calibration is fitted on the spin, and the segments are the CLI's.
    log = spinroll.simulate(SOURCE / "scenarios" / "segments" / "throw.toml", seed=1)
    est, summary = spinroll.estimate_summary(log)
    kinds = [s["kind"] for s in summary["segments"]]
    assert kinds[0] != "spinning" and kinds[-1] != "spinning" and kinds.count("spinning") == 1
    spin = summary["segments"][kinds.index("spinning")]
    assert 5.0 < spin["start_t"] < 6.1 and 9.2 < spin["end_t"] < 9.8 and abs(spin["turns"]) > 20
    assert summary["mag_calibrated_on_spin"] is True
    during = (est["t"] > 6.5) & (est["t"] < 9.5)
    assert (est["health"][during] == "ok").all()


def test_columns_and_the_step_by_step_estimator_are_held_to_the_log_limits():
    # In memory as in a file: a gyro of 1e300 rad/s, a time of 1e300 s or a magnetometer of
    # 1e308 is refused with the row and the limit's key, never estimated into inf or NaN.
    t = np.arange(200) * 1e-3
    base = {"t": t, "gyro_x": np.full(200, 150.0), "mag_y": np.cos(150 * t), "mag_z": -np.sin(150 * t)}
    for name, value in [("gyro_x", 1e300), ("t", 1e300), ("mag_y", 1e308), ("gyro_x", 1e20)]:
        log = {k: v.copy() for k, v in base.items()}
        log[name][57] = value
        if name == "t":
            log["t"][58:] = 1e300 + np.arange(1, 143)  # still increasing
        for stream in (False, True):
            with pytest.raises(spinroll.InvalidDataError) as info:
                spinroll.estimate(log, stream=stream)
            assert info.value.line == 58 and "limits." in str(info.value), str(info.value)
    # [limits] from the configuration widens them.
    log = {k: v.copy() for k, v in base.items()}
    log["gyro_x"][57] = 2e5
    with pytest.raises(spinroll.InvalidDataError):
        spinroll.estimate(log)
    est = spinroll.estimate(log, {"limits": {"rate_rad_s": 1e6}})
    assert np.isfinite(est["roll_sigma"]).all()
    e = spinroll.Estimator()
    with pytest.raises(ValueError, match="limits.rate_rad_s"):
        e.gyro(0.0, 1e300)
    with pytest.raises(ValueError, match="limits.time_s"):
        e.gyro(1e300, 1.0)


def test_evaluate_refuses_options_the_command_line_refuses(tmp_path):
    log = spinroll.simulate(SOURCE / "scenarios" / "paper-fig3-magnetometer.toml", seed=1)
    log = {k: v[:3000] for k, v in log.items()}
    est = spinroll.estimate(log)
    assert spinroll.evaluate(est, log, settle_s=1.0)["samples"] > 0
    for kwargs, what in [({"settle_s": float("nan")}, "settle_s"), ({"settle_s": float("inf")}, "settle_s"),
                         ({"settle_s": -5}, "settle_s"), ({"counts_per_rev": 0}, "counts_per_rev"),
                         ({"reference": "bogus"}, "reference")]:
        with pytest.raises(ValueError, match=what):
            spinroll.evaluate(est, log, **kwargs)


def test_a_path_with_a_nul_byte_is_refused_not_cut_short(tmp_path):
    # 'x.csv\0junk' would name x.csv to the operating system.
    log = spinroll.simulate(SOURCE / "scenarios" / "paper-fig3-magnetometer.toml", seed=1)
    log = {k: v[:500] for k, v in log.items()}
    path = tmp_path / "x.csv"
    spinroll.write_log(path, log)
    bad = str(path) + "\0junk"
    for call in (lambda: spinroll.read_log(bad), lambda: spinroll.write_log(bad, log),
                 lambda: spinroll.estimate(bad), lambda: spinroll.calibrate(bad),
                 lambda: spinroll.read_estimate(bad)):
        with pytest.raises(ValueError, match="null byte"):
            call()


def test_the_summary_names_a_gyro_written_in_degrees_per_second():
    log = spinroll.simulate(SOURCE / "scenarios" / "paper-fig3-magnetometer.toml", seed=1)
    log = {k: v[:20000] for k, v in log.items()}
    _, clean = spinroll.estimate_summary(log)
    assert [w["check"] for w in clean["warnings"]] == []
    log["gyro_x"] = np.degrees(log["gyro_x"])
    _, summary = spinroll.estimate_summary(log)
    checks = {w["check"]: w for w in summary["warnings"]}
    assert "gyro_unit" in checks and checks["gyro_unit"]["key"] == "gyro_x", summary["warnings"]


def test_a_config_dict_cannot_write_its_own_tables():
    # A key with a newline and a table header in it once changed the run (the magnetometer
    # switched off); a string value with one is escaped, so it stays one value.
    log = spinroll.simulate(SOURCE / "scenarios" / "paper-fig3-magnetometer.toml", seed=1)
    log = {k: v[:2000] for k, v in log.items()}
    for config in ({"gyro": {"scale_rw\n[magnetometer]\nenabled": False}},
                   {"gyro\n[magnetometer]": {"enabled": False}},
                   {"gyro": {"a]b": 1}}):
        with pytest.raises(ValueError, match="not a key spinroll has"):
            spinroll.estimate(log, config)
    with pytest.raises(spinroll.InvalidDataError):
        spinroll.estimate(log, {"magnetometer": {"calibration": 'fixed"\n[magnetometer]\nenabled = false\n#'}})


def test_the_package_says_its_version_as_the_command_line_does():
    binary = os.environ.get("SPINROLL_BINARY", str(SOURCE / "build" / "spinroll"))
    out = subprocess.run([binary, "--version"], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["spinroll", spinroll.__version__]
    assert re.fullmatch(r"\d+\.\d+\.\d+", spinroll.__version__)


def test_every_public_function_and_method_says_what_it_takes():
    # Docstrings exist, and the sample methods name their units.
    for name in spinroll.__all__:
        assert getattr(spinroll, name).__doc__, name
    for name in ("gyro", "magnetometer", "light", "accelerometer", "flush", "summary"):
        assert getattr(spinroll.Estimator, name).__doc__, name
    assert "rad/s" in spinroll.Estimator.gyro.__doc__
    assert "m/s^2" in spinroll.Estimator.accelerometer.__doc__
    assert spinroll.Estimator.roll.__doc__ and spinroll.Estimator.covariance.__doc__


def test_ctrl_c_stops_a_long_estimate_soon(tmp_path):
    """SIGINT half a second into a long smoothed estimate raised KeyboardInterrupt only when
    the run had ended: the run now stops at its next progress check (every 65,536 rows).
    Measured against the same run uninterrupted, in one child process."""
    script = """
import os, signal, sys, threading, time, spinroll
log = spinroll.simulate(sys.argv[1], seed=1)
t0 = time.monotonic()
spinroll.estimate(log, smooth=True)
full = time.monotonic() - t0
threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
t0 = time.monotonic()
try:
    spinroll.estimate(log, smooth=True)
    print("not interrupted", full)
except KeyboardInterrupt:
    print("interrupted", full, time.monotonic() - t0)
"""
    scenario = tmp_path / "long.toml"
    text = (SOURCE / "scenarios" / "paper-fig3-magnetometer.toml").read_text()
    scenario.write_text(text.replace("duration_s = 60.0", "duration_s = 2500.0"))
    assert "duration_s = 2500.0" in scenario.read_text()
    r = subprocess.run([sys.executable, "-c", script, str(scenario)], capture_output=True, text=True,
                       timeout=300, env=os.environ)
    assert r.returncode == 0, r.stderr
    words = r.stdout.split()
    assert words[0] == "interrupted", r.stdout
    full, stopped = float(words[1]), float(words[2])
    assert full > 1.5, "the run must be long enough to interrupt: %.2f s" % full
    assert stopped < 0.5 + 0.4 * full, "stopped after %.2f s of a %.2f s run" % (stopped, full)

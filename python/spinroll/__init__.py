"""spinroll: the roll angle of fast-rotating objects from a spin-axis gyro corrected by a
magnetometer, light sensors and accelerometers (an error-state Kalman filter).

The same C++ library as the ``spinroll`` command, with numpy arrays in and out:

    import spinroll
    log = spinroll.simulate("scenarios/paper-fig3-magnetometer.toml")  # dict of arrays
    est = spinroll.estimate(log)                # dict: t, roll, roll_unwrapped, rate, ...
    score = spinroll.evaluate(est, log)         # the keys of `spinroll evaluate --json`

A log is a dict of numpy arrays by column name (``t`` and any of the sensor log's
columns; NaN marks a row without a sample of that column), a pandas DataFrame with such
columns, or the path of a sensor log (CSV). Errors are raised as spinroll.InvalidDataError
(invalid input) or spinroll.FileError (a file that cannot be read or written), both with
``file``, ``line``, ``column`` and ``column_name``. Long calls release the GIL.
See docs/python.md.
"""

import os
import pathlib
import re
import tempfile
import warnings

import numpy as np

from . import _spinroll

__version__ = _spinroll.__version__  # the project's version, as `spinroll --version` says
from .errors import FileError, InvalidDataError, SpinrollError

__all__ = [
    "read_log", "write_log", "read_estimate", "estimate", "estimate_summary", "simulate", "calibrate",
    "evaluate", "Estimator", "SpinrollError", "InvalidDataError", "FileError",
    "LOG_COLUMNS", "ESTIMATE_COLUMNS", "HEALTH_STATES",
]

#: The sensor log's columns (besides ``t``), in the log format's order.
LOG_COLUMNS = (
    "gyro_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z", "light_1", "light_2", "encoder",
    "roll_true", "rate_true", "gyro_bias_true", "gyro_scale_error_true",
)
#: The estimate's columns, as the estimate file has them.
ESTIMATE_COLUMNS = (
    "t", "roll", "roll_unwrapped", "rate", "gyro_bias", "gyro_scale_error", "roll_sigma", "sources",
    "gyro_bias_sigma", "gyro_scale_error_sigma", "health",
)
_DIAGNOSTICS = ("mag_innovation", "mag_test_ratio", "optical_innovation", "optical_test_ratio")

try:  # pandas is optional: DataFrames are taken and given when it is there
    import pandas as _pd
except ImportError:  # pragma: no cover - depends on the machine
    _pd = None


def _is_path(x):
    return isinstance(x, (str, os.PathLike))


def _columns(log):
    """A log as a dict of float arrays (from a dict or a DataFrame); unknown columns warned."""
    if _pd is not None and isinstance(log, _pd.DataFrame):
        log = {str(c): log[c].to_numpy(dtype=float, na_value=np.nan) for c in log.columns}
    if not isinstance(log, dict):
        raise TypeError("a log is a dict of arrays, a pandas DataFrame or a path, not %s" % type(log).__name__)
    unknown = [k for k in log if k != "t" and k not in LOG_COLUMNS]
    if unknown:
        warnings.warn("ignoring unknown column%s: %s" % ("s" if len(unknown) > 1 else "", ", ".join(unknown)),
                      stacklevel=3)
    return {k: np.ascontiguousarray(v, dtype=float) for k, v in log.items() if k not in unknown}


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, str):
        # A TOML basic string: backslash, quote and every control character escaped.
        out = []
        for ch in v:
            if ch in '"\\':
                out.append("\\" + ch)
            elif ord(ch) < 0x20 or ord(ch) == 0x7F:
                out.append("\\u%04X" % ord(ch))
            else:
                out.append(ch)
        return '"' + "".join(out) + '"'
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError("cannot write %r in a configuration" % (v,))


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+\Z")


def _bare_key(name):
    """A table or key name as written: spinroll's names are TOML bare keys; anything else
    (a newline, a bracket, a quote) could change what the file says, so it is refused."""
    if not isinstance(name, str) or not _BARE_KEY.match(name):
        raise ValueError("configuration name %r is not a key spinroll has (letters, digits, _ and -)" % (name,))
    return name


def _toml_text(tables):
    """TOML text of {table: {key: value}} (one level of tables, as spinroll's files have)."""
    lines = []
    for name, keys in tables.items():
        if not isinstance(keys, dict):
            raise TypeError("configuration key '%s' must be a table (a dict of keys)" % name)
        lines.append("[%s]" % _bare_key(name))
        for k, v in keys.items():
            lines.append("%s = %s" % (_bare_key(k), _toml_value(v)))
    return "\n".join(lines) + "\n"


class _TomlFile:
    """A configuration given as a path (used as it is) or a dict (written to a temporary file)."""

    def __init__(self, config, what):
        self.config, self.what, self.tmp = config, what, None

    def __enter__(self):
        if self.config is None:
            return None
        if _is_path(self.config):
            return os.fspath(self.config)
        if isinstance(self.config, dict):
            self.tmp = tempfile.NamedTemporaryFile("w", suffix="-%s.toml" % self.what, delete=False)
            with self.tmp:
                self.tmp.write(_toml_text(self.config))
            return self.tmp.name
        raise TypeError("%s must be a path or a dict of tables, not %s" % (self.what, type(self.config).__name__))

    def __exit__(self, *exc):
        if self.tmp is not None:
            os.unlink(self.tmp.name)
        return False


def _as_dataframe(d, as_dataframe):
    if as_dataframe:
        if _pd is None:
            raise ImportError("as_dataframe=True needs pandas")
        return _pd.DataFrame(d)
    return d


def read_log(path, as_dataframe=False):
    """Reads a sensor log (CSV) into a dict of numpy arrays: ``t`` and every column the
    log has, NaN where a row has no sample of that column. A DataFrame with
    ``as_dataframe=True`` (pandas)."""
    return _as_dataframe(_spinroll.read_log(os.fspath(path)), as_dataframe)


#: The first bytes of a binary estimate (``spinroll estimate --format binary``).
BINARY_ESTIMATE_MAGIC = b"SPINEST1"
_BINARY_TYPES = {1: "<f8", 2: "u1"}


def _read_binary_estimate(path):
    import struct

    with open(path, "rb") as f:
        fixed = f.read(20)
        if len(fixed) < 20 or fixed[:8] != BINARY_ESTIMATE_MAGIC:
            raise InvalidDataError("%s: binary estimate header: not a binary estimate" % path, file=str(path))
        header_size, count, record_size = struct.unpack("<III", fixed[8:20])
        rest = f.read(header_size - 20)
    if len(rest) != header_size - 20:
        raise InvalidDataError("%s: binary estimate header: the file ends within it" % path, file=str(path))
    names, formats, pos = [], [], 0
    for _ in range(count):
        code, length = rest[pos], rest[pos + 1]
        if code not in _BINARY_TYPES:
            raise InvalidDataError("%s: binary estimate header: unknown type code %d" % (path, code), file=str(path))
        names.append(rest[pos + 2:pos + 2 + length].decode("ascii"))
        formats.append(_BINARY_TYPES[code])
        pos += 2 + length
    dtype = np.dtype({"names": names, "formats": formats})
    if dtype.itemsize != record_size:
        raise InvalidDataError("%s: binary estimate header: record size %d, the columns make %d"
                               % (path, record_size, dtype.itemsize), file=str(path))
    body = os.path.getsize(path) - header_size
    if body % record_size:
        raise InvalidDataError("%s: the file ends within record %d" % (path, body // record_size + 1),
                               file=str(path))
    records = np.fromfile(path, dtype=dtype, offset=header_size)
    d = {n: np.ascontiguousarray(records[n]) for n in names}
    if "health" in d:  # its code as its word (docs/formats.md section 3.5)
        words = np.array(HEALTH_STATES)
        d["health"] = words[np.minimum(d["health"], len(HEALTH_STATES) - 1)]
    return d


#: The values of an estimate's ``health`` column, by their code in a binary estimate.
HEALTH_STATES = ("ok", "coasting", "inconsistent", "lost")


def read_estimate(path, as_dataframe=False):
    """Reads an estimate file, CSV or binary (``spinroll estimate --format binary``), into a
    dict of numpy arrays by column name (NaN for an empty cell; ``sources`` as integers).
    A DataFrame with ``as_dataframe=True`` (pandas)."""
    path = os.fspath(path)
    with open(path, "rb") as f:
        binary = f.read(len(BINARY_ESTIMATE_MAGIC)) == BINARY_ESTIMATE_MAGIC
    if binary:
        d = _read_binary_estimate(path)
    else:
        table = np.genfromtxt(path, delimiter=",", names=True, comments="#", dtype=float,
                              deletechars="", ndmin=1)
        d = {n: np.ascontiguousarray(table[n]) for n in table.dtype.names}
        if "sources" in d:
            d["sources"] = d["sources"].astype(np.uint8)
        if "health" in d:  # a word a row: read as text
            words = np.genfromtxt(path, delimiter=",", names=True, comments="#", dtype=None,
                                  encoding="utf-8", usecols=("health",), deletechars="", ndmin=1)
            d["health"] = np.atleast_1d(words["health"]).astype(str)
    return _as_dataframe(d, as_dataframe)


def write_log(path, log):
    """Writes a log (dict of arrays or DataFrame) as a sensor log CSV file; the file
    appears only when complete."""
    _spinroll.write_log(os.fspath(path), _columns(log))


def _estimate(log, config, baseline, diagnostics, stream, smooth=False):
    with _TomlFile(config, "config") as config_path:
        src = os.fspath(log) if _is_path(log) else _columns(log)
        # The smoother's scratch file (unnamed: nothing is left behind).
        scratch = tempfile.gettempdir()
        return _spinroll.estimate(src, config_path, baseline or "", bool(diagnostics), bool(stream),
                                  bool(smooth), scratch)


def estimate(log, config=None, *, baseline=None, diagnostics=False, stream=False, smooth=False,
             as_dataframe=None):
    """Estimates the roll of every gyro row of a log, exactly as ``spinroll estimate``.

    log: a dict of arrays, a DataFrame or a path. config: an estimator configuration, a
    path (TOML) or a dict of tables ({"gyro": {"noise_sigma_rad_s": 0.03}}). baseline:
    "gyro" or "magnetometer" for the single-source baselines. diagnostics: add the
    innovation and test-ratio columns. stream: as ``estimate --stream`` (nothing held
    back for the noise survey, the configured or default noise levels). smooth: as
    ``estimate --smooth`` (the fixed-interval smoother over the whole log).

    Returns a dict of numpy arrays with the estimate file's columns (a DataFrame when the
    log was one, or with ``as_dataframe=True``)."""
    est, _ = _estimate(log, config, baseline, diagnostics, stream, smooth)
    if as_dataframe is None:
        as_dataframe = _pd is not None and isinstance(log, _pd.DataFrame)
    return _as_dataframe(est, as_dataframe)


def estimate_summary(log, config=None, *, baseline=None, stream=False):
    """The estimate and what ``estimate -v`` prints about it: (estimate dict, summary dict
    with the noise levels used and where they came from, the counts of samples used and
    rejected, the final bias, scale-factor error, roll sigma and covariance)."""
    return _estimate(log, config, baseline, False, stream)


def _data_dir():
    """The folder with WMM2025's coefficients: $SPINROLL_DATA_DIR, the installed share
    folder, or the source tree the package was built from."""
    env = os.environ.get("SPINROLL_DATA_DIR")
    if env:
        return pathlib.Path(env)
    here = pathlib.Path(__file__).resolve().parent
    for up in here.parents:  # <prefix>/lib/pythonX.Y/dist-packages/spinroll -> <prefix>/share/spinroll
        candidate = up / "share" / "spinroll"
        if (candidate / "wmm2025" / "WMM.COF").exists():
            return candidate
    try:
        from ._build import SOURCE_DATA_DIR
        return pathlib.Path(SOURCE_DATA_DIR)
    except ImportError:  # pragma: no cover
        return here / "data"


def simulate(scenario, seed=None, as_dataframe=False):
    """Simulates a scenario (a TOML path, or a dict of tables as the scenario file has
    them) into a log: a dict of numpy arrays (NaN where a sensor has no sample), the same
    rows ``spinroll simulate`` writes (unrounded: the CSV file rounds to its decimals)."""
    with _TomlFile(scenario, "scenario") as path:
        if path is None:
            raise TypeError("simulate needs a scenario")
        wmm = str(_data_dir() / "wmm2025" / "WMM.COF")
        log = _spinroll.simulate(path, None if seed is None else int(seed), wmm)
    return _as_dataframe(log, as_dataframe)


class _LogPath:
    """A log as a path: used as it is, or written to a temporary file."""

    def __init__(self, log, writer):
        self.log, self.writer, self.dir = log, writer, None

    def __enter__(self):
        if _is_path(self.log):
            return os.fspath(self.log)
        self.dir = tempfile.TemporaryDirectory(prefix="spinroll-")
        path = os.path.join(self.dir.name, "data.csv")
        self.writer(path, self.log)
        return path

    def __exit__(self, *exc):
        if self.dir is not None:
            self.dir.cleanup()
        return False


def calibrate(log, max_samples=200000):
    """The 2-D magnetometer calibration of a log, as ``spinroll calibrate`` reports it: a
    dict with offset, soft_iron (row-major 2x2), semi_major, semi_minor, axis_ratio,
    tilt_deg, field_strength, radius_rms, noise_radius_rms, coverage, verdict, score,
    reason, samples, fitted. A log in memory is written to a temporary file first."""
    with _LogPath(log, write_log) as path:
        return _spinroll.calibrate(path, int(max_samples))


def _write_estimate(path, est):
    if _pd is not None and isinstance(est, _pd.DataFrame):
        est = {str(c): est[c].to_numpy() for c in est.columns}
    _spinroll.write_estimate(path, est)


def evaluate(estimate, truth_log, settle_s=10.0, reference="auto", counts_per_rev=24):
    """Scores an estimate against the log's truth (``roll_true``) or its encoder, as
    ``spinroll evaluate --json``: a dict with its keys (reference, settle_s, samples,
    offset_deg, rms_deg, max_deg, raw_rms_deg, raw_max_deg and, where they apply,
    gyro_bias_error, gyro_scale_error_error, final_gyro_bias, final_gyro_scale_error,
    roll_nees_mean, the encoder's counts). Estimate and log: in memory or paths (those in
    memory are written to temporary files first)."""
    with _LogPath(estimate, _write_estimate) as est_path, _LogPath(truth_log, write_log) as log_path:
        return _spinroll.evaluate(est_path, log_path, float(settle_s), reference, int(counts_per_rev))


class Estimator:
    """The estimator sample by sample, for live data: ``gyro(t, rate)``,
    ``magnetometer(t, y, z)``, ``light(t, l1, l2)``, ``accelerometer(t, ay, az)``.

    Samples with one time stamp form one row (as in a sensor log); a row is filtered when
    a sample with a later time stamp arrives or at ``flush()``, which returns its
    estimate (a dict: t, roll, roll_unwrapped, rate, gyro_bias, gyro_scale_error,
    roll_sigma, sources) when the row held a gyro sample. ``estimate`` is the latest one.
    The noise levels are the configured ones or the defaults (as ``estimate --stream``:
    nothing is held back to measure them), so fed the rows of a log it gives what
    ``estimate(log, config, stream=True)`` gives."""

    def __init__(self, config=None):
        with _TomlFile(config, "config") as path:
            self._e = _spinroll.Estimator(path)

    def gyro(self, t, rate):
        """A gyro sample: ``t`` its time stamp (s, increasing), ``rate`` the spin axis's
        angular rate (rad/s, right-handed about body x, docs/formats.md section 1)."""
        self._e.gyro(float(t), float(rate))

    def magnetometer(self, t, y, z):
        """A magnetometer sample: the field along body y and z at ``t`` (s), in any unit
        (uT, gauss, counts: the calibration and the noise are in that unit)."""
        self._e.magnetometer(float(t), float(y), float(z))

    def light(self, t, l1=None, l2=None):
        """The light sensors' readings at ``t`` (s): ``l1``, ``l2`` in any unit (None: that
        sensor has no sample at t)."""
        self._e.light(float(t), None if l1 is None else float(l1), None if l2 is None else float(l2))

    def accelerometer(self, t, ay, az):
        """The two transverse accelerometers at ``t`` (s): specific force along body y and z,
        m/s^2 (used with a configured radius: ``{"accelerometer": {"radius_m": ...}}``)."""
        self._e.accelerometer(float(t), float(ay), float(az))

    def flush(self):
        """Filters the pending row; its estimate (dict) when it held a gyro sample, else None."""
        return self._e.flush()

    @property
    def estimate(self):
        """The latest estimate (the pending row filtered first), None before any gyro row."""
        return self._e.current()

    @property
    def roll(self):
        """The latest roll, rad in (-pi, pi], None before any gyro row."""
        e = self.estimate
        return None if e is None else e["roll"]

    @property
    def covariance(self):
        """The filter's 3x3 covariance of [roll, scale-factor error, bias]."""
        return self._e.covariance()

    def summary(self):
        """The noise levels in use and the counts so far (as estimate_summary's)."""
        return self._e.summary()

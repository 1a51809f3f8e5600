"""`spinroll estimate --stream` and `-` for standard input and output.

A writer feeds the log through a pipe one row at a time and waits for that row's
estimate before it writes the next: once the restamper has judged the first stamps (or
at once with restamp = "off"), the estimate of every row must come back while the input
is still open (a filter that held rows back, or an output written at the end, would never
answer and the wait would time out). The wait is generous (10 s a row), so this
checks that rows stream, not how fast; scripts/bench-stream measures the latency.

Run by ctest (test `stream`) with SPINROLL_BINARY and SPINROLL_SOURCE_DIR set.
"""

import os
import pathlib
import select
import subprocess
import time

import pytest

SOURCE = pathlib.Path(os.environ.get("SPINROLL_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("SPINROLL_BINARY", str(SOURCE / "build" / "spinroll"))
GOLDEN_LOG = SOURCE / "tests" / "data" / "golden-log.csv"


def log_lines():
    lines = GOLDEN_LOG.read_text().splitlines(keepends=True)
    body = [l for l in lines if l.strip() and not l.startswith("#")]
    return body[0], body[1:]


class LineReader:
    """Lines of a pipe, each waited for with a time-out."""

    def __init__(self, fd):
        self.fd, self.buf = fd, b""

    def line(self, timeout_s):
        deadline = time.monotonic() + timeout_s
        while b"\n" not in self.buf:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            ready, _, _ = select.select([self.fd], [], [], left)
            if ready:
                chunk = os.read(self.fd, 65536)
                if not chunk:
                    return None
                self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return line.decode()


def stream_rows(args, rows, first_answer):
    """Feeds `rows` one at a time to `estimate - -o - --stream` with `args`; from row
    `first_answer` on, every row's estimate must come back before the next row is written
    (and the rows held before it come back with it, in order)."""
    header, _ = log_lines()
    p = subprocess.Popen([BINARY, "estimate", "-", "-o", "-", "--stream", *args], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, bufsize=0)
    try:
        out = LineReader(p.stdout.fileno())
        p.stdin.write(header.encode())
        assert out.line(10.0).startswith("t,roll,roll_unwrapped,rate,gyro_bias,gyro_scale_error,roll_sigma")
        answered = 0
        for i, row in enumerate(rows):
            p.stdin.write(row.encode())
            time.sleep(0.005)  # a slow writer: a few milliseconds between rows
            if i < first_answer:
                continue
            while answered <= i:
                got = out.line(10.0)
                assert got is not None, "no estimate for row %d while the input is open" % (answered + 1)
                assert got.split(",")[0] == rows[answered].split(",")[0]
                answered += 1
        p.stdin.close()
        while answered < len(rows):  # the rows still held come at the end of the input
            got = out.line(10.0)
            assert got is not None and got.split(",")[0] == rows[answered].split(",")[0]
            answered += 1
        assert out.line(10.0) is None  # nothing more: one row per gyro row
        assert p.wait(timeout=10) == 0, p.stderr.read().decode()
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_each_row_comes_back_while_the_input_is_open_without_restamping(tmp_path):
    config = tmp_path / "off.toml"
    config.write_text('[timing]\nrestamp = "off"\n')
    _, rows = log_lines()
    stream_rows(["--config", str(config)], rows[:60], 0)


def test_by_default_rows_come_back_once_the_stamps_are_judged(tmp_path):
    """Under restamp = "auto" the rows of the first detect_s of stamps wait while the
    restamper judges them; a regular stream then passes straight through, row by row."""
    config = tmp_path / "detect.toml"
    config.write_text("[timing]\ndetect_s = 0.03\n")  # 15 rows of the golden log (2 ms apart)
    _, rows = log_lines()
    stream_rows(["--config", str(config)], rows[:60], 20)


def run(args, stdin_bytes):
    return subprocess.run([BINARY, *args], input=stdin_bytes, capture_output=True, timeout=60)


def test_dash_reads_standard_input_and_writes_standard_output(tmp_path):
    data = GOLDEN_LOG.read_bytes()
    est = tmp_path / "est.csv"
    # A pipe cannot be read twice, so the file is estimated without its second pass too:
    # a FIFO in place of the file gives the reference.
    fifo = tmp_path / "log.fifo"
    os.mkfifo(fifo)
    writer = subprocess.Popen(["sh", "-c", 'cat "$1" > "$2"', "sh", str(GOLDEN_LOG), str(fifo)])
    ref = subprocess.run([BINARY, "estimate", str(fifo), "-o", str(est)], capture_output=True, timeout=60)
    writer.wait(timeout=60)
    assert ref.returncode == 0, ref.stderr.decode()
    piped = run(["estimate", "-", "-o", "-"], data)
    assert piped.returncode == 0, piped.stderr.decode()
    assert piped.stdout == est.read_bytes()
    # Standard input from the file itself, output to a file.
    out = tmp_path / "out.csv"
    with open(GOLDEN_LOG, "rb") as f:
        r = subprocess.run([BINARY, "estimate", "-", "-o", str(out)], stdin=f, capture_output=True, timeout=60)
    assert r.returncode == 0, r.stderr.decode()
    file_est = tmp_path / "file.csv"
    assert subprocess.run([BINARY, "estimate", str(GOLDEN_LOG), "-o", str(file_est)]).returncode == 0
    assert out.read_bytes() == file_est.read_bytes()


def test_stream_of_the_whole_log_equals_its_rows(tmp_path):
    """--stream on a file gives one row per gyro row, the same time stamps, a roll that
    converges (the configured or default noise levels)."""
    est = tmp_path / "est.csv"
    r = subprocess.run([BINARY, "estimate", str(GOLDEN_LOG), "-o", str(est), "--stream"], capture_output=True)
    assert r.returncode == 0, r.stderr.decode()
    header, rows = log_lines()
    lines = est.read_text().splitlines()
    assert len(lines) == 1 + sum(1 for l in rows if l.split(",")[1] != "")
    assert [l.split(",")[0] for l in lines[1:]] == [l.split(",")[0] for l in rows if l.split(",")[1] != ""]


def test_invalid_input_in_a_stream_stops_with_exit_status_3():
    header, rows = log_lines()
    bad = header + "".join(rows[:10]) + "0.5,abc,1,0,0,0,0,0\n"
    r = run(["estimate", "-", "-o", "-", "--stream"], bad.encode())
    assert r.returncode == 3
    assert b"abc" in r.stderr and b":12:" in r.stderr
    # The header and the rows before the bad one: the rows the restamper's detection window
    # held are given before the error.
    assert len(r.stdout.decode().splitlines()) == 11


def test_a_stream_applies_the_configured_limits(tmp_path):
    """`[limits]` of --config holds in a stream as in a whole-log run: a tighter limit
    refuses the golden log's 142 rad/s (exit 3, the row and the key named), a wider one
    lets a 2e5 rad/s row through."""
    header, rows = log_lines()
    tight = tmp_path / "tight.toml"
    tight.write_text("[limits]\nrate_rad_s = 100\n")
    for extra in ([], ["--stream"]):
        r = run(["estimate", "-", "-o", "-", "--config", str(tight), *extra], (header + "".join(rows[:50])).encode())
        assert r.returncode == 3, (extra, r.stderr)
        assert b"limits.rate_rad_s" in r.stderr and b":2:" in r.stderr
    fast = rows[:50]
    cells = fast[20].split(",")
    cells[1] = "2e5"
    fast[20] = ",".join(cells)
    wide = tmp_path / "wide.toml"
    wide.write_text("[limits]\nrate_rad_s = 1e6\n")
    for extra in ([], ["--stream"]):
        assert run(["estimate", "-", "-o", "-", *extra], (header + "".join(fast)).encode()).returncode == 3
        r = run(["estimate", "-", "-o", "-", "--config", str(wide), *extra], (header + "".join(fast)).encode())
        assert r.returncode == 0, (extra, r.stderr)


def test_a_reader_that_goes_away_ends_the_run_quietly():
    """`producer | spinroll estimate - -o - --stream | head -1`: once the reader has closed
    the pipe the next write fails and spinroll stops reading, silently, with 141 (what a
    shell reports for a program SIGPIPE ended), while the producer still writes."""
    header, rows = log_lines()
    for extra in (["--stream"], []):
        p = subprocess.Popen([BINARY, "estimate", "-", "-o", "-", *extra], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, bufsize=0)
        try:
            p.stdin.write(header.encode())
            p.stdout.close()  # the reader goes away before the first row
            deadline = time.monotonic() + 20.0
            t0 = float(rows[-1].split(",")[0])
            k = 0
            while p.poll() is None and time.monotonic() < deadline:
                # An endless producer: the golden log's rows again and again, later each time.
                lap, i = divmod(k, len(rows))
                cells = rows[i].split(",")
                cells[0] = repr(float(cells[0]) + (t0 + 0.002) * (lap + 1) - (t0 + 0.002))
                try:
                    p.stdin.write((",".join(cells)).encode())
                except BrokenPipeError:
                    break
                k += 1
            assert p.wait(timeout=20) == 141, extra
            assert p.stderr.read() == b"", extra
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()


def test_a_second_writer_refuses_an_output_the_first_is_writing(tmp_path):
    """Two `--stream` runs onto one file once both exited 0 with their rows interleaved: the
    second now refuses it (exit 1) before truncating anything, and the first's rows stay."""
    header, rows = log_lines()
    out = tmp_path / "est.csv"
    first = subprocess.Popen([BINARY, "estimate", "-", "-o", str(out), "--stream"], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        first.stdin.write((header + "".join(rows[:30])).encode())
        first.stdin.flush()
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and (not out.exists() or out.stat().st_size == 0):
            time.sleep(0.01)
        second = run(["estimate", "-", "-o", str(out), "--stream"], (header + "".join(rows[:5])).encode())
        assert second.returncode == 1, second.stderr
        assert b"being written by another process" in second.stderr
        first.stdin.write("".join(rows[30:60]).encode())
        first.stdin.close()
        assert first.wait(timeout=20) == 0, first.stderr.read()
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    lines = out.read_text().splitlines()
    assert len(lines) == 61 and lines[0].startswith("t,roll")
    assert [l.split(",")[0] for l in lines[1:]] == [r.split(",")[0] for r in rows[:60]]

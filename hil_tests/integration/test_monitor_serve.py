"""Both commands as a user runs them: ``uavhil serve --pty`` in one process, ``uavhil monitor``
on the path it printed in another."""

import re
import signal
import subprocess
import sys

from .test_serve_cli import PTY_LINE, ROOT, child_env, first_line, start_serve


def test_monitor_shows_the_served_turntable_live():
    serve = start_serve("--pty", "--report-s", "0")
    try:
        path = PTY_LINE.match(first_line(serve)).group(1)
        monitor = subprocess.run(
            [sys.executable, "-m", "hil.cli", "monitor", path, "--duration", "2",
             "--every", "0.5"], cwd=ROOT, env=child_env(),
            capture_output=True, text=True, timeout=30)
        serve.send_signal(signal.SIGINT)  # serve runs until the monitor is done
        serve_out, serve_err = serve.communicate(timeout=15)
    finally:
        serve.kill()
    assert serve.returncode == 0, serve_err
    assert serve_out.splitlines()[-1].startswith("serve: stopped by SIGINT after ")
    assert monitor.returncode == 0, monitor.stderr
    lines = monitor.stdout.splitlines()
    live = [line for line in lines if line.startswith("seq ")]
    assert len(live) >= 3  # a line every half second once telemetry flows
    yaws = [float(re.search(r"yaw ([+-]\d+\.\d\d)", line).group(1)) for line in live]
    assert all(abs(abs(yaw) - 180.0) <= 23.0 for yaw in yaws)  # the table swings about 180
    summary = re.match(r"monitor: 2\.\d s: (\d+) frames, (\d+) lost on air .*, 0 lost on "
                       r"serial, 0 corrupt, 0 not telemetry, 0 bytes skipped$", lines[-1])
    assert summary, lines[-1]
    frames, lost = int(summary.group(1)), int(summary.group(2))
    # two seconds of a 100 Hz stream; a busy host may release a few frames late, in a burst,
    # on either side of the window
    assert 170 <= frames + lost <= 215

"""``uavhil serve``'s stderr lines: a status line at its interval of wall time, a warning for
every stretch with late frames."""

import io

from hil.commands.serve import Reporter
from hil.realtime import Snapshot, Tally

MS = 1_000_000


def snapshot(wall_elapsed_ns, *, frames=50, frame_wall_ns=480 * MS, late=0):
    interval = Tally(frames=frames, late=late, virtual_ns=frames * 10 * MS,
                     wall_ns=frame_wall_ns, busy_ns=frame_wall_ns // 20)
    return Snapshot(interval, interval, 0, 0, 0, wall_elapsed_ns)


def test_a_status_line_at_every_report_when_both_intervals_agree():
    """The frames' own wall time (480 ms) is less than the 500 ms between reports: the loop's
    work between frames is wall time too, so it must not hold a status line back."""
    out = io.StringIO()
    reporter = Reporter(5 * MS, 0.5, stream=out)
    for k in range(1, 5):
        reporter(snapshot(k * 501 * MS))
    assert out.getvalue().count("\n") == 4
    assert all(line.startswith("serve: 0.5 s: 50 frames, ") for line in out.getvalue().splitlines())


def test_a_longer_status_interval_skips_reports_until_it_has_passed():
    out = io.StringIO()
    reporter = Reporter(5 * MS, 2.5, stream=out)
    for k in range(1, 8):
        reporter(snapshot(k * 1_001 * MS))
    assert out.getvalue().count("serve: ") == 2  # at 3.0 s and at 6.0 s


def test_late_frames_are_reported_over_the_wall_time_since_the_last_report():
    out = io.StringIO()
    reporter = Reporter(5 * MS, 0, stream=out)
    reporter(snapshot(1_000 * MS))
    reporter(snapshot(2_300 * MS, late=3))
    lines = out.getvalue().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("serve: behind real time: 3 of 50 frames late (> 5.00 ms) in the "
                               "last 1.3 s; ")

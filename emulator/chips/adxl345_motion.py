"""ADXL345 motion functions: activity, inactivity, free fall, single and double tap.

Inputs are internal counts at the full-resolution scale (nominally 256 LSB/g, offset registers
included). Thresholds are 62.5 mg/LSB = 16 counts; times as in adxl345.md section 6.4.
Activity, free fall and tap run on undecimated data (the chip feeds :meth:`MotionDetector.tick`
at the internal rate); inactivity runs on output samples (section 6.2). Each function runs only
while its INT_ENABLE bit and at least one of its axes are set (section 6.1).

Link (POWER_CTL D5, with activity and inactivity both enabled) serialises the two: detection
begins with inactivity; once inactivity is found activity is looked for, and vice versa
(section 4.6). Conditions are levels: a function that still holds after INT_SOURCE was read
latches its bit again at its next evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass

from .adxl345_map import (
    ACT_AC,
    ACT_AXES,
    ACT_INACT_CTL,
    ACTIVITY,
    DOUBLE_TAP,
    DUR,
    FREE_FALL,
    INACT_AC,
    INACT_AXES,
    INACTIVITY,
    INT_ENABLE,
    LATENT,
    LINK,
    POWER_CTL,
    SINGLE_TAP,
    TAP_AXES,
    TAP_AXES_MASK,
    TAP_SUPPRESS,
    THRESH_ACT,
    THRESH_FF,
    THRESH_INACT,
    THRESH_TAP,
    TIME_FF,
    TIME_INACT,
    WINDOW,
)

Counts = tuple[int, int, int]

COUNTS_PER_THRESHOLD_LSB = 16  # 62.5 mg at 256 LSB/g (section 6.4)
DUR_NS_PER_LSB = 625_000
LATENT_NS_PER_LSB = 1_250_000
WINDOW_NS_PER_LSB = 1_250_000
TIME_FF_NS_PER_LSB = 5_000_000
TIME_INACT_NS_PER_LSB = 1_000_000_000

# Link phases: which of activity / inactivity is being looked for.
LOOK_FOR_BOTH, LOOK_FOR_INACTIVITY, LOOK_FOR_ACTIVITY = 0, 1, 2

# Tap state machine (section 6.3).
IDLE, FIRST_TAP, LATENCY, TAP_WINDOW, SECOND_TAP, WAIT_QUIET = range(6)


def _axes(bits: int, x_bit: int) -> tuple[bool, bool, bool]:
    return bool(bits & x_bit), bool(bits & (x_bit >> 1)), bool(bits & (x_bit >> 2))


@dataclass(frozen=True)
class DetectionConfig:
    """The motion functions' settings, read from the registers (section 2.3)."""

    act_on: bool
    act_ac: bool
    act_axes: tuple[bool, bool, bool]
    act_threshold: int
    inact_on: bool
    inact_ac: bool
    inact_axes: tuple[bool, bool, bool]
    inact_threshold: int
    inact_time_ns: int
    ff_on: bool
    ff_threshold: int
    ff_time_ns: int
    single_on: bool
    double_on: bool
    tap_axes: tuple[bool, bool, bool]
    tap_threshold: int
    dur_ns: int
    latent_ns: int
    window_ns: int
    suppress: bool
    link: bool

    @classmethod
    def from_registers(cls, r: list[int]) -> DetectionConfig:
        enable = r[INT_ENABLE]
        ctl = r[ACT_INACT_CTL]
        tap = r[TAP_AXES]
        act_axes = _axes(ctl, 0x40)
        inact_axes = _axes(ctl, 0x04)
        tap_axes = _axes(tap, 0x04)
        act_on = bool(enable & ACTIVITY) and bool(ctl & ACT_AXES)
        inact_on = bool(enable & INACTIVITY) and bool(ctl & INACT_AXES)
        taps = r[DUR] != 0 and bool(tap & TAP_AXES_MASK)
        return cls(
            act_on=act_on, act_ac=bool(ctl & ACT_AC), act_axes=act_axes,
            act_threshold=r[THRESH_ACT] * COUNTS_PER_THRESHOLD_LSB,
            inact_on=inact_on, inact_ac=bool(ctl & INACT_AC), inact_axes=inact_axes,
            inact_threshold=r[THRESH_INACT] * COUNTS_PER_THRESHOLD_LSB,
            inact_time_ns=r[TIME_INACT] * TIME_INACT_NS_PER_LSB,
            ff_on=bool(enable & FREE_FALL),
            ff_threshold=r[THRESH_FF] * COUNTS_PER_THRESHOLD_LSB,
            ff_time_ns=r[TIME_FF] * TIME_FF_NS_PER_LSB,
            single_on=taps and bool(enable & SINGLE_TAP),
            double_on=taps and bool(enable & DOUBLE_TAP) and r[LATENT] != 0 and r[WINDOW] != 0,
            tap_axes=tap_axes, tap_threshold=r[THRESH_TAP] * COUNTS_PER_THRESHOLD_LSB,
            dur_ns=r[DUR] * DUR_NS_PER_LSB, latent_ns=r[LATENT] * LATENT_NS_PER_LSB,
            window_ns=r[WINDOW] * WINDOW_NS_PER_LSB, suppress=bool(tap & TAP_SUPPRESS),
            link=bool(r[POWER_CTL] & LINK) and act_on and inact_on,
        )

    @property
    def taps_on(self) -> bool:
        return self.single_on or self.double_on


class MotionDetector:
    """State of the motion functions; returns the INT_SOURCE bits each evaluation latches."""

    def __init__(self, config: DetectionConfig) -> None:
        self.config = config
        self.act_source = 0  # ACT_TAP_STATUS D6:D4 of the latest activity event
        self.tap_source = 0  # ACT_TAP_STATUS D2:D0 of the latest tap event
        self.restart()

    # -- configuration --------------------------------------------------------------------------
    def restart(self) -> None:
        """Measurement (re)starts: every function begins afresh."""
        self.phase = LOOK_FOR_INACTIVITY if self.config.link else LOOK_FOR_BOTH
        self.act_ref: Counts | None = None
        self.inact_ref: Counts | None = None
        self.inact_since: int | None = None
        self.ff_since: int | None = None
        self._tap_idle()

    def configure(self, config: DetectionConfig) -> None:
        """New register settings; functions whose settings changed start afresh."""
        old = self.config
        self.config = config
        self._follow_settings()
        if config.link != old.link:
            self.phase = LOOK_FOR_INACTIVITY if config.link else LOOK_FOR_BOTH
        if (config.act_on, config.act_ac, config.act_axes) != (old.act_on, old.act_ac,
                                                              old.act_axes):
            self.act_ref = None
        if (config.inact_on, config.inact_ac, config.inact_axes, config.inact_threshold) != (
                old.inact_on, old.inact_ac, old.inact_axes, old.inact_threshold):
            self.inact_ref = None
            self.inact_since = None
        if (config.ff_on, config.ff_threshold) != (old.ff_on, old.ff_threshold):
            self.ff_since = None
        if (config.single_on, config.double_on, config.tap_axes) != (
                old.single_on, old.double_on, old.tap_axes):
            self._tap_idle()

    # ``looks_for_activity``, ``looks_for_inactivity`` and ``wants_ticks`` (whether a function
    # needs the undecimated data now) follow ``config`` and ``phase`` alone: they are worked
    # out again wherever either is set (configure, and the phase's setter), for the sample
    # path to read as plain attributes
    @property
    def phase(self) -> int:
        """What the linked activity/inactivity pair looks for (LOOK_FOR_*)."""
        return self._phase

    @phase.setter
    def phase(self, phase: int) -> None:
        self._phase = phase
        self._follow_settings()

    def _follow_settings(self) -> None:
        c, phase = self.config, self._phase
        self.looks_for_activity = c.act_on and phase != LOOK_FOR_INACTIVITY
        self.looks_for_inactivity = c.inact_on and phase != LOOK_FOR_ACTIVITY
        self.wants_ticks = c.ff_on or c.taps_on or self.looks_for_activity

    # -- evaluations ----------------------------------------------------------------------------
    def tick(self, t_ns: int, c: Counts) -> int:
        """One undecimated sample: activity, free fall, tap."""
        bits = 0
        cfg = self.config
        if self.looks_for_activity:
            bits |= self.activity(c)
        if cfg.ff_on:
            bits |= self._free_fall(t_ns, c)
        if cfg.single_on or cfg.double_on:
            taps = self._tap(t_ns, c)
            if taps:
                self.tap_source = self.tap_first_axes
                bits |= taps
        return bits

    def output_sample(self, t_ns: int, c: Counts) -> int:
        """One output sample: inactivity (filtered data, section 2.3 TIME_INACT)."""
        if self.looks_for_inactivity:
            return self._inactivity(t_ns, c)
        return 0

    def activity(self, c: Counts) -> int:
        """Activity: any enabled axis beyond THRESH_ACT, dc or against the ac reference."""
        cfg = self.config
        if cfg.act_ac:
            ref = self.act_ref
            if ref is None:
                self.act_ref = c
                return 0
            d = (c[0] - ref[0], c[1] - ref[1], c[2] - ref[2])
        else:
            d = c
        thr = cfg.act_threshold
        axes = cfg.act_axes
        source = 0
        for i in range(3):
            if axes[i] and abs(d[i]) > thr:
                source |= 0x40 >> i
        if not source:
            return 0
        self.act_source = source
        if cfg.link:
            self.phase = LOOK_FOR_INACTIVITY
            self.inact_ref = None
            self.inact_since = None
        return ACTIVITY

    def _inactivity(self, t_ns: int, c: Counts) -> int:
        cfg = self.config
        thr = cfg.inact_threshold
        axes = cfg.inact_axes
        if cfg.inact_ac:
            ref = self.inact_ref
            if ref is None:
                self.inact_ref = ref = c
                self.inact_since = t_ns
            if any(axes[i] and abs(c[i] - ref[i]) >= thr for i in range(3)):
                self.inact_ref = c  # the reference follows whenever the threshold is exceeded
                self.inact_since = t_ns
                return 0
        elif any(axes[i] and abs(c[i]) >= thr for i in range(3)):
            self.inact_since = None
            return 0
        if self.inact_since is None:
            self.inact_since = t_ns
        if t_ns - self.inact_since < cfg.inact_time_ns:
            return 0
        if cfg.link:
            self.phase = LOOK_FOR_ACTIVITY
            self.act_ref = None
        return INACTIVITY

    def _free_fall(self, t_ns: int, c: Counts) -> int:
        cfg = self.config
        thr = cfg.ff_threshold
        if abs(c[0]) < thr and abs(c[1]) < thr and abs(c[2]) < thr:
            if self.ff_since is None:
                self.ff_since = t_ns
            return FREE_FALL if t_ns - self.ff_since >= cfg.ff_time_ns else 0
        self.ff_since = None
        return 0

    # -- tap (section 6.3) ----------------------------------------------------------------------
    def _tap_idle(self) -> None:
        self.tap_state = IDLE
        self.tap_start_ns = 0
        self.tap_end_ns = 0
        self.tap_first_axes = 0

    def _above_tap(self, c: Counts) -> int:
        cfg = self.config
        thr = cfg.tap_threshold
        axes = cfg.tap_axes
        above = 0
        for i in range(3):
            if axes[i] and abs(c[i]) > thr:
                above |= 0x04 >> i
        return above

    def _single(self) -> int:
        """The single tap is reported (alone, or once the double tap is decided)."""
        return SINGLE_TAP if self.config.single_on else 0

    def _tap(self, t_ns: int, c: Counts) -> int:
        cfg = self.config
        above = self._above_tap(c)
        state = self.tap_state
        if state == IDLE:
            if above:
                self.tap_state = FIRST_TAP
                self.tap_start_ns = t_ns
                self.tap_first_axes = above
            return 0
        if state == WAIT_QUIET:
            if not above:
                self.tap_state = IDLE
            return 0
        if state == FIRST_TAP:
            if above:
                if t_ns - self.tap_start_ns > cfg.dur_ns:
                    self.tap_state = WAIT_QUIET  # too long to be a tap
                return 0
            if t_ns - self.tap_start_ns > cfg.dur_ns:
                self.tap_state = IDLE
                return 0
            if not cfg.double_on:
                self.tap_state = IDLE
                return self._single()
            self.tap_state = LATENCY
            self.tap_end_ns = t_ns
            return 0
        if state == LATENCY:
            window_start = self.tap_end_ns + cfg.latent_ns
            if t_ns < window_start:
                if above and cfg.suppress:  # a spike between the taps cancels the double tap
                    self.tap_state = WAIT_QUIET
                    return self._single()
                return 0
            if above:  # already above threshold when the window opens
                self.tap_state = WAIT_QUIET
                return self._single()
            self.tap_state = TAP_WINDOW
            return 0
        if state == TAP_WINDOW:
            if t_ns >= self.tap_end_ns + cfg.latent_ns + cfg.window_ns:
                self.tap_state = IDLE
                return self._single()
            if above:
                self.tap_state = SECOND_TAP
                self.tap_start_ns = t_ns
            return 0
        # SECOND_TAP: it must start inside the window but may end after it.
        if above:
            if t_ns - self.tap_start_ns > cfg.dur_ns:
                self.tap_state = WAIT_QUIET
                return self._single()
            return 0
        self.tap_state = IDLE
        if t_ns - self.tap_start_ns > cfg.dur_ns:
            return self._single()
        return DOUBLE_TAP | self._single()

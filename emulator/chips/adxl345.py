"""The ADXL345 3-axis accelerometer, register by register (datasheets/adxl345.md).

The input is specific force in the chip's axes (m/s^2; flat and still, +1 g on Z). Output
samples are taken at the BW_RATE output data rate while measuring (first one tau + 1.1 ms after
Measure is set, section 4.2) and carry the part's drawn sensitivity, cross-axis, zero-g offset,
self-test response and the datasheet noise for the rate and power mode (section 4), quantised
and saturated to 13 bits, then offset-corrected (OFSx, 4 counts per LSB) and encoded per
DATA_FORMAT (section 3). The FIFO, interrupts and motion functions follow sections 5 and 6.

Time is lazy: each access brings the chip up to date. Samples nobody can observe are not
computed (their noise is skipped, so the ones that are computed do not depend on how often the
chip was synced). Only when an INT pin has edge listeners does the chip wake itself on the
clock at its sample instants. Activity, free fall and tap evaluate undecimated data at
3200 Hz while any of them is enabled (the internal rate is not stated, section 6.2).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..clock import Event, VirtualClock
from ..errors import ConfigError, MisuseLog, check_choice, check_range
from ..gpio import Pin
from ..regmap import Access
from ..world import STANDARD_GRAVITY
from .adxl345_fifo import BYPASS, MODE_NAMES, TRIGGER, SampleFifo
from .adxl345_format import (
    FASTEST_PERIOD_NS,
    NATIVE_MAX,
    NATIVE_MIN,
    OFFSET_COUNTS_PER_LSB,
    WAKEUP_PERIOD_NS,
    OutputFormat,
    odr_hz,
    period_ns,
)
from .adxl345_map import (
    ACT_INACT_CTL,
    ACT_TAP_STATUS,
    ACTIVITY,
    ASLEEP,
    AUTO_SLEEP,
    BW_RATE,
    DATA_FORMAT,
    DATA_READY,
    DATAX0,
    DATAZ1,
    DEVID,
    DUR,
    FIFO_CTL,
    FIFO_MODE_SHIFT,
    FIFO_SAMPLES_MASK,
    FIFO_STATUS,
    FIFO_TRIG,
    FIFO_TRIGGER_INT2,
    INT_ENABLE,
    INT_INVERT,
    INT_MAP,
    INT_SOURCE,
    LATCHED_EVENTS,
    LATENT,
    LINK,
    LOW_POWER,
    MEASURE,
    OFSX,
    OFSY,
    OFSZ,
    OVERRUN,
    POWER_CTL,
    RANGE_MASK,
    RATE_MASK,
    REGISTER_MAP,
    REGISTER_MAP_STORING_UNUSED,
    SELF_TEST,
    SLEEP,
    SPI_3WIRE,
    TAP_AXES,
    THRESH_ACT,
    THRESH_FF,
    THRESH_INACT,
    THRESH_TAP,
    TIME_FF,
    TIME_INACT,
    UNUSED_BITS,
    WAKEUP_MASK,
    WATERMARK,
    WINDOW,
)
from .adxl345_motion import DetectionConfig, MotionDetector
from .adxl345_physics import (
    SUPPLY_MAX_V,
    SUPPLY_MIN_V,
    SUPPLY_NOMINAL_V,
    ADXL345Errors,
    draw_errors,
    ideal_errors,
    noise_lsb,
)
from .adxl345_spi import ADXL345SPIPort
from .base import (
    ONE_BYTE,
    ChannelSpec,
    I2CRegisterPort,
    InputSource,
    NoiseStream,
    SensorChip,
    Vector,
)

Counts = tuple[int, int, int]

NEVER = 1 << 62  # a time after any run
TURN_ON_NS = 1_100_000  # first sample tau + 1.1 ms after measuring starts (section 4.2)
TICK_NS = FASTEST_PERIOD_NS  # undecimated evaluation of activity / free fall / tap: 3200 Hz
SELF_TEST_SETTLE_SAMPLES = 4  # output settles about 4 tau after SELF_TEST toggles (section 4.2)
INTERNAL_NOISE = noise_lsb(0xF, False)  # undecimated data: the noise of the 1600 Hz bandwidth
SLEEP_NOISE = noise_lsb(0x3, False)  # sleep samples (8..1 Hz): the noise of the low rates

_DETECTION_REGISTERS = frozenset({THRESH_TAP, DUR, LATENT, WINDOW, THRESH_ACT, THRESH_INACT,
                                  TIME_INACT, ACT_INACT_CTL, THRESH_FF, TIME_FF, TAP_AXES,
                                  INT_ENABLE, POWER_CTL})
_OPTIONS = ("rng", "name", "misuse", "ideal", "alt_address", "supply_v", "unused_bits",
            "log_reserved_reads")


def _signed8(value: int) -> int:
    return value - 0x100 if value & 0x80 else value


class ADXL345(SensorChip):
    """An emulated ADXL345 (see the module text; options are datasheet pin/part choices).

    ``alt_address`` is the level of the SDO/ALT ADDRESS pin: low (False) gives IIC address
    0x53, high gives 0x1D. ``supply_v`` is VS (2.0 to 3.6 V). ``unused_bits`` says what bits
    shown as 0 do when written ("mask": read 0; "store": read back); ``log_reserved_reads``
    also reports reads of reserved addresses (writes to them are always reported).
    """

    part = "ADXL345"
    quantity = "specific_force"
    register_map = REGISTER_MAP
    output_registers = tuple(range(DATAX0, DATAZ1 + 1))
    identity_registers = (DEVID,)
    ADDRESS_ALT_LOW = 0x53
    ADDRESS_ALT_HIGH = 0x1D
    SPI_MODE = 3
    PINS = ("INT1", "INT2")
    ack_holds_through_reads = True  # only faults' clock events change it

    def __init__(self, clock: VirtualClock, *, rng: np.random.Generator | None = None,
                 name: str | None = None, misuse: MisuseLog | None = None, ideal: bool = False,
                 alt_address: bool = False, supply_v: float = SUPPLY_NOMINAL_V,
                 unused_bits: str = "mask", log_reserved_reads: bool = False,
                 **unknown: object) -> None:
        if unknown:
            option, value = next(iter(unknown.items()))
            raise ConfigError(option, value, f"an ADXL345 option: {', '.join(_OPTIONS)}")
        check_choice("ideal", ideal, (False, True))
        check_choice("alt_address", alt_address, (False, True))
        check_range("supply_v", supply_v, SUPPLY_MIN_V, SUPPLY_MAX_V, "V")
        check_choice("unused_bits", unused_bits, ("mask", "store"))
        check_choice("log_reserved_reads", log_reserved_reads, (False, True))
        if unused_bits == "store":
            self.register_map = REGISTER_MAP_STORING_UNUSED
        super().__init__(clock, rng=rng, name=name, misuse=misuse)
        self.ideal = bool(ideal)
        self.alt_address = bool(alt_address)
        self.supply_v = float(supply_v)
        self.unused_bits = unused_bits
        self.log_reserved_reads = bool(log_reserved_reads)
        errors_rng, output_rng, internal_rng = self.rng.spawn(3)
        self._errors = (ideal_errors(self.supply_v) if ideal
                        else draw_errors(errors_rng, self.supply_v))
        self.noise = NoiseStream(output_rng)
        self._internal_noise = NoiseStream(internal_rng)
        self._reserved = [reg is None or reg.access is Access.RSVD
                          for reg in self.register_map.by_addr]
        self.fifo = SampleFifo()
        self._data = bytes(6)
        self._ready = False  # bypass mode DATA_READY
        self._lost = False  # bypass mode overrun
        self._data_touched = False
        self._auto_asleep = False
        self._next_sample_ns: int | None = None
        self._next_tick_ns: int | None = None
        self._self_test_level = 0
        self._ofs = (0, 0, 0)
        self._pins: dict[str, Pin | None] = dict.fromkeys(self.PINS)
        self._pin_levels: tuple[int, int] | None = None  # (INT1, INT2) as last driven
        self._wake: Event | None = None
        self._detector = MotionDetector(DetectionConfig.from_registers(self.regs.values))
        self._update_rate()
        self._period_ns = period_ns(self._rate_code)
        self._update_format()

    # -- identity and wiring --------------------------------------------------------------------
    @property
    def i2c_address(self) -> int:
        """7-bit IIC address set by the ALT ADDRESS pin (section 1.1)."""
        return self.ADDRESS_ALT_HIGH if self.alt_address else self.ADDRESS_ALT_LOW

    @classmethod
    def i2c_addresses(cls) -> tuple[int, int]:
        """Both possible IIC addresses: (ALT ADDRESS low, ALT ADDRESS high)."""
        return cls.ADDRESS_ALT_LOW, cls.ADDRESS_ALT_HIGH

    def i2c_port(self) -> I2CRegisterPort:
        """The IIC front end, to attach at :attr:`i2c_address`."""
        return I2CRegisterPort(self, self.i2c_address)

    def spi_port(self, wiring: str = "4-wire") -> ADXL345SPIPort:
        """The SPI front end (attach with ``mode=ADXL345.SPI_MODE``)."""
        return ADXL345SPIPort(self, wiring)

    def three_wire(self) -> bool:
        return bool(self.regs.values[DATA_FORMAT] & SPI_3WIRE)

    def connect_pin(self, name: str, pin: Pin) -> None:
        """Wire INT1 or INT2 to ``pin``; the chip drives its level (push-pull, section 6.1)."""
        check_choice("name", name, self.PINS)
        self._pins[name] = pin
        self._pin_levels = None  # the new pin gets its level at once
        pin.set_refresh(self.sync)
        self._refresh_status()
        self._schedule_wake()

    # -- configuration derived from registers ---------------------------------------------------
    def _update_rate(self) -> None:
        bw = self.regs.values[BW_RATE]
        self._rate_code = bw & RATE_MASK
        self._low_power = bool(bw & LOW_POWER)
        self._sigma_output = noise_lsb(self._rate_code, self._low_power)

    def _update_format(self) -> None:
        self.format = OutputFormat.from_registers(self.regs.values[DATA_FORMAT], self._rate_code)
        self._encode = self.format.encoder()
        self._build_sampler()  # its _data_of encodes in this format

    @property
    def errors(self) -> ADXL345Errors:
        """This part's drawn parameters (replace them to model a particular or faulty part)."""
        return self._errors

    @errors.setter
    def errors(self, errors: ADXL345Errors) -> None:
        if not isinstance(errors, ADXL345Errors):
            raise ConfigError("errors", errors, "an ADXL345Errors instance")
        self.sync()
        self._errors = errors
        self._build_sampler()

    @property
    def temperature_c(self) -> float:
        """Die temperature in degC; offset and sensitivity follow their drawn tempcos."""
        return self._temperature_c

    @temperature_c.setter
    def temperature_c(self, value: float) -> None:
        check_range("temperature_c", value, -40.0, 85.0, "degC")
        if hasattr(self, "_errors"):  # set once by SensorChip before the part exists
            self.sync()
            self._temperature_c = float(value)
            self._build_sampler()
        else:
            self._temperature_c = float(value)

    def connect_input(self, source: InputSource) -> None:
        """New input from now on (samples up to now are taken with the old one)."""
        self.sync()
        super().connect_input(source)
        self._build_sampler()

    def set_constant_input(self, value: Vector) -> None:
        """Hold the input at ``value`` from now on (m/s^2, chip axes)."""
        self.sync()
        super().set_constant_input(value)
        self._build_sampler()

    def _sample_period_ns(self) -> int:
        if self._asleep():
            return WAKEUP_PERIOD_NS[self.regs.values[POWER_CTL] & WAKEUP_MASK]
        return period_ns(self._rate_code)

    def _asleep(self) -> bool:
        return self._auto_asleep or bool(self.regs.values[POWER_CTL] & SLEEP)

    # -- the sample pipeline (section 3.8) ------------------------------------------------------
    def _build_sampler(self) -> None:
        """Make ``self._counts(t_ns, self_test_level, noise, sigma)`` for the part as it is now.

        Counts per m/s^2 (sensitivity and cross-axis at the temperature), zero-g offset and
        self-test force in counts, and the OFSx registers are bound into one function: one
        sample is then input -> counts -> noise -> 13-bit round and saturate -> + 4 * OFSx.
        Also ``self._data_of(...)``: the same sample's DATA bytes, ``self._encode(*counts)``,
        with the output format bound in too (so :meth:`_update_format` builds both again): the
        one sample function, made twice, the second time ending in the encoding.
        """
        e = self._errors
        dt = self._temperature_c - 25.0
        sens = [e.sensitivity_lsb_per_g[i] * (1.0 + e.sensitivity_tempco_per_c[i] * dt)
                for i in range(3)]
        m0, m1, m2, m3, m4, m5, m6, m7, m8 = (
            sens[i] * (1.0 if i == j else e.cross_axis[i][j]) / STANDARD_GRAVITY
            for i in range(3) for j in range(3))
        b0, b1, b2 = (sens[i] * (e.zero_g_offset_g[i] + e.offset_tempco_g_per_c[i] * dt)
                      for i in range(3))
        s0, s1, s2 = (sens[i] * e.self_test_g[i] / SELF_TEST_SETTLE_SAMPLES for i in range(3))
        o0, o1, o2 = self._ofs
        world_input = self._input
        noisy = not self.ideal
        floor = math.floor
        lo, hi = NATIVE_MIN, NATIVE_MAX

        def sampler(encode: Callable[[int, int, int], bytes] | None) -> Callable[..., Any]:
            """The sample function: its counts (``encode`` None) or ``encode(*counts)``."""

            def sample(t_ns: int, self_test_level: int, noise: NoiseStream,
                       sigma: tuple[float, float]) -> Counts | bytes:
                fx, fy, fz = world_input.at(t_ns)
                x = m0 * fx + m1 * fy + m2 * fz + b0
                y = m3 * fx + m4 * fy + m5 * fz + b1
                z = m6 * fx + m7 * fy + m8 * fz + b2
                if self_test_level:
                    x += self_test_level * s0
                    y += self_test_level * s1
                    z += self_test_level * s2
                if noisy:
                    nx, ny, nz = noise.next3()
                    sxy, sz = sigma
                    x += sxy * nx
                    y += sxy * ny
                    z += sz * nz
                cx = floor(x + 0.5)
                cy = floor(y + 0.5)
                cz = floor(z + 0.5)
                cx = lo if cx < lo else hi if cx > hi else cx
                cy = lo if cy < lo else hi if cy > hi else cy
                cz = lo if cz < lo else hi if cz > hi else cz
                if encode is None:
                    return cx + o0, cy + o1, cz + o2
                return encode(cx + o0, cy + o1, cz + o2)

            return sample

        self._counts = sampler(None)
        self._data_of = sampler(self._encode)  # the DATA bytes of a sample no detector looks at

    def _self_test_level_after(self, samples: int) -> int:
        """Self-test ramp position after ``samples`` more output samples."""
        level = self._self_test_level
        if self.regs.values[DATA_FORMAT] & SELF_TEST:
            return min(SELF_TEST_SETTLE_SAMPLES, level + samples)
        return level - samples if level > samples else 0

    def _show(self, data: bytes) -> None:
        self._data = data
        self.regs.values[DATAX0:DATAZ1 + 1] = data

    # -- time -----------------------------------------------------------------------------------
    def _advance(self, t0_ns: int, t1_ns: int) -> None:
        # due: the next output sample or undecimated tick (NEVER while not sampling)
        nxt = self._next_sample_ns
        tick = self._next_tick_ns
        due = NEVER if nxt is None else tick if tick is not None and tick < nxt else nxt
        if due > t1_ns:
            self._quiet_until_ns = due
            return
        while True:
            nxt = self._next_sample_ns
            if nxt is None:
                break
            tick = self._next_tick_ns
            if tick is None:
                asleep = bool(self._auto_asleep or self.regs.values[POWER_CTL] & SLEEP)  # _asleep()
                if not self._needs_each_sample(asleep):
                    period = self._period_ns
                    if nxt + period > t1_ns:
                        self._output_sample(nxt)
                        self._refresh_status()
                    elif asleep or self.fifo.mode == BYPASS:
                        self._newest_of_batch((t1_ns - nxt) // period + 1, asleep)
                    else:
                        self._batch((t1_ns - nxt) // period + 1)
                    break
            t = nxt if tick is None or nxt < tick else tick
            if t > t1_ns:
                break
            if t == tick:
                self._tick(t)
            if t == self._next_sample_ns:
                self._output_sample(t)
            self._refresh_status()
        self._schedule_wake()
        nxt = self._next_sample_ns  # quiet until what is due next, as at the start
        tick = self._next_tick_ns
        self._quiet_until_ns = NEVER if nxt is None else \
            tick if tick is not None and tick < nxt else nxt

    def _drop_samples(self, t0_ns: int, t1_ns: int) -> None:
        """No output sample and no undecimated tick in (t0, t1]; the grid moves on."""
        nxt = self._next_sample_ns
        if nxt is not None and nxt <= t1_ns:
            self._next_sample_ns = nxt + ((t1_ns - nxt) // self._period_ns + 1) * self._period_ns
        tick = self._next_tick_ns
        if tick is not None and tick <= t1_ns:
            self._next_tick_ns = tick + ((t1_ns - tick) // TICK_NS + 1) * TICK_NS
        self._schedule_wake()

    def _needs_each_sample(self, asleep: bool) -> bool:
        """Whether every output sample must be evaluated (else a span is taken at once);
        ``asleep``: what :meth:`_asleep` says now."""
        detector = self._detector
        if asleep:
            return detector.looks_for_activity
        if detector.looks_for_inactivity:
            return True
        fifo = self.fifo
        return fifo.mode == TRIGGER and not fifo.triggered and bool(self._trigger_sources())

    def _batch(self, k: int) -> None:
        """``k`` output samples into the FIFO (awake, a FIFO mode) with nothing to decide
        between them (section 5.2 semantics)."""
        period = self._period_ns
        first_t = self._next_sample_ns
        self._next_sample_ns = first_t + k * period
        fifo = self.fifo
        sigma = self._sigma_output
        noise = self.noise
        stored = fifo.stored_indices(k)
        if not self.ideal:
            noise.skip3(stored.start)
        level = self._self_test_level_after
        data_of = self._data_of
        built = [data_of(first_t + i * period, level(i + 1), noise, sigma) for i in stored]
        if not self.ideal:
            noise.skip3(k - stored.stop)
        self._self_test_level = self._self_test_level_after(k)
        fifo.push_many(k, built)
        head = fifo.head()
        if head is not None:
            self._show(head)
        self._refresh_status()

    def _newest_of_batch(self, k: int, asleep: bool) -> None:
        """``k`` output samples asleep (``asleep``: what :meth:`_asleep` says now) or in
        bypass, with nothing to decide between them: only the newest stays in the data
        registers, so only it is built; the others' noise is skipped, in stream order."""
        period = self._period_ns
        t = self._next_sample_ns + (k - 1) * period
        self._next_sample_ns = t + period
        sigma = SLEEP_NOISE if asleep else self._sigma_output
        noise = self.noise
        if not self.ideal:
            noise.skip3(k - 1)
        level = self._self_test_level
        if level or self.regs.values[DATA_FORMAT] & SELF_TEST:  # else it stays 0
            level = self._self_test_level = self._self_test_level_after(k)
        data = self._data_of(t, level, noise, sigma)
        if not asleep:
            self._lost = self._lost or self._ready or k > 1
            self._ready = True
        self._show(data)
        self._refresh_status()

    def _output_sample(self, t: int) -> None:
        """One output sample with everything evaluated on it."""
        values = self.regs.values
        level = self._self_test_level
        if level or values[DATA_FORMAT] & SELF_TEST:
            level = self._self_test_level = self._self_test_level_after(1)
        asleep = self._auto_asleep or values[POWER_CTL] & SLEEP
        sigma = SLEEP_NOISE if asleep else self._sigma_output
        detector = self._detector
        if detector.looks_for_activity if asleep else detector.looks_for_inactivity:
            c = self._counts(t, level, self.noise, sigma)
            data = self._encode(*c)
        else:  # no detector looks at this sample's counts (the branches below)
            data = self._data_of(t, level, self.noise, sigma)
        self._next_sample_ns = t + self._period_ns
        if asleep:  # sleep: data registers only; no DATA_READY, no FIFO (section 4.6)
            self._show(data)
            if detector.looks_for_activity and detector.activity(c):
                self._latch(ACTIVITY)
                if self._auto_asleep:
                    self._set_auto_asleep(False, t)
            return
        fifo = self.fifo
        if fifo.mode == BYPASS:
            self._lost = self._lost or self._ready
            self._ready = True
            self._show(data)
        else:
            fifo.push(data)
            head = fifo.entries[0]
            if head is not self._data:
                self._show(head)
        if not detector.looks_for_inactivity:
            return
        bits = detector.output_sample(t, c)
        if bits:
            self._latch(bits)
            auto = (values[POWER_CTL] & (LINK | AUTO_SLEEP)) == LINK | AUTO_SLEEP
            # An uncleared activity interrupt keeps the part awake (section 4.6).
            if auto and detector.config.link and not values[INT_SOURCE] & ACTIVITY:
                self._set_auto_asleep(True, t)
            self._update_ticking(t)

    def _tick(self, t: int) -> None:
        """One undecimated sample for activity, free fall and tap."""
        c = self._counts(t, self._self_test_level, self._internal_noise, INTERNAL_NOISE)
        bits = self._detector.tick(t, c)
        if bits:
            self._latch(bits)
        self._next_tick_ns = t + TICK_NS if self._detector.wants_ticks else None

    def _update_ticking(self, now: int) -> None:
        """Start or stop the undecimated evaluation, aligned to the output sample grid."""
        self._quiet_until_ns = 0  # (sampling restarts come here too) the schedule may move earlier
        nxt = self._next_sample_ns
        if nxt is None or self._asleep() or not self._detector.wants_ticks:
            self._next_tick_ns = None
            return
        if self._next_tick_ns is None:
            start = max(now, nxt - self._period_ns)
            self._next_tick_ns = nxt - (nxt - start - 1) // TICK_NS * TICK_NS

    def _start_sampling(self, now: int, turn_on: bool) -> None:
        self._period_ns = self._sample_period_ns()
        self._next_sample_ns = now + self._period_ns + (TURN_ON_NS if turn_on else 0)
        self._next_tick_ns = None
        self._update_ticking(now)

    def _stop_sampling(self) -> None:
        self._next_sample_ns = None
        self._next_tick_ns = None

    def _set_auto_asleep(self, asleep: bool, now: int) -> None:
        """Auto-sleep: drop to the wakeup rate on inactivity, wake on activity (4.6)."""
        self._auto_asleep = asleep
        values = self.regs.values
        values[ACT_TAP_STATUS] = (values[ACT_TAP_STATUS] & ~ASLEEP) | (ASLEEP if asleep else 0)
        self._start_sampling(now, turn_on=not asleep)

    # -- interrupts -----------------------------------------------------------------------------
    def _latch(self, bits: int) -> None:
        values = self.regs.values
        values[INT_SOURCE] |= bits
        detector = self._detector
        asleep_bit = values[ACT_TAP_STATUS] & ASLEEP
        values[ACT_TAP_STATUS] = detector.act_source | asleep_bit | detector.tap_source

    def _trigger_sources(self) -> int:
        """INT_ENABLE bits routed to the pin FIFO_CTL's Trigger bit selects (section 5.2)."""
        values = self.regs.values
        routed = values[INT_MAP] if values[FIFO_CTL] & FIFO_TRIGGER_INT2 else ~values[INT_MAP]
        return values[INT_ENABLE] & routed & 0xFF

    def _refresh_status(self) -> None:
        """INT_SOURCE's live bits, FIFO_STATUS, the trigger, and the INT pins."""
        values = self.regs.values
        fifo = self.fifo
        if fifo.mode == BYPASS:
            entries = 0
            ready, over = self._ready, self._lost
        else:
            entries = len(fifo.entries)
            ready, over = entries > 0, fifo.overrun
        samples = values[FIFO_CTL] & FIFO_SAMPLES_MASK
        source = ((values[INT_SOURCE] & LATCHED_EVENTS) | (DATA_READY if ready else 0)
                  | (WATERMARK if entries >= samples else 0) | (OVERRUN if over else 0))
        values[INT_SOURCE] = source
        values[FIFO_STATUS] = (FIFO_TRIG if fifo.triggered else 0) | entries
        if fifo.mode == TRIGGER and not fifo.triggered and source & self._trigger_sources():
            fifo.trigger(samples)
            head = fifo.head()
            if head is not None:
                self._show(head)
            self._refresh_status()
            return
        pins = self._pins
        if pins["INT1"] is None and pins["INT2"] is None:
            return
        active = source & values[INT_ENABLE]
        invert = 1 if values[DATA_FORMAT] & INT_INVERT else 0
        int2 = values[INT_MAP]
        levels = ((1 if active & ~int2 else 0) ^ invert, (1 if active & int2 else 0) ^ invert)
        if levels != self._pin_levels:  # drive only a change: the chip alone drives its pins
            self._drive_pins(levels)

    def _drive_pins(self, levels: tuple[int, int]) -> None:
        """Drive INT1 and INT2 (those connected) to ``levels`` and remember what was driven."""
        self._pin_levels = levels
        pins = self._pins
        if pins["INT1"] is not None:
            pins["INT1"].drive(levels[0])
        if pins["INT2"] is not None:
            pins["INT2"].drive(levels[1])

    def _schedule_wake(self) -> None:
        """With edge listeners on a pin, wake on the clock at the next sample instant."""
        int1, int2 = self._pins["INT1"], self._pins["INT2"]
        listening = (int1 is not None and int1.has_listeners) \
            or (int2 is not None and int2.has_listeners)
        if not listening and self._wake is None:
            return
        nxt = self._next_sample_ns
        tick = self._next_tick_ns
        if tick is not None and (nxt is None or tick < nxt):
            nxt = tick
        wake = self._wake
        if wake is not None:
            if listening and wake.time_ns == nxt and not wake.cancelled:
                return
            wake.cancel()
            self._wake = None
        if listening and nxt is not None:
            self._wake = self.clock.schedule_at(nxt, self._on_wake)

    def _on_wake(self) -> None:
        self._wake = None
        self.sync()

    # -- register access ------------------------------------------------------------------------
    def read_block(self, addr: int, length: int, increment: bool) -> tuple[bytes, int]:
        self.sync()
        if addr == DATAX0 and length == 6 and increment:  # the six-byte data read
            data = self._data
            self._data_read_done()
            return data, FIFO_CTL
        if length == 1 and DATAX0 <= addr <= DATAZ1:  # one data register: the loop below
            value = self._data[addr - DATAX0]
            self._data_touched = True
            if not increment:
                return ONE_BYTE[value], addr
            if addr == DATAZ1:
                self._data_read_done()
            return ONE_BYTE[value], addr + 1  # next_address: no wrap below the map's end
        out = bytearray(length)
        read = self.regs.read
        status_read = False
        for i in range(length):
            if DATAX0 <= addr <= DATAZ1:
                out[i] = self._data[addr - DATAX0]
                self._data_touched = True
                if addr == DATAZ1 and increment:
                    self._data_read_done()
            else:
                if self.log_reserved_reads and self._reserved[addr]:
                    self.report(f"read of reserved address 0x{addr:02X} (returns 0x00)")
                out[i] = read(addr)
                status_read = status_read or addr == INT_SOURCE
            addr = self.next_address(addr, increment)
        if status_read:
            self._refresh_status()
        return bytes(out), addr

    def read_singles(self, registers: tuple[tuple[int, bool], ...], clock: VirtualClock,
                     start_ns: int, instants: tuple[tuple[int, int], ...], horizon_ns: int
                     ) -> tuple[bytes, int]:
        """The run of :meth:`read_single` calls, its data register reads in line: what
        :meth:`read_block` of one byte and :meth:`end_access` do for them, with :meth:`sync`'s
        test for a span before ``_quiet_until_ns`` made in line (the per-register sample's
        reads mostly come between two samples). The pointer after the run is
        :meth:`next_address` of the last read, as each read gives it, asked once (the run is
        never empty)."""
        out = bytearray()
        fifo = self.fifo
        for (register, increment), (_, read_ns) in zip(registers, instants, strict=True):
            now = clock.now_ns = start_ns + read_ns
            if DATAX0 <= register <= DATAZ1:
                if now < self._quiet_until_ns and self.time_filter is None:
                    self._synced_ns = now  # what sync does for a span that changes nothing
                else:
                    self.sync()
                out.append(self._data[register - DATAX0])
                if fifo.mode == BYPASS and not (self._ready or self._lost):
                    self._data_touched = False  # what _data_read_done does with nothing to clear
                else:
                    self._data_read_done()
            else:
                out += self.read_single(register, increment)[0]
            if clock.horizon_ns <= horizon_ns:
                break
        return bytes(out), self.next_address(register, increment)

    def _data_read_done(self) -> None:
        """End of a data read: pop one FIFO entry, or clear bypass DATA_READY (section 5.3)."""
        self._data_touched = False
        fifo = self.fifo
        if fifo.mode == BYPASS:
            if not (self._ready or self._lost):
                return
            self._ready = self._lost = False
        elif fifo.pop() is not None:
            head = fifo.head()
            if head is not None:
                self._show(head)
        self._refresh_status()

    def end_access(self) -> None:
        if self._data_touched:
            self._data_read_done()

    def write_block(self, addr: int, data: bytes, increment: bool) -> tuple[int, int]:
        self.sync()
        regs = self.regs
        detection = False
        for value in data:
            unused = UNUSED_BITS.get(addr, 0) & value
            if unused:
                self.report(f"write 0x{value:02X} to {regs.map.by_addr[addr].name} sets bits "
                            f"0x{unused:02X} the datasheet shows as 0 (adxl345.md 2.2)")
            regs.write(addr, value)
            detection = detection or addr in _DETECTION_REGISTERS
            addr = self.next_address(addr, increment)
        if detection:
            self._configure_detector()
        self._update_ticking(self.clock.now_ns)
        self._refresh_status()
        self._schedule_wake()
        return len(data), addr

    def read_register(self, addr: int) -> int:
        data, _ = self.read_block(addr, 1, False)
        self.end_access()
        return data[0]

    def write_register(self, addr: int, value: int) -> None:
        self.write_block(addr, bytes([value & 0xFF]), False)

    # -- side effects of writes -----------------------------------------------------------------



    def on_write_ofsx(self, old: int, new: int) -> None:
        self._update_offsets()

    def on_write_ofsy(self, old: int, new: int) -> None:
        self._update_offsets()

    def on_write_ofsz(self, old: int, new: int) -> None:
        self._update_offsets()

    def _update_offsets(self) -> None:
        values = self.regs.values
        self._ofs = tuple(OFFSET_COUNTS_PER_LSB * _signed8(values[a]) for a in (OFSX, OFSY, OFSZ))
        self._build_sampler()

    def on_write_bw_rate(self, old: int, new: int) -> None:
        self._update_rate()
        self._update_format()
        if (old ^ new) & RATE_MASK and self._next_sample_ns is not None and not self._asleep():
            self._start_sampling(self.clock.now_ns, turn_on=False)  # new rate from now on

    def on_write_data_format(self, old: int, new: int) -> None:
        self._update_format()

    def on_write_fifo_ctl(self, old: int, new: int) -> None:
        fifo = self.fifo
        mode = new >> FIFO_MODE_SHIFT
        if mode == BYPASS and fifo.mode != BYPASS:
            fifo.clear()  # bypass empties the FIFO and re-arms the trigger (section 5.2)
        if mode != BYPASS and fifo.mode == BYPASS:
            self._ready = self._lost = False
        fifo.mode = mode

    def on_write_power_ctl(self, old: int, new: int) -> None:
        now = self.clock.now_ns
        if new & AUTO_SLEEP and not new & LINK and not old & AUTO_SLEEP:
            self.report("AUTO_SLEEP without Link has no effect (adxl345.md 2.3)")
        was_measuring, measuring = bool(old & MEASURE), bool(new & MEASURE)
        cleared = old & ~new & (LINK | AUTO_SLEEP | SLEEP)
        if cleared and was_measuring and measuring:
            self.report(f"POWER_CTL bits 0x{cleared:02X} cleared while measuring; the datasheet "
                        "recommends standby first, or the first samples are noisier (2.3)")
        was_asleep = self._auto_asleep or bool(old & SLEEP)
        if self._auto_asleep and (new & (LINK | AUTO_SLEEP)) != LINK | AUTO_SLEEP:
            self._auto_asleep = False
            self.regs.values[ACT_TAP_STATUS] &= ~ASLEEP
        asleep = self._asleep()
        if not measuring:
            self._stop_sampling()
        elif not was_measuring:
            self._configure_detector()
            self._detector.restart()
            # The output filter starts afresh: a self-test force already set is fully in.
            on = self.regs.values[DATA_FORMAT] & SELF_TEST
            self._self_test_level = SELF_TEST_SETTLE_SAMPLES if on else 0
            self._start_sampling(now, turn_on=True)
        elif asleep != was_asleep:
            self._start_sampling(now, turn_on=not asleep)
        elif asleep and (old ^ new) & WAKEUP_MASK:
            self._start_sampling(now, turn_on=False)

    def _configure_detector(self) -> None:
        """New motion settings; report the datasheet's "undesirable" zero settings (2.3)."""
        detector = self._detector
        old = detector.config
        new = DetectionConfig.from_registers(self.regs.values)
        values = self.regs.values
        for turned_on, register, name in (
                (new.act_on and not old.act_on, THRESH_ACT, "activity"),
                (new.inact_on and not old.inact_on, THRESH_INACT, "inactivity"),
                (new.ff_on and not old.ff_on, THRESH_FF, "free fall"),
                (new.ff_on and not old.ff_on, TIME_FF, "free fall"),
                (new.taps_on and not old.taps_on, THRESH_TAP, "tap")):
            if turned_on and values[register] == 0:
                self.report(f"{name} enabled with {self.register_map.by_addr[register].name} = 0 "
                            "(the datasheet calls this undesirable, adxl345.md 2.3)")
        detector.configure(new)

    # -- description ----------------------------------------------------------------------------
    @property
    def measuring(self) -> bool:
        return bool(self.regs.values[POWER_CTL] & MEASURE)

    @property
    def asleep(self) -> bool:
        """Sleeping (Sleep bit or auto-sleep): sampling at the wakeup rate."""
        return self._asleep()

    @property
    def odr_hz(self) -> float:
        """The configured output data rate (BW_RATE, section 4.1)."""
        return odr_hz(self._rate_code)

    @property
    def noise_lsb_rms(self) -> tuple[float, float, float]:
        """Output noise now, in LSB rms at 256 LSB/g (0 for an ideal part)."""
        if self.ideal:
            return (0.0, 0.0, 0.0)
        xy, z = SLEEP_NOISE if self._asleep() else self._sigma_output
        return (xy, xy, z)

    def channels(self) -> tuple[ChannelSpec, ...]:
        fmt = self.format
        lsb = fmt.g_per_code * STANDARD_GRAVITY
        code_max = fmt.code_max & ~1 if fmt.lsb_zero else fmt.code_max
        return tuple(ChannelSpec(f"accel_{axis}", self.quantity, "m/s^2", fmt.code_min * lsb,
                                 code_max * lsb, fmt.g_resolution * STANDARD_GRAVITY)
                     for axis in "xyz")

    def describe(self) -> dict:
        """What this instance is and how it is set up (JSON-able)."""
        values = self.regs.values
        return {
            "part": self.part,
            "name": self.name,
            "i2c_address": self.i2c_address,
            "options": {"ideal": self.ideal, "alt_address": self.alt_address,
                        "supply_v": self.supply_v, "unused_bits": self.unused_bits,
                        "log_reserved_reads": self.log_reserved_reads},
            "errors": self.errors.as_dict(),
            "temperature_c": self.temperature_c,
            "config": {
                "measuring": self.measuring,
                "asleep": self.asleep,
                "odr_hz": self.odr_hz,
                "low_power": self._low_power,
                "full_resolution": self.format.full_res,
                "range_g": 2 << (values[DATA_FORMAT] & RANGE_MASK),
                "fifo_mode": MODE_NAMES[self.fifo.mode],
                "noise_lsb_rms": list(self.noise_lsb_rms),
            },
        }


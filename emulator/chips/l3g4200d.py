"""STMicroelectronics L3G4200D three-axis gyroscope, register by register (datasheets/l3g4200d.md).

The chip is lazy: on each access it produces the samples its output data rate gave since the last
one (sample k of a run falls at ``origin + k / ODR``). Each sample runs the signal chain of section
4 in plain floats, in dps:

    x    = gain * rate + zero_rate + self_test + noise        (section 5.4 error model)
    l1   = LPF1(x)                                            (fixed per ODR, section 5.1)
    h    = l1 - HPF_state  or  l1 - REFERENCE                 (HPM, section 5.7; cut-off 5.8)
    l2   = LPF2(h if HPen else l1)                            (BW, section 5.1)
    out  = (l1, h, l2, l2)[Out_Sel],  int1 = (...)[INT1_Sel]  (section 5.10)
    raw  = clamp_int16(round(out / sensitivity))              (section 5.4, 3.9)

The filters are first order (y += a (x - y)), each with its -3 dB point exactly at the table's
cut-off; white noise of density 0.03 dps/sqrt(Hz) enters ahead of them, so the output noise
follows the selected bandwidth. When a long gap passes unobserved (no INT1 events enabled), only
the samples that can still be seen are computed: what the FIFO stores, and a tail long enough
for every filter in use to forget the skipped history (16 time constants).

IIC: 0x68 / 0x69 by the SDO pin; sub-address bit 7 enables auto-increment (section 2.1). SPI:
mode 3, R/W bit 7, MS bit 6, 3-wire when CTRL_REG4.SIM = 1 (section 2.2). Choices made where the
reference is silent are options of the constructor and are listed in docs/chips/l3g4200d.md.
"""

from __future__ import annotations

import math
from functools import partialmethod
from typing import ClassVar

import numpy as np

from ..clock import Event, VirtualClock
from ..errors import ConfigError, MisuseLog, check_choice, check_range
from ..gpio import Pin
from .base import (
    ONE_BYTE,
    ChannelSpec,
    I2CRegisterPort,
    InputSource,
    SensorChip,
    SPIRegisterPort,
    Vector,
    check_rng,
    power_on_time,
)
from .l3g4200d_error_model import L3G4200DErrors
from .l3g4200d_fifo import WATERMARK_RULES, GyroFifo
from .l3g4200d_int1 import Int1Generator
from .l3g4200d_regs import (
    AXIS_BIT_ORDERS,
    BDU,
    BLE,
    BOOT,
    CTRL_REG1,
    CTRL_REG2,
    CTRL_REG3,
    CTRL_REG4,
    CTRL_REG5,
    FIFO_CTRL_REG,
    FIFO_DEPTH,
    FIFO_EN,
    FIFO_MODE_NAMES,
    FM_BYPASS,
    FM_BYPASS_TO_STREAM,
    FM_FIFO,
    FM_STREAM,
    FULL_SCALE_DPS,
    H_LACTIVE,
    HPEN,
    HPF_CUTOFF_HZ,
    HPM_AUTORESET,
    HPM_NORMAL_RESET,
    HPM_REFERENCE,
    I1_BOOT,
    I1_INT1,
    I2_DRDY,
    I2_EMPTY,
    I2_ORUN,
    I2_WTM,
    I2C_ADDRESSES,
    INT1_CFG,
    INT1_DURATION,
    INT1_TSH_XH,
    LPF1_CUTOFF_HZ,
    LPF2_CUTOFF_HZ,
    MUST_BE_ZERO,
    ODR_HZ,
    OUT_X_L,
    OUT_Z_H,
    PD,
    REFERENCE,
    REGISTER_MAP,
    SENSITIVITY_DPS,
    SIM,
    ST_NEGATIVE,
    ST_NOT_ALLOWED,
    ST_POSITIVE,
    WHO_AM_I,
)

NEVER = 1 << 62  # a time after any run
RAD_TO_DEG = 180.0 / math.pi
DEG_TO_RAD = math.pi / 180.0
SETTLE_TIME_CONSTANTS = 16.0  # e^-16 ~ 1e-7: below 0.01 LSB of any full-scale step
TEMPERATURE_PERIOD_NS = 1_000_000_000  # OUT_TEMP refresh, 1 Hz (section 3.7)
PIN_NAMES = {"INT1": "INT1", "DRDY": "DRDY", "INT2": "DRDY"}
PIN_SOURCES = I1_INT1 | I1_BOOT | I2_DRDY | I2_WTM | I2_ORUN | I2_EMPTY  # CTRL_REG3 routing
INT2_POLARITY = ("fixed", "follows_h_lactive")


def _pole_terms(cutoff_hz: float, rate_hz: float) -> tuple[float, float]:
    """d = 1 - cos(w) and sqrt(d (2 + d)) at w = 2 pi fc / fs (computed without cancellation)."""
    d = 2.0 * math.sin(math.pi * cutoff_hz / rate_hz) ** 2
    return d, math.sqrt(d * (2.0 + d))


def lowpass_alpha(cutoff_hz: float, rate_hz: float) -> float:
    """y += a (x - y) with its -3 dB point exactly at ``cutoff_hz``.

    |H|^2 = a^2 / (1 - 2 p cos w + p^2) = 1/2 with p = 1 - a gives p = 1 + d - sqrt(d (2 + d)).
    """
    d, r = _pole_terms(cutoff_hz, rate_hz)
    return r - d


def highpass_alpha(cutoff_hz: float, rate_hz: float) -> float:
    """s += a (x - s), y = x - s with its -3 dB point exactly at ``cutoff_hz``.

    H = p (1 - z^-1) / (1 - p z^-1); |H|^2 = 1/2 gives p = 1 / (1 - d + sqrt(d (2 + d))).
    """
    d, r = _pole_terms(cutoff_hz, rate_hz)
    return 1.0 - 1.0 / (1.0 - d + r)


def _axis_code(out_sel: int) -> int:
    """Out_Sel / INT1_Sel to the tap: 0 LPF1, 1 HPF, 2 LPF2 (section 5.10)."""
    return 2 if out_sel & 2 else out_sel


class L3G4200D(SensorChip):
    """The gyroscope. Input: angular rate in chip axes, rad/s (``connect_input``)."""

    register_map = REGISTER_MAP
    part: ClassVar[str] = "L3G4200D"
    output_registers = tuple(range(OUT_X_L, OUT_Z_H + 1))
    identity_registers = (WHO_AM_I,)
    quantity: ClassVar[str] = "angular_rate"
    ack_holds_through_reads: ClassVar[bool] = True  # only faults' clock events change it

    def __init__(self, clock: VirtualClock, *, rng: np.random.Generator | None = None,
                 name: str | None = None, misuse: MisuseLog | None = None, ideal: bool = False,
                 sdo: int = 1, axis_bit_order: str = "xyz", watermark_rule: str = "greater",
                 fifo_burst_rollover: bool = True, turn_on_ms: float = 100.0,
                 boot_ms: float = 10.0, lpf1_cutoff_hz: tuple[float, ...] = LPF1_CUTOFF_HZ,
                 reference_weight_lsb: int = 256, sensitivity_tolerance: float = 0.02,
                 int2_polarity: str = "fixed", power_on_ns: int | None = None,
                 errors: L3G4200DErrors | None = None) -> None:
        check_choice("sdo", sdo, (0, 1))
        check_choice("axis_bit_order", axis_bit_order, AXIS_BIT_ORDERS)
        check_choice("watermark_rule", watermark_rule, WATERMARK_RULES)
        check_choice("fifo_burst_rollover", fifo_burst_rollover, (True, False))
        check_choice("ideal", ideal, (True, False))
        check_range("turn_on_ms", turn_on_ms, 0.0, 1000.0, "ms")
        check_range("boot_ms", boot_ms, 0.0, 100.0, "ms")
        check_choice("reference_weight_lsb", reference_weight_lsb, (1, 16, 128, 256))
        check_range("sensitivity_tolerance", sensitivity_tolerance, 0.0, 0.2)
        check_choice("int2_polarity", int2_polarity, INT2_POLARITY)
        check_rng(rng)
        power_on_ns = power_on_time(power_on_ns, clock)
        if errors is not None and (ideal or not isinstance(errors, L3G4200DErrors)):
            raise ConfigError("errors", errors, "an L3G4200DErrors, and only without ideal=True")
        cutoffs = tuple(lpf1_cutoff_hz) if isinstance(lpf1_cutoff_hz, tuple | list) else ()
        if len(cutoffs) != 4 or not all(
                isinstance(f, int | float) and 0 < f < odr / 2 for f, odr in zip(cutoffs, ODR_HZ,
                                                                                   strict=True)):
            raise ConfigError("lpf1_cutoff_hz", lpf1_cutoff_hz,
                              "four cut-offs in Hz, one per ODR 100/200/400/800, each below ODR/2")
        super().__init__(clock, rng=rng, name=name, misuse=misuse)
        self.sdo = sdo
        self.ideal = ideal
        self.options = {
            "sdo": sdo, "axis_bit_order": axis_bit_order, "watermark_rule": watermark_rule,
            "fifo_burst_rollover": fifo_burst_rollover, "turn_on_ms": float(turn_on_ms),
            "boot_ms": float(boot_ms), "lpf1_cutoff_hz": [float(f) for f in cutoffs],
            "reference_weight_lsb": reference_weight_lsb,
            "sensitivity_tolerance": float(sensitivity_tolerance), "int2_polarity": int2_polarity,
        }
        if errors is None:
            errors = L3G4200DErrors.ideal() if ideal else L3G4200DErrors.draw(
                self.rng, sensitivity_tolerance)
        self.errors = errors
        self.power_on_ns = power_on_ns
        self._axis_bits = tuple(1 << "xyz".index(axis) for axis in axis_bit_order)
        self._rollover = fifo_burst_rollover
        self._turn_on_ns = round(turn_on_ms * 1e6)
        self._boot_ns = round(boot_ms * 1e6)
        self._lpf1_cutoff = cutoffs
        self._reference_weight = reference_weight_lsb
        self._int2_follows = int2_polarity == "follows_h_lactive"
        self._fifo = GyroFifo(watermark_rule)
        self._int1 = Int1Generator()
        # outputs: what the OUT registers show, the newest sample, per-pair BDU locks
        self._out = [0, 0, 0]
        self._new = [0, 0, 0]
        self._lock = [-1, -1, -1]
        self._da = 0
        self._or = 0
        self._zyxda = False
        self._zyxor = False
        # filter states (dps)
        self._lpf1 = [0.0, 0.0, 0.0]
        self._hps = [0.0, 0.0, 0.0]
        self._lpf2 = [0.0, 0.0, 0.0]
        # power and sample timing
        self._powered = False
        self._producing = False
        self._drive_ready_ns = clock.now_ns
        self._origin_ns = clock.now_ns
        self._k = 0
        self._k_ready = 0
        self._boot_end_ns: int | None = None
        self._temp_origin_ns = clock.now_ns
        self._temp_index = -1
        self._temp_raw = 0
        self._gain_temp = math.nan
        # pins
        self._pins: dict[str, Pin] = {}
        self._int1_pin: Pin | None = None  # the same pins, named
        self._drdy_pin: Pin | None = None
        self._int1_active = False  # INT1's activity as last driven
        self._int1_level: int | None = None  # the levels last driven (None: not yet driven)
        self._drdy_level: int | None = None
        self._int1_hold = False
        self._event: Event | None = None
        self._use_h = self._use_2 = False
        self._configure()
        if power_on_ns + self._boot_ns > clock.now_ns:  # the trim download after power-up
            self._boot_end_ns = power_on_ns + self._boot_ns
            self.regs.values[CTRL_REG5] |= BOOT

    # -- inputs ---------------------------------------------------------------------------------
    def connect_input(self, source: InputSource) -> None:
        """Angular rate in chip axes, rad/s, from now on (samples already due keep the old one)."""
        self.sync()
        super().connect_input(source)

    def set_constant_input(self, value: Vector) -> None:
        """Hold the angular rate (chip axes, rad/s) from now on."""
        self.sync()
        super().set_constant_input(value)

    @property
    def temperature_c(self) -> float:
        """Die temperature, degC; a change applies from now on (the chip catches up first)."""
        return self._temperature_c

    @temperature_c.setter
    def temperature_c(self, value: float) -> None:
        self.sync()
        self._temperature_c = float(value)

    # -- identity ---------------------------------------------------------------------------------
    @classmethod
    def i2c_addresses(cls) -> tuple[int, int]:
        """The two IIC addresses: SDO/SA0 low, high (section 2.1)."""
        return I2C_ADDRESSES

    @property
    def i2c_address(self) -> int:
        return I2C_ADDRESSES[self.sdo]

    def i2c_port(self) -> I2CRegisterPort:
        """The IIC front end at this chip's address, to attach to a bus."""
        return I2CRegisterPort(self, self.i2c_address)

    def spi_port(self, wiring: str = "4-wire") -> SPIRegisterPort:
        """The SPI front end (attach with mode 3)."""
        return SPIRegisterPort(self, wiring)

    # -- configuration from the registers ---------------------------------------------------------
    def _configure(self) -> None:
        """Recompute everything derived from the control registers (after any write)."""
        self._quiet_until_ns = 0  # the sample timing may change
        r = self.regs.values
        c1, c2, c4, c5 = r[CTRL_REG1], r[CTRL_REG2], r[CTRL_REG4], r[CTRL_REG5]
        dr, bw = c1 >> 6, (c1 >> 4) & 3
        odr = ODR_HZ[dr]
        self._dr = dr
        self._odr = odr
        self._period_ns = 1_000_000_000 // odr
        self._axes = sum(bit for i, bit in enumerate(self._axis_bits) if c1 >> i & 1)
        self._full_scale = FULL_SCALE_DPS[(c4 >> 4) & 3]
        self._sens = SENSITIVITY_DPS[self._full_scale]
        self._inv_sens = 1.0 / self._sens
        self._bdu = bool(c4 & BDU)
        self._ble = 1 if c4 & BLE else 0
        self._st = (c4 >> 1) & 3
        hpm = (c2 >> 4) & 3
        self._hpm = hpm
        self._lpf2_cutoff = LPF2_CUTOFF_HZ[dr][bw]
        self._hpf_cutoff = HPF_CUTOFF_HZ[min(c2 & 0x0F, 9)][dr]
        self._a1 = lowpass_alpha(self._lpf1_cutoff[dr], odr)
        self._ah = highpass_alpha(self._hpf_cutoff, odr)
        self._a2 = lowpass_alpha(self._lpf2_cutoff, odr)
        self._hpen = bool(c5 & HPEN)
        self._out_sel = _axis_code(c5 & 3)
        self._int_sel = _axis_code((c5 >> 2) & 3)
        ref = r[REFERENCE]
        self._reference_dps = (ref - 256 if ref & 0x80 else ref) * self._reference_weight \
            * self._sens
        self._configure_paths()
        self._noise_sigma = self.errors.noise_density_dps_rthz * math.sqrt(odr / 2.0)
        # the settings _run reads, in one tuple: built here, where every one of them is set
        self._run_settings = (self._a1, self._ah, self._a2, self._use_h, self._use_2, self._hpen,
                              self._hpf_ref_mode, self._reference_dps, self._out_sel,
                              self._int_sel, self._noise_sigma)
        fifo_ctrl = r[FIFO_CTRL_REG]
        mode = fifo_ctrl >> 5 if c5 & FIFO_EN else FM_BYPASS
        was_active = self._fifo.active
        self._fifo.configure(mode if mode <= FM_BYPASS_TO_STREAM else FM_BYPASS, fifo_ctrl & 0x1F)
        if was_active != self._fifo.active:
            self._refresh_out()
        thresholds = tuple((r[INT1_TSH_XH + 2 * a] & 0x7F) << 8 | r[INT1_TSH_XH + 2 * a + 1]
                           for a in range(3))
        self._int1.configure(r[INT1_CFG], thresholds, r[INT1_DURATION])  # type: ignore[arg-type]
        self._update_gains()

    def _configure_paths(self) -> None:
        """Which filters run; a filter joining the path starts from its steady state."""
        out_sel, int_sel, hpen = self._out_sel, self._int_sel, self._hpen
        use_2 = out_sel == 2 or int_sel == 2
        use_h = out_sel == 1 or int_sel == 1 or (hpen and use_2)
        self._hpf_ref_mode = self._hpm == HPM_REFERENCE
        if use_h and not self._use_h:
            self._hps[:] = self._lpf1
        if use_2 and not self._use_2:
            self._lpf2[:] = self._steady_lpf2_input(self._lpf1)
        self._use_h, self._use_2 = use_h, use_2
        rates = [self._a1] + ([self._ah] if use_h and not self._hpf_ref_mode else []) \
            + ([self._a2] if use_2 else [])
        slowest = min(-math.log1p(-a) for a in rates)
        self._settle = math.ceil(SETTLE_TIME_CONSTANTS / slowest)

    def _steady_lpf2_input(self, lpf1: list[float]) -> list[float]:
        if not self._hpen:
            return list(lpf1)
        if self._hpf_ref_mode:
            return [v - self._reference_dps for v in lpf1]
        return [0.0, 0.0, 0.0]

    def _update_gains(self) -> None:
        """Gain (dps per rad/s) and bias (dps) per axis at today's temperature and settings."""
        t = self._temperature_c
        self._gain_temp = t
        errors = self.errors
        g = errors.gain(t)
        self._gain = (g[0] * RAD_TO_DEG, g[1] * RAD_TO_DEG, g[2] * RAD_TO_DEG)
        bias = errors.zero_rate_dps(self._full_scale, t)
        st = self._st
        if st in (ST_POSITIVE, ST_NEGATIVE):
            sign = 1.0 if st == ST_POSITIVE else -1.0
            s = errors.self_test_dps(self._full_scale)
            bias = (bias[0] + sign * s[0], bias[1] + sign * s[1], bias[2] + sign * s[2])
        self._bias = bias

    # -- register side effects --------------------------------------------------------------------
    def _check_zero_bits(self, addr: int, new: int) -> None:
        bad = new & MUST_BE_ZERO[addr]
        if bad:
            name = REGISTER_MAP.by_addr[addr].name
            self.report(f"{name} bits 0x{bad:02X} must be written 0 (kept, no effect)")

    def on_write_ctrl_reg1(self, old: int, new: int) -> None:
        now = self.clock.now_ns
        was_producing = self._producing
        self._configure()
        powered = bool(new & PD)
        if powered and not self._powered:
            self._drive_ready_ns = now + self._turn_on_ns
            self._temp_origin_ns = now
            self._temp_index = -1
        self._powered = powered
        producing = powered and self._axes != 0
        self._producing = producing
        if not powered:
            self._int1.reset()
        if producing and (not was_producing or (old >> 6) != (new >> 6)):
            self._start_sampling(now, was_producing)
        self._pins_changed()

    def _start_sampling(self, now: int, continuing: bool) -> None:
        """Sample timing restarts at ``now``; after power-down or sleep, filters start at rest."""
        self._quiet_until_ns = 0
        period = self._period_ns
        self._origin_ns = now
        self._k = 0
        if continuing:
            self._k_ready = 0
            return
        for state in (self._lpf1, self._hps, self._lpf2):
            state[:] = (0.0, 0.0, 0.0)
        wake = period * (6 if self._out_sel == 2 else 1)  # sleep to normal (section 5.2)
        ready = max(self._drive_ready_ns, now + wake)
        self._k_ready = -(-(ready - now) // period)

    def on_write_ctrl_reg2(self, old: int, new: int) -> None:
        self._check_zero_bits(CTRL_REG2, new)
        if new & 0x0F > 9:
            self.report(f"CTRL_REG2 HPCF=0b{new & 0x0F:04b} is undefined; the 0b1001 cut-off "
                        "is used")
        if (new >> 4) & 3 != (old >> 4) & 3:
            self._hps[:] = self._lpf1
        self._configure()

    def on_write_ctrl_reg3(self, old: int, new: int) -> None:
        self._pins_changed()

    def on_write_ctrl_reg4(self, old: int, new: int) -> None:
        self._check_zero_bits(CTRL_REG4, new)
        if (new >> 1) & 3 == ST_NOT_ALLOWED:
            self.report("CTRL_REG4 ST=10 is not allowed; the chip stays in normal mode")
        self._configure()
        if old & BDU and not new & BDU:
            self._lock[:] = (-1, -1, -1)
            self._refresh_out()

    def on_write_ctrl_reg5(self, old: int, new: int) -> None:
        self._check_zero_bits(CTRL_REG5, new)
        if new & BOOT and self._boot_end_ns is None:
            self._boot_end_ns = self.clock.now_ns + self._boot_ns
            if not self._boot_ns:
                self._finish_boot()
        self._configure()
        self._pins_changed()

    def on_write_reference(self, old: int, new: int) -> None:
        self._configure()

    def on_write_fifo_ctrl_reg(self, old: int, new: int) -> None:
        if new >> 5 > FM_BYPASS_TO_STREAM:
            self.report(f"FIFO_CTRL_REG FM=0b{new >> 5:03b} is undefined; the FIFO acts as bypass")
        self._configure()
        self._pins_changed()

    def _int1_config(self, old: int, new: int) -> None:
        self._configure()

    on_write_int1_cfg = _int1_config
    on_write_int1_tsh_xh = on_write_int1_tsh_xl = _int1_config
    on_write_int1_tsh_yh = on_write_int1_tsh_yl = _int1_config
    on_write_int1_tsh_zh = on_write_int1_tsh_zl = _int1_config
    on_write_int1_duration = _int1_config

    def _finish_boot(self) -> None:
        """The trim reload is done: BOOT self-clears (control registers are kept)."""
        self._boot_end_ns = None
        self.regs.values[CTRL_REG5] &= ~BOOT
        self._pins_changed()

    def on_read_reference(self) -> int:
        if self._hpm == HPM_NORMAL_RESET:
            self._hps[:] = self._lpf1  # section 5.9: the read zeroes the HPF's DC state
        return self.regs.values[REFERENCE]

    def on_read_out_temp(self) -> int:
        if self._powered:
            index = (self.clock.now_ns - self._temp_origin_ns) // TEMPERATURE_PERIOD_NS
            if index != self._temp_index:
                self._temp_index = index
                raw = round(self.errors.temperature_reference_c - self.temperature_c)
                self._temp_raw = max(-128, min(127, raw))
        return self._temp_raw & 0xFF

    def on_read_status_reg(self) -> int:
        return (0x80 if self._zyxor else 0) | self._or << 4 | (0x08 if self._zyxda else 0) \
            | self._da

    def on_read_fifo_src_reg(self) -> int:
        return self._fifo.source_byte()

    def on_read_int1_src(self) -> int:
        int1 = self._int1
        value = int1.read_source()
        if value and self._int1_active:
            self._int1_hold = True  # the pin is released only at the next sample (RIOT note)
        self._pins_changed()
        return value

    def _read_out_byte(self, addr: int) -> int:
        """One OUT_x register read: BLE byte order, BDU lock, DA/OR clearing, FIFO pop.

        The pins follow ZYXDA and the FIFO's flags, the only pin inputs a read changes, so they
        are driven again only when the read clears ZYXDA or pops the FIFO (every other change
        drives them where it happens: samples, writes, the boot's end, INT1_SRC reads)."""
        axis = (addr - OUT_X_L) >> 1
        upper = addr & 1
        out = self._out
        value = out[axis]
        byte = (value >> 8) & 0xFF if upper ^ self._ble else value & 0xFF
        bdu = self._bdu
        if bdu:
            lock = self._lock
            held = lock[axis]
            if held < 0:
                lock[axis] = upper
                complete = False
            else:
                complete = held != upper
                if complete:
                    lock[axis] = -1
        else:
            complete = upper
        pins_follow = False
        fifo = self._fifo
        if complete:  # the axis' pair has been read: DA and OR clear (section 3.8), BDU releases
            kept = ~(1 << axis)
            da = self._da = self._da & kept
            self._or &= kept
            if not da & self._axes:
                pins_follow = self._zyxda  # the read clears ZYXDA
                self._zyxda = self._zyxor = False
            if bdu:  # the released pair shows what _refresh_out gives it (the other unlocked
                # pairs show it already: every change of what they show refreshes them)
                if not fifo.active:
                    out[axis] = self._new[axis]
                elif fifo.entries:
                    out[axis] = fifo.entries[0][axis]
        if addr == OUT_Z_H and fifo.active and fifo.pop():
            self._refresh_out()
            pins_follow = True
        if pins_follow and self._pins:
            self._pins_changed()
        return byte

    on_read_out_x_l = partialmethod(_read_out_byte, 0x28)
    on_read_out_x_h = partialmethod(_read_out_byte, 0x29)
    on_read_out_y_l = partialmethod(_read_out_byte, 0x2A)
    on_read_out_y_h = partialmethod(_read_out_byte, 0x2B)
    on_read_out_z_l = partialmethod(_read_out_byte, 0x2C)
    on_read_out_z_h = partialmethod(_read_out_byte, 0x2D)

    def _refresh_out(self) -> None:
        """Unlocked pairs show the newest sample (bypass) or the FIFO's oldest entry.

        Called wherever what they show changes (a bypass sample writes the unlocked pairs
        itself), so between calls every unlocked pair shows it, and a pair that BDU releases
        is the only one :meth:`_read_out_byte` updates
        (hil_tests/chips/test_l3g4200d_unlocked_pairs.py)."""
        fifo = self._fifo
        if fifo.active:
            if not fifo.entries:
                return  # an empty FIFO shows the last data again (section 6.2)
            source = fifo.entries[0]
        else:
            source = self._new
        out, lock = self._out, self._lock
        if lock[0] < 0:  # X, Y, Z in turn (unrolled)
            out[0] = source[0]
        if lock[1] < 0:
            out[1] = source[1]
        if lock[2] < 0:
            out[2] = source[2]

    # -- bus access --------------------------------------------------------------------------------
    def i2c_subaddress(self, byte: int) -> tuple[int, bool]:
        """SUB bits 6:0 address the register; bit 7 enables auto-increment (section 2.1)."""
        return byte & 0x7F, byte & 0x80 != 0

    def next_address(self, addr: int, increment: bool) -> int:
        """+1 with a 7-bit wrap; 0x2D rolls back to 0x28 in FIFO modes (section 2.1, 6.2)."""
        if not increment:
            return addr
        if addr == OUT_Z_H and self._rollover and self._fifo.active:
            return OUT_X_L
        return (addr + 1) & 0x7F

    def three_wire(self) -> bool:
        return bool(self.regs.values[CTRL_REG4] & SIM)

    def write_block(self, addr: int, data: bytes, increment: bool) -> tuple[int, int]:
        """The writes, then the pins driven from what they changed (FIFO and INT1 settings)."""
        written = super().write_block(addr, data, increment)
        if self._pins:
            self._pins_changed()
        return written

    def write_register(self, addr: int, value: int) -> None:
        self.write_block(addr, ONE_BYTE[value & 0xFF], False)

    def read_singles(self, registers: tuple[tuple[int, bool], ...], clock: VirtualClock,
                     start_ns: int, instants: tuple[tuple[int, int], ...], horizon_ns: int
                     ) -> tuple[bytes, int]:
        """The run of :meth:`read_single` calls, its OUT register reads in line: what
        :meth:`read_block` of one byte does for them (the part has no end-of-access rule), with
        :meth:`sync`'s test for a span before ``_quiet_until_ns`` made in line (the
        per-register sample's reads mostly come between two samples). The pointer after the
        run is :meth:`next_address` of the last read, as each read gives it, asked once (the
        run is never empty)."""
        out = bytearray()
        read_out = self._read_out_byte
        for (register, increment), (_, read_ns) in zip(registers, instants, strict=True):
            now = clock.now_ns = start_ns + read_ns
            if OUT_X_L <= register <= OUT_Z_H:
                if now < self._quiet_until_ns and self.time_filter is None:
                    self._synced_ns = now  # what sync does for a span that changes nothing
                else:
                    self.sync()
                out.append(read_out(register))
            else:
                out += self.read_single(register, increment)[0]
            if clock.horizon_ns <= horizon_ns:
                break
        return bytes(out), self.next_address(register, increment)

    def read_block(self, addr: int, length: int, increment: bool) -> tuple[bytes, int]:
        """Fast paths for one OUT register and for whole X, Y, Z bursts from 0x28; everything
        else byte by byte."""
        if length == 1 and OUT_X_L <= addr <= OUT_Z_H:  # what regs.read's OUT hooks do
            self.sync()
            value = self._read_out_byte(addr)
            return ONE_BYTE[value], self.next_address(addr, True) if increment else addr
        lock = self._lock
        if addr != OUT_X_L or not increment or length % 6 or lock[0] >= 0 or lock[1] >= 0 \
                or lock[2] >= 0:
            # named, not super(): this is the per-register read's path
            return SensorChip.read_block(self, addr, length, increment)
        fifo = self._fifo
        rolling = self._rollover and fifo.active
        if length != 6 and not rolling:
            return super().read_block(addr, length, increment)
        self.sync()
        out = self._out
        chunks = []
        for _ in range(length // 6):
            x, y, z = out
            if self._ble:
                chunks.append(bytes(((x >> 8) & 255, x & 255, (y >> 8) & 255, y & 255,
                                     (z >> 8) & 255, z & 255)))
            else:
                chunks.append(bytes((x & 255, (x >> 8) & 255, y & 255, (y >> 8) & 255,
                                     z & 255, (z >> 8) & 255)))
            self._da = self._or = 0
            self._zyxda = self._zyxor = False
            if fifo.active and fifo.pop():
                self._refresh_out()
        if self._pins:
            self._pins_changed()
        return b"".join(chunks), OUT_X_L if rolling else FIFO_CTRL_REG

    # -- time -------------------------------------------------------------------------------------
    def _advance(self, t0_ns: int, t1_ns: int) -> None:
        """Finish the boot and make the samples due by ``t1_ns``; quiet until what comes next:
        the end of boot or the next sample, whichever comes first (NEVER: neither)."""
        if self._boot_end_ns is not None and t1_ns >= self._boot_end_ns:
            self._finish_boot()
        if self._producing:
            k1 = (t1_ns - self._origin_ns) // self._period_ns
            k0 = self._k
            if k1 > k0:
                self._k = k1
                if self._temperature_c != self._gain_temp:
                    self._update_gains()
                start = k0 + 1
                if k1 - k0 > self._settle + FIFO_DEPTH + 2 and not self._int1.enabled:
                    start = self._skip_unobservable(k0, k1)
                self._run(start, k1)
                if self._pins:
                    self._pins_changed()
        due = self._origin_ns + (self._k + 1) * self._period_ns if self._producing else NEVER
        boot = self._boot_end_ns
        self._quiet_until_ns = boot if boot is not None and boot < due else due

    def _drop_samples(self, t0_ns: int, t1_ns: int) -> None:
        """No sample in (t0, t1]: the sample index moves on, outputs and flags stay."""
        if self._boot_end_ns is not None and t1_ns >= self._boot_end_ns:
            self._finish_boot()
        if self._producing:
            self._k = max(self._k, (t1_ns - self._origin_ns) // self._period_ns)
        if self._pins:
            self._pins_changed()

    def _skip_unobservable(self, k0: int, k1: int) -> int:
        """Run what the FIFO still stores, skip what no register can show; return the next k."""
        fifo = self._fifo
        head_end = k0
        if fifo.behaviour == FM_FIFO and fifo.free:
            head_end = min(k1, max(k0, self._k_ready - 1) + fifo.free)
            self._run(k0 + 1, head_end)
        tail = self._settle + (FIFO_DEPTH if fifo.behaviour == FM_STREAM else 1)
        resume = k1 - tail + 1
        if resume <= head_end + 1:
            return head_end + 1
        if resume - 1 >= self._k_ready:  # skipped samples were delivered: flags as they left them
            self._or |= self._da & self._axes
            if self._zyxda:
                self._zyxor = True
            self._da |= self._axes
            self._zyxda = True
        x = self._chain_input(self._origin_ns + resume * self._period_ns)
        self._lpf1[:] = x
        self._hps[:] = x
        self._lpf2[:] = self._steady_lpf2_input(x)
        return resume

    def _chain_input(self, t_ns: int) -> list[float]:
        """The sensor's rate signal (dps) at ``t_ns`` without noise."""
        w = self._source(t_ns)
        g, b = self._gain, self._bias
        return [w[0] * g[0] + b[0], w[1] * g[1] + b[1], w[2] * g[2] + b[2]]

    def _run(self, k_from: int, k_to: int) -> None:
        """Produce samples k_from..k_to through the filter chain (plain floats, hot loop)."""
        if k_to < k_from:
            return
        origin, period = self._origin_ns, self._period_ns
        source = self._input.at
        noise3 = self.noise.next3
        gx, gy, gz = self._gain
        bx, by, bz = self._bias
        a1, ah, a2, use_h, use_2, hpen, ref_mode, ref, out_sel, int_sel, sigma = \
            self._run_settings
        l1x, l1y, l1z = self._lpf1
        hx, hy, hz = self._hps
        m2x, m2y, m2z = self._lpf2
        int_on = self._int1.enabled
        k_ready = self._k_ready
        deliver = self._deliver
        # bypass without INT1 events: each sample replaces the one before it in the OUT
        # registers, so only the newest is delivered (after the loop); those before it leave
        # their flags
        newest_only = not int_on and self._fifo.behaviour == FM_BYPASS
        px = py = pz = 0.0
        for k in range(k_from, k_to + 1):
            w = source(origin + k * period)
            if sigma:
                nx, ny, nz = noise3()
                l1x += a1 * (w[0] * gx + bx + nx * sigma - l1x)
                l1y += a1 * (w[1] * gy + by + ny * sigma - l1y)
                l1z += a1 * (w[2] * gz + bz + nz * sigma - l1z)
            else:
                l1x += a1 * (w[0] * gx + bx - l1x)
                l1y += a1 * (w[1] * gy + by - l1y)
                l1z += a1 * (w[2] * gz + bz - l1z)
            if use_h:
                if ref_mode:
                    px, py, pz = l1x - ref, l1y - ref, l1z - ref
                else:
                    hx += ah * (l1x - hx)
                    hy += ah * (l1y - hy)
                    hz += ah * (l1z - hz)
                    px, py, pz = l1x - hx, l1y - hy, l1z - hz
            if use_2:
                if hpen:
                    m2x += a2 * (px - m2x)
                    m2y += a2 * (py - m2y)
                    m2z += a2 * (pz - m2z)
                else:
                    m2x += a2 * (l1x - m2x)
                    m2y += a2 * (l1y - m2y)
                    m2z += a2 * (l1z - m2z)
            if newest_only or k < k_ready:
                continue
            if out_sel == 0:
                ox, oy, oz = l1x, l1y, l1z
            elif out_sel == 1:
                ox, oy, oz = px, py, pz
            else:
                ox, oy, oz = m2x, m2y, m2z
            if not int_on:
                deliver(ox, oy, oz)
                continue
            if int_sel == 0:
                ix, iy, iz = l1x, l1y, l1z
            elif int_sel == 1:
                ix, iy, iz = px, py, pz
            else:
                ix, iy, iz = m2x, m2y, m2z
            if deliver(ox, oy, oz, ix, iy, iz):
                hx, hy, hz = l1x, l1y, l1z  # HPM = 11: an INT1 event resets the HPF
        produced = k_to + 1 - max(k_from, k_ready)  # the samples past the turn-on
        if newest_only and produced > 0:
            if out_sel == 0:
                ox, oy, oz = l1x, l1y, l1z
            elif out_sel == 1:
                ox, oy, oz = px, py, pz
            else:
                ox, oy, oz = m2x, m2y, m2z
            if produced > 1:
                # those it replaces unread left DA set (section 3.8): the newest then sets
                # OR on its axes and ZYXOR, whatever the flags were before them
                self._or |= self._axes
                self._zyxor = True
            deliver(ox, oy, oz)
        self._lpf1[:] = (l1x, l1y, l1z)
        if use_h or int_on:  # the HPF state moves only on its path or at an INT1 reset
            self._hps[:] = (hx, hy, hz)
        if use_2:
            self._lpf2[:] = (m2x, m2y, m2z)

    def _deliver(self, ox: float, oy: float, oz: float, ix: float | None = None,
                 iy: float = 0.0, iz: float = 0.0) -> bool:
        """One output sample (dps): registers, STATUS, FIFO, and with INT1 events enabled
        (``ix`` given) INT1's sample. True: reset the HPF."""
        inv = self._inv_sens
        vx, vy, vz = round(ox * inv), round(oy * inv), round(oz * inv)
        vx = 32767 if vx > 32767 else -32768 if vx < -32768 else vx
        vy = 32767 if vy > 32767 else -32768 if vy < -32768 else vy
        vz = 32767 if vz > 32767 else -32768 if vz < -32768 else vz
        new = self._new
        axes = self._axes
        if axes == 7:
            new[0], new[1], new[2] = vx, vy, vz
        else:
            if axes & 1:
                new[0] = vx
            if axes & 2:
                new[1] = vy
            if axes & 4:
                new[2] = vz
        self._or |= self._da & axes
        if self._zyxda:
            self._zyxor = True
        self._da |= axes
        self._zyxda = True
        self._int1_hold = False
        fifo = self._fifo
        if fifo.behaviour == FM_BYPASS:
            out, lock = self._out, self._lock
            if lock[0] < 0:
                out[0] = new[0]
            if lock[1] < 0:
                out[1] = new[1]
            if lock[2] < 0:
                out[2] = new[2]
        else:
            head = fifo.entries[0] if fifo.entries else None
            if fifo.push((new[0], new[1], new[2])) and fifo.entries[0] is not head:
                self._refresh_out()  # first entry of an empty FIFO, or stream dropped the oldest
        if ix is None:  # no INT1 event enabled
            return False
        int1 = self._int1
        # the event generator sees the same sample; a FIFO mode switch applies from the next one
        if not int1.update(round(ix * inv), round(iy * inv), round(iz * inv)):
            return False
        was_active = fifo.active
        fifo.trigger()
        if was_active != fifo.active:
            self._refresh_out()
        return self._hpm == HPM_AUTORESET

    # -- pins -------------------------------------------------------------------------------------
    def connect_pin(self, name: str, pin: Pin) -> None:
        """Wire an output: 'INT1' or 'DRDY' (also called 'INT2')."""
        check_choice("name", name, tuple(PIN_NAMES))
        if not isinstance(pin, Pin):
            raise ConfigError("pin", pin, "an emulator.gpio.Pin")
        key = PIN_NAMES[name]
        self._pins[key] = pin
        self._int1_pin, self._drdy_pin = self._pins.get("INT1"), self._pins.get("DRDY")
        if key == "INT1":
            self._int1_level = None
        else:
            self._drdy_level = None
        pin.set_refresh(self.sync)
        pin.add_listen_hook(self._on_listen)
        self._pins_changed()

    def _on_listen(self) -> None:
        """Someone started waiting for edges: catch up and schedule the next one."""
        self.sync()
        self._pins_changed()

    def _pins_changed(self) -> None:
        """Drive the connected pins from the state; keep an event for the next possible edge.

        A pin is driven when its level differs from the one this chip drove last (the chip is
        the only driver of its outputs, so the line keeps that level meanwhile)."""
        if not self._pins:
            return
        c3 = self.regs.values[CTRL_REG3]
        if c3 & PIN_SOURCES:
            int1_active, drdy_active = self._pin_sources_active(c3)
        else:  # nothing routed to either pin: both inactive
            int1_active = drdy_active = False
        self._int1_active = int1_active
        active_low = c3 & H_LACTIVE != 0
        int1, drdy = self._int1_pin, self._drdy_pin
        if int1 is not None:
            level = 1 if int1_active != active_low else 0
            if level != self._int1_level:
                self._int1_level = level
                int1.drive(level)
        if drdy is not None:
            level = 1 if drdy_active != (active_low and self._int2_follows) else 0
            if level != self._drdy_level:
                self._drdy_level = level
                drdy.drive(level)
        if (int1 is not None and int1.has_listeners) or (drdy is not None and drdy.has_listeners):
            self._arm()

    def _pin_sources_active(self, c3: int) -> tuple[bool, bool]:
        """Whether INT1 and DRDY/INT2 are active for the sources CTRL_REG3 routes to them."""
        int1_active = ((c3 & I1_INT1 != 0 and (self._int1.ia or self._int1_hold))
                       or (c3 & I1_BOOT != 0 and self._boot_end_ns is not None))
        drdy_active = c3 & I2_DRDY != 0 and self._zyxda
        if c3 & (I2_WTM | I2_ORUN | I2_EMPTY):
            wtm, ovrn, empty = self._fifo.flags()
            drdy_active = drdy_active or bool((c3 & I2_WTM and wtm) or (c3 & I2_ORUN and ovrn)
                                              or (c3 & I2_EMPTY and empty))
        return int1_active, drdy_active

    def _arm(self) -> None:
        """Someone listens for edges: keep a clock event at the next sample (or end of boot)."""
        due: int | None = None
        if self._producing:
            due = self._origin_ns + (self._k + 1) * self._period_ns
        if self._boot_end_ns is not None:
            due = self._boot_end_ns if due is None else min(due, self._boot_end_ns)
        event = self._event
        if event is not None and not event.cancelled and event.time_ns == due:
            return
        if event is not None:
            event.cancel()
        self._event = None if due is None else self.clock.schedule_at(due, self._on_event)

    def _on_event(self) -> None:
        self._event = None
        self.sync()
        self._pins_changed()

    # -- description ------------------------------------------------------------------------------
    @property
    def mode(self) -> str:
        """'power-down', 'sleep' or 'normal' (section 5.2)."""
        if not self._powered:
            return "power-down"
        return "normal" if self._axes else "sleep"

    @property
    def full_scale_dps(self) -> int:
        return self._full_scale

    @property
    def odr_hz(self) -> int:
        return self._odr

    def channels(self) -> tuple[ChannelSpec, ...]:
        lsb = self._sens * DEG_TO_RAD
        return tuple(ChannelSpec(f"rate_{axis}", "angular_rate", "rad/s", -32768 * lsb,
                                 32767 * lsb, lsb) for axis in "xyz")

    def describe(self) -> dict:
        """What this instance is: options, drawn errors and the current configuration."""
        return {
            "part": self.part,
            "name": self.name,
            "i2c_address": self.i2c_address,
            "ideal": self.ideal,
            "power_on_ns": self.power_on_ns,
            "temperature_c": self.temperature_c,
            "options": dict(self.options),
            "errors": self.errors.as_dict(),
            "config": {
                "mode": self.mode,
                "odr_hz": self._odr,
                "lpf1_cutoff_hz": self._lpf1_cutoff[self._dr],
                "lpf2_cutoff_hz": self._lpf2_cutoff,
                "hpf_cutoff_hz": self._hpf_cutoff,
                "full_scale_dps": self._full_scale,
                "sensitivity_dps_per_lsb": self._sens,
                "fifo_mode": FIFO_MODE_NAMES[self._fifo.mode],
                "output_path": ("LPF1", "LPF1+HPF", "LPF1+HPF+LPF2" if self._hpen
                                else "LPF1+LPF2")[self._out_sel],
            },
        }

"""Honeywell HMC5883L 3-axis magnetometer: registers, IIC pointer rules, measurements over time.

Section references (``§``) are to ``datasheets/hmc5883l.md``. The register map is data
(:mod:`.hmc5883l_map`); the transfer function and the part's errors are
:mod:`.hmc5883l_physics`. This module is the behaviour:

* the IIC pointer (auto-increment on reads and writes, the 9 -> 3 and 12 -> 0 wrap by default,
  the literal Rev E +1 as an option; §1.3);
* continuous, single-measurement and idle modes on virtual time (§2.3, §3.3): each result
  ends with a 250 us window in which RDY is 0 and DRDY low, then the data are committed, RDY
  set and DRDY released (§1.4);
* the gain pipeline: a measurement uses the gain in force when the previous measurement was made,
  so the first one after a CRB write still has the old gain (§2.2);
* LOCK and RDY exactly as §2.5's rules: a partial read of the six data bytes or a read of MR
  locks the data; a complete read, an MR write or a CRA write releases them; results that
  complete while locked are dropped.

Time is lazy (:meth:`_advance`); clock events are scheduled only for a DRDY pin with listeners.
"""

from __future__ import annotations

from functools import partialmethod
from typing import ClassVar

import numpy as np

from ..clock import Event, VirtualClock
from ..errors import ConfigError, MisuseLog, check_choice
from ..gpio import Pin
from . import hmc5883l_map as ds
from .base import ONE_BYTE, ChannelSpec, I2CRegisterPort, SensorChip, check_rng, power_on_time
from .hmc5883l_map import HMC5883L_MAP
from .hmc5883l_physics import HMC5883LErrors, convert

NEVER = 1 << 62
POINTER_RULES = ("wrap", "linear")
CONTINUOUS_STARTS = ("two-periods", "one-measurement")
MR_AFTER_SINGLE = (0x03, 0x83)
PINS = ("DRDY",)

# Continuous-mode period per CRA DO code (integer ns); the reserved code has none.
PERIODS_NS = tuple(round(1e9 / hz) for hz in ds.RATES_HZ)
_ALL_DATA = 0x3F  # one bit per data byte 0x03..0x08
_DATA_BIT = {addr: 1 << (addr - ds.DATA_FIRST) for addr in range(ds.DATA_FIRST, ds.DATA_LAST + 1)}


class HMC5883L(SensorChip):
    """The HMC5883L on an IIC bus at 0x1E.

    Options (§9 lists where the sources disagree):

    * ``pointer_rule``: ``'wrap'`` (default; after reading or writing 0x09 the pointer becomes
      0x03, after 0x0C or above it becomes 0x00, as the HMC5843/5883 datasheets state) or
      ``'linear'`` (Rev E literally: +1, invalid addresses read 0x00, 0xFF wraps to 0x00).
    * ``continuous_start``: the first continuous result ``'two-periods'`` (2/f_DO after the
      MR or CRA write, Rev E table 12; default) or ``'one-measurement'`` (6 ms, the operational
      example) after the write.
    * ``mr_after_single``: what MR reads when a single measurement has finished: 0x03 (the
      observation in §2.3; default) or 0x83 (the older revision's "MR7 set" note).
    * ``power_on_ns``: when the supply came up (default: now). The part answers IIC 200 us
      later and makes its power-on single measurement 56 ms later (§3.3, §3.4). A time in the
      past gives a part that has been on for that long.
    * ``errors``: the part's error model; by default drawn from ``rng`` (``ideal=True``: none).
    """

    register_map: ClassVar = HMC5883L_MAP
    part: ClassVar[str] = "HMC5883L"
    output_registers: ClassVar = tuple(range(ds.DATA_FIRST, ds.DATA_LAST + 1))
    identity_registers: ClassVar = (ds.IRA, ds.IRA + 1, ds.IRC)
    quantity: ClassVar[str] = "magnetic_field"
    ADDRESS: ClassVar[int] = ds.ADDRESS
    # time alone turns the power-up NACK into an ACK, never back; reads leave it
    ack_holds_through_reads: ClassVar[bool] = True

    def __init__(self, clock: VirtualClock, *, rng: np.random.Generator | None = None,
                 name: str | None = None, misuse: MisuseLog | None = None, ideal: bool = False,
                 pointer_rule: str = "wrap", continuous_start: str = "two-periods",
                 mr_after_single: int = 0x03, power_on_ns: int | None = None,
                 errors: HMC5883LErrors | None = None) -> None:
        check_choice("pointer_rule", pointer_rule, POINTER_RULES)
        check_choice("continuous_start", continuous_start, CONTINUOUS_STARTS)
        check_choice("mr_after_single", mr_after_single, MR_AFTER_SINGLE)
        power_on_ns = power_on_time(power_on_ns, clock)
        if errors is not None and (ideal or not isinstance(errors, HMC5883LErrors)):
            raise ConfigError("errors", errors,
                              "an HMC5883LErrors, or None (always None with ideal=True)")
        check_rng(rng)
        rng = rng if rng is not None else np.random.default_rng(0)
        # separate streams: the part's errors, and the per-measurement noise
        error_rng, noise_rng = rng.spawn(2)
        super().__init__(clock, rng=noise_rng, name=name, misuse=misuse)
        self.ideal = bool(ideal)
        if ideal:
            errors = HMC5883LErrors.ideal()
        elif errors is None:
            errors = HMC5883LErrors.draw(error_rng)
        self.errors: HMC5883LErrors = errors
        self.pointer_rule = pointer_rule
        self.continuous_start = continuous_start
        self.mr_after_single = mr_after_single
        self.power_on_ns = power_on_ns
        self._wrap = pointer_rule == "wrap"
        self._i2c_ready_ns = power_on_ns + ds.I2C_READY_NS
        self._analog_ready_ns = power_on_ns + ds.ANALOG_READY_NS
        self._drdy: Pin | None = None
        self._pin_event: Event | None = None
        # LOCK / RDY (§2.5)
        self._read_set = 0
        self._mr_lock = False
        self._rdy = False
        self._in_block = False
        self._released_in_block = False
        # measurement schedule: next window start (continuous index k or one single shot)
        self._continuous = False
        self._anchor_ns = NEVER
        self._period_ns = 0
        self._k = 0
        self._next_window_ns = NEVER
        # the update window in progress: its end, its result, whether it ends a single shot
        self._commit_ns = NEVER
        self._pending: bytes | None = None
        self._window_ends_single = False
        self._gain_code = self.regs.values[ds.CRB] >> 5
        self.measurements = 0
        self.dropped = 0
        # power-on: MR = single, one measurement once the analog side is ready (§3.4); a
        # part powered earlier catches up on its first access, with its input connected by then
        self._synced_ns = power_on_ns
        self._start_single(power_on_ns)

    # -- identity -------------------------------------------------------------------------------
    @classmethod
    def addresses(cls) -> tuple[int, ...]:
        """The IIC address(es) the part can answer at: 0x1E only (§0)."""
        return (ds.ADDRESS,)

    @property
    def i2c_address(self) -> int:
        return ds.ADDRESS

    def i2c_port(self) -> I2CRegisterPort:
        """The IIC front end, to attach at :attr:`i2c_address`."""
        return I2CRegisterPort(self, ds.ADDRESS)

    def describe(self) -> dict:
        """What this instance is (JSON-able): part, options, drawn errors."""
        return {
            "part": self.part,
            "name": self.name,
            "address": ds.ADDRESS,
            "ideal": self.ideal,
            "pointer_rule": self.pointer_rule,
            "continuous_start": self.continuous_start,
            "mr_after_single": self.mr_after_single,
            "power_on_ns": self.power_on_ns,
            "temperature_c": self.temperature_c,
            "errors": self.errors.as_dict(),
        }

    def channels(self) -> tuple[ChannelSpec, ...]:
        gain = ds.GAINS_LSB_PER_GAUSS[self.regs.values[ds.CRB] >> 5]
        return tuple(ChannelSpec(f"magnetic_field_{axis}", "magnetic_field", "gauss",
                                 ds.ADC_MIN / gain, ds.ADC_MAX / gain, 1.0 / gain)
                     for axis in "xyz")

    # -- pins -----------------------------------------------------------------------------------
    def connect_pin(self, name: str, pin: Pin) -> None:
        """Wire the DRDY output (open, pulled high internally: idle high, §1.4)."""
        check_choice("name", name, PINS)
        if not isinstance(pin, Pin):
            raise ConfigError("pin", pin, "an emulator.gpio.Pin")
        self.sync()
        self._drdy = pin
        pin.set_refresh(self.sync)
        pin.drive(0 if self._pending is not None else 1)
        self._arm_pin()

    def _arm_pin(self) -> None:
        """Keep one clock event at the next DRDY change while someone listens for edges."""
        pin = self._drdy
        if pin is None or not pin.has_listeners:
            return
        due = min(self._next_window_ns, self._commit_ns)
        event = self._pin_event
        if event is not None and not event.cancelled:
            if event.time_ns == due:
                return
            event.cancel()
        self._pin_event = None if due == NEVER else self.clock.schedule_at(due, self._pin_due)

    def _pin_due(self) -> None:
        self._pin_event = None
        self.sync()  # drives the edge and arms the next one

    def sync(self) -> None:
        """Bring the state up to now; keep the DRDY edge event armed if someone listens."""
        SensorChip.sync(self)
        pin = self._drdy
        if pin is not None and pin.has_listeners:  # what _arm_pin asks first
            self._arm_pin()

    # -- IIC ------------------------------------------------------------------------------------
    def i2c_acknowledges(self) -> bool:
        if self.clock.now_ns < self._i2c_ready_ns:
            self.report(f"addressed {(self.clock.now_ns - self.power_on_ns) / 1000:.0f} us after "
                        f"power-on; the part answers IIC from {ds.I2C_READY_NS // 1000} us "
                        "(§3.3): NACK")
            return False
        return self.responding

    def next_address(self, addr: int, increment: bool) -> int:
        """Pointer after an access to ``addr`` (§1.3)."""
        if self._wrap:
            return 3 if addr == ds.SR else 0 if addr >= ds.IRC else addr + 1
        return (addr + 1) & 0xFF

    def read_block(self, addr: int, length: int, increment: bool) -> tuple[bytes, int]:
        self.sync()  # which arms the DRDY event as well
        if addr == ds.DATA_FIRST and length == 6:
            # the six data bytes at once: a complete read (§2.5)
            self._read_set = 0
            self._mr_lock = False
            self._rdy = False
            return bytes(self.regs.values[3:9]), ds.SR
        if length == 1 and addr <= ds.IRC:  # one valid register: the loop below, whose block
            # flags matter only between the bytes of one read
            if ds.DATA_FIRST <= addr <= ds.DATA_LAST:  # what regs.read's data hooks do
                # (next_address of a data register is the next one under either pointer rule)
                return ONE_BYTE[self._read_data_byte(addr)], addr + 1
            return ONE_BYTE[self.regs.read(addr)], self.next_address(addr, increment)
        out = bytearray(length)
        read = self.regs.read
        invalid = []
        self._in_block = True
        for i in range(length):
            if addr > ds.IRC:
                invalid.append(addr)
            out[i] = read(addr)
            addr = self.next_address(addr, increment)
        self._in_block = self._released_in_block = False
        if invalid:
            self.report(f"read of invalid address(es) {_hex_list(invalid)} returns 0x00 (§2)")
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
        read_data = self._read_data_byte
        first, last = ds.DATA_FIRST, ds.DATA_LAST
        for (register, increment), (_, read_ns) in zip(registers, instants, strict=True):
            now = clock.now_ns = start_ns + read_ns
            if first <= register <= last:
                if now < self._quiet_until_ns and self.time_filter is None:
                    self._synced_ns = now  # what sync does for a span that changes nothing
                    pin = self._drdy
                    if pin is not None and pin.has_listeners:
                        self._arm_pin()
                else:
                    self.sync()
                out.append(read_data(register))
            else:
                out += self.read_single(register, increment)[0]
            if clock.horizon_ns <= horizon_ns:
                break
        return bytes(out), self.next_address(register, increment)

    def write_block(self, addr: int, data: bytes, increment: bool) -> tuple[int, int]:
        self.sync()
        for value in data:
            if addr <= ds.MR:
                undefined = value & ~self.register_map.by_addr[addr].mask & 0xFF
                if undefined:
                    self.report(f"write 0x{value:02X} to {self.register_map.by_addr[addr].name}: "
                                f"undefined bits 0x{undefined:02X} ignored (§2)")
            self.regs.write(addr, value)
            addr = self.next_address(addr, increment)
        return len(data), addr

    # -- register side effects ------------------------------------------------------------------
    def _read_data_byte(self, addr: int) -> int:
        """A data byte read: mark it; the sixth distinct byte releases LOCK and clears RDY.

        Bytes read later in the same transaction as the completing byte do not start a new
        set: a burst that covers all six bytes always leaves the data released."""
        if not self._released_in_block:
            read_set = self._read_set | _DATA_BIT[addr]
            if read_set == _ALL_DATA:
                read_set = 0
                self._mr_lock = False
                self._rdy = False
                self._released_in_block = self._in_block
            self._read_set = read_set
        return self.regs.values[addr]

    on_read_dxra = partialmethod(_read_data_byte, 0x03)
    on_read_dxrb = partialmethod(_read_data_byte, 0x04)
    on_read_dzra = partialmethod(_read_data_byte, 0x05)
    on_read_dzrb = partialmethod(_read_data_byte, 0x06)
    on_read_dyra = partialmethod(_read_data_byte, 0x07)
    on_read_dyrb = partialmethod(_read_data_byte, 0x08)

    def on_read_mr(self) -> int:
        self._mr_lock = True  # Rev E: reading MR locks the data (§2.5, §6 item 3)
        return self.regs.values[ds.MR]

    def on_read_sr(self) -> int:
        return self.status

    def on_write_cra(self, old: int, new: int) -> None:
        self._release_lock()
        if (new >> 2) & 7 == ds.RESERVED_RATE_CODE:
            self.report("CRA DO = 111 is reserved on the HMC5883L: continuous mode gives no "
                        "results (§2.1)")
        if new & 3 == ds.MS_RESERVED:
            self.report("CRA MS = 11 is reserved on the HMC5883L: measuring as normal (§2.1)")
        if self._continuous:
            self._start_continuous(self.clock.now_ns)
        self._arm_pin()

    def on_write_mr(self, old: int, new: int) -> None:
        self._release_lock()
        self._window_ends_single = False
        mode = new & 3
        if mode == ds.MD_CONTINUOUS:
            self._start_continuous(self.clock.now_ns)
        elif mode == ds.MD_SINGLE:
            self._start_single(self.clock.now_ns)
        else:
            self._stop()
        self._arm_pin()

    def _release_lock(self) -> None:
        self._read_set = 0
        self._mr_lock = False

    @property
    def locked(self) -> bool:
        """LOCK (§2.5): some but not all data bytes read, or MR read, since the last release."""
        return self._mr_lock or self._read_set != 0

    @property
    def status(self) -> int:
        """SR as read now: LOCK << 1 | RDY, other bits 0 (§2.5)."""
        return (2 if self._mr_lock or self._read_set else 0) | (1 if self._rdy else 0)

    # -- the measurement schedule ---------------------------------------------------------------
    def _start_continuous(self, t_ns: int) -> None:
        self._quiet_until_ns = 0  # the next window may now come earlier
        start = max(t_ns, self._analog_ready_ns)
        rate_code = (self.regs.values[ds.CRA] >> 2) & 7
        self._continuous = True
        self._k = 0
        if rate_code == ds.RESERVED_RATE_CODE:
            self._anchor_ns = self._next_window_ns = NEVER
            return
        period = PERIODS_NS[rate_code]
        first = 2 * period if self.continuous_start == "two-periods" else ds.MEASUREMENT_NS
        self._period_ns = period
        self._anchor_ns = start + first - ds.UPDATE_WINDOW_NS
        self._next_window_ns = self._anchor_ns

    def _start_single(self, t_ns: int) -> None:
        self._quiet_until_ns = 0
        self._continuous = False
        start = max(t_ns, self._analog_ready_ns)
        self._next_window_ns = start + ds.MEASUREMENT_NS - ds.UPDATE_WINDOW_NS

    def _stop(self) -> None:
        self._continuous = False
        self._next_window_ns = NEVER

    def _advance(self, t0_ns: int, t1_ns: int) -> None:
        if t1_ns < self._next_window_ns and t1_ns < self._commit_ns:
            self._quiet_until_ns = min(self._next_window_ns, self._commit_ns)
            return
        while True:
            window, commit = self._next_window_ns, self._commit_ns
            if commit <= window:
                if commit > t1_ns:
                    break
                self._commit(commit)
            else:
                if window > t1_ns:
                    break
                if self._continuous:
                    self._skip_unobservable(t1_ns)
                self._begin_window(self._next_window_ns)
        self._arm_pin()
        self._quiet_until_ns = min(self._next_window_ns, self._commit_ns)

    def _drop_samples(self, t0_ns: int, t1_ns: int) -> None:
        """No measurement completes in (t0, t1]: windows due are skipped, a result being
        written is lost, a single measurement ends without data (MD goes idle as usual)."""
        if self._commit_ns <= t1_ns:
            self._commit_ns = NEVER
            self._pending = None
            if self._drdy is not None:
                self._drdy.drive(1)
        if self._next_window_ns <= t1_ns:
            if self._continuous:
                self._k = (t1_ns - self._anchor_ns) // self._period_ns + 1
                self._next_window_ns = self._anchor_ns + self._k * self._period_ns
            else:
                self._next_window_ns = NEVER
                self._window_ends_single = True
        if self._window_ends_single and self._commit_ns == NEVER:
            self._window_ends_single = False
            values = self.regs.values
            values[ds.MR] = (values[ds.MR] & 0x80) | self.mr_after_single
        self._arm_pin()

    def _skip_unobservable(self, t1_ns: int) -> None:
        """Jump over continuous results that later ones overwrite before anyone can look.

        Nothing is read during an advance, so only the last two windows up to ``t1`` can be
        seen (the last one may still be open, showing the one before); the skipped ones only
        move the gain pipeline on (§2.2)."""
        last = (t1_ns - self._anchor_ns) // self._period_ns
        if last - self._k >= 2:
            skipped = last - 1 - self._k
            self.measurements += skipped
            if self.locked:
                self.dropped += skipped
            self._k = last - 1
            self._next_window_ns = self._anchor_ns + self._k * self._period_ns
            self._gain_code = self.regs.values[ds.CRB] >> 5

    def _begin_window(self, t_ns: int) -> None:
        """A measurement is done at ``t_ns``: its result goes into the registers for 250 us."""
        values = self.regs.values
        gain_code = self._gain_code
        self._gain_code = values[ds.CRB] >> 5  # the next measurement uses today's CRB (§2.2)
        if self._continuous:
            self._k += 1
            self._next_window_ns = self._anchor_ns + self._k * self._period_ns
        else:
            self._next_window_ns = NEVER
            self._window_ends_single = True
        self._commit_ns = t_ns + ds.UPDATE_WINDOW_NS
        self.measurements += 1
        if self.locked:
            self.dropped += 1
            self._pending = None
            return
        cra = values[ds.CRA]
        normals = self.noise.next3() if self.errors.noisy else (0.0, 0.0, 0.0)
        x, y, z = convert(self._input.at(t_ns), gain_code, (cra >> 5) & 3, cra & 3, self.errors,
                          self.temperature_c, normals)
        self._pending = bytes((x >> 8 & 0xFF, x & 0xFF, z >> 8 & 0xFF, z & 0xFF,
                               y >> 8 & 0xFF, y & 0xFF))
        self._rdy = False
        if self._drdy is not None:
            self._drdy.drive(0)

    def _commit(self, t_ns: int) -> None:
        """End of the update window: commit (unless locked meanwhile), RDY, DRDY high."""
        self._commit_ns = NEVER
        pending = self._pending
        self._pending = None
        if pending is not None:
            if self.locked:
                self.dropped += 1
            else:
                self.regs.values[3:9] = pending
                self._rdy = True
        if self._window_ends_single:
            # single measurement done: MD goes to idle (§2.3, §6 item 4)
            self._window_ends_single = False
            values = self.regs.values
            values[ds.MR] = (values[ds.MR] & 0x80) | self.mr_after_single
        if pending is not None and self._drdy is not None:
            self._drdy.drive(1)

    # -- state for tests and reports ------------------------------------------------------------
    @property
    def mode(self) -> str:
        """'continuous', 'single' (a shot under way) or 'idle'."""
        self.sync()
        if self._continuous:
            return "continuous"
        return "single" if self._next_window_ns != NEVER or self._window_ends_single else "idle"

    @property
    def gain_lsb_per_gauss(self) -> int:
        """The gain the next measurement will use (§2.2's one-measurement pipeline)."""
        self.sync()
        return ds.GAINS_LSB_PER_GAUSS[self._gain_code]

    def next_result_ns(self) -> int | None:
        """When the next result will be ready (RDY set), or None if none is scheduled."""
        self.sync()
        if self._commit_ns != NEVER:
            return self._commit_ns
        if self._next_window_ns != NEVER:
            return self._next_window_ns + ds.UPDATE_WINDOW_NS
        return None


def _hex_list(addresses: list[int]) -> str:
    if len(addresses) > 3:
        return f"0x{addresses[0]:02X}..0x{addresses[-1]:02X}"
    return ", ".join(f"0x{a:02X}" for a in addresses)

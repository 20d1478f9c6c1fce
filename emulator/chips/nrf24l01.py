"""The nRF24L01+ / nRF24L01 2.4 GHz transceiver: registers, FIFOs, the radio state machine and
Enhanced ShockBurst, over virtual time (reference: /work/shared/datasheets/nrf24l01.md).

The radio is event driven: a CE edge, a payload upload or a CONFIG write starts a sequence, and
the chip schedules clock events for the moments where it has to decide something (end of
settling, end of its packet on air, the auto-retransmit delay, the start of an ACK). Packets go
into a :class:`emulator.radio.air.Medium` as the real bits after the preamble, and come back
through :meth:`NRF24L01.on_air` at their end with whatever errors the medium put in; this chip
then applies the receiver's own rules: channel, data rate, RX since before the packet began,
address of an enabled pipe, frame format, payload width, CRC over the received bits, RX FIFO
space, PID/CRC duplicate detection, and acknowledges through the medium as well.

Timeline of one acknowledged packet (§3.3, §4.5, §9 #21), t = 0 at the CE rising edge:
TX settling 130 us; the packet on air for T_OA; RX settling 130 us; the ACK window (250 us,
500 us at 250 kbps) in which the ACK's address must arrive; the ACK must end before the
auto-retransmit delay ARD (counted from the end of the packet) runs out, else it is abandoned;
at ARD the chip retransmits (130 us settling first) or, after ARC retransmissions, raises MAX_RT.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..clock import Event, VirtualClock
from ..errors import ConfigError, MisuseLog, check_choice
from ..gpio import Pin
from ..radio import esb
from ..radio.air import AirPacket, Medium
from . import nrf24l01_regs as r
from .base import RegisterChip, check_rng
from .nrf24l01_regs import CONFIG, FIFO_DEPTH, FIFO_STATUS, STATUS, STATUS_FLAGS
from .nrf24l01_spi import NRF24L01Port

US = 1000
T_STBY2A_NS = 130 * US          # standby -> TX/RX settling, and every TX<->RX turnaround (§3.3)
T_HCE_NS = 10 * US              # minimum CE high time that starts a transmission (§3.3)
ARD_STEP_NS = 250 * US          # ARD = (SETUP_RETR[7:4] + 1) * 250 us (§2.6)
ACK_WINDOW_NS = 250 * US        # PTX waits this long for the ACK's address (§3.3)
ACK_WINDOW_250K_NS = 500 * US   # ... at 250 kbps on the + ([PS+], §9 #7)
TPD2STBY_CRYSTAL_NS = 1500 * US  # power down -> standby, crystal Ls < 30 mH (§3.3, §9 #6)
TPD2STBY_EXTERNAL_NS = 150 * US  # ... with an external clock
CRYSTAL_LS_REF_MH = 30.0        # Tpd2stby grows with the crystal's Ls: 1.5 ms per 30 mH (§3.3)
RPD_THRESHOLD_DBM = -64.0       # RPD: in-channel power above -64 dBm (§2.11)
RPD_AGC_NS = 40 * US            # RPD valid 130 us + 40 us after entering RX (§3.3)
RPD_MIN_NS = 40 * US            # ... for a signal present at least 40 us
CD_MIN_NS = 128 * US            # original part's carrier detect: signal present >= 128 us
CARRIER_CHUNK_NS = 1000 * US    # CONT_WAVE carrier goes on air in pieces of this length
MAX_PAYLOAD = esb.MAX_PAYLOAD
TX_POWER_DBM = (-18.0, -12.0, -6.0, 0.0)        # RF_PWR 00..11 (§2.8)
TX_POWER_TOLERANCE_DB = 4.0                      # output power accuracy (§5)
SENSITIVITY_DBM = {250_000: -94.0, 1_000_000: -85.0, 2_000_000: -82.0}  # 0.1 % BER (§5)
LNA_LOW_CURRENT_PENALTY_DB = 1.5                 # original part, LNA_HCURR = 0 (§2.8)
SPI_MAX_HZ = {"nrf24l01+": 10_000_000, "nrf24l01": 8_000_000}  # SCK max at 5 pF (§1.2)
VARIANTS = ("nrf24l01+", "nrf24l01")
OSCILLATORS = ("crystal", "external")
_NEVER = 1 << 62


def _fifo_status(reuse: bool, tx: int, rx: int) -> int:
    """FIFO_STATUS for a TX FIFO of ``tx`` and an RX FIFO of ``rx`` entries (§2.13)."""
    return ((r.TX_REUSE if reuse else 0) | (r.FIFO_TX_FULL if tx >= r.FIFO_DEPTH else 0)
            | (0 if tx else r.TX_EMPTY) | (r.RX_FULL if rx >= r.FIFO_DEPTH else 0)
            | (0 if rx else r.RX_EMPTY))


_FIFO_STATUS = tuple(tuple(tuple(_fifo_status(reuse, tx, rx) for rx in range(r.FIFO_DEPTH + 1))
                           for tx in range(r.FIFO_DEPTH + 1)) for reuse in (False, True))
_RX_P_NO_EMPTY = r.RX_P_NO_EMPTY << 1
_PCF_MASK = (1 << esb.PCF_BITS) - 1
_OFF, _STARTUP, _STANDBY_I, _STANDBY_II, _PTX, _PRX, _CARRIER = range(7)
_ACTIVE = (_PTX, _PRX, _CARRIER)
# the packets of every transmission are built from their fields' tuple in C (the named tuple's
# own constructor is a Python function); all nine fields are given
_new_tuple = tuple.__new__


@dataclass(frozen=True)
class RadioErrors:
    """This instance's deviation from nominal, drawn once within the datasheet's tolerances."""

    tx_power_offset_db: float = 0.0


@dataclass
class RadioStats:
    """What this radio did, for reports and loss statistics."""

    packets_sent: int = 0
    retransmits: int = 0
    max_rt: int = 0
    acks_received: int = 0
    acks_sent: int = 0
    received: int = 0
    duplicates: int = 0
    crc_failures: int = 0
    rx_fifo_full_drops: int = 0


class TxEntry:
    """One TX FIFO slot: payload, NO_ACK flag, target pipe (ACK payloads) and PID once sent."""

    __slots__ = ("no_ack", "payload", "pid", "pipe")

    def __init__(self, payload: bytes, no_ack: bool = False, pipe: int | None = None) -> None:
        self.payload = payload
        self.no_ack = no_ack
        self.pipe = pipe
        self.pid: int | None = None

    def __repr__(self) -> str:
        return f"<TxEntry {self.payload.hex()} no_ack={self.no_ack} pipe={self.pipe}>"


class _Settings:
    """The radio settings the registers imply, derived once per register change."""

    __slots__ = ("ack_dpl", "ack_window_ns", "arc", "ard_ns", "aw", "bit_ns", "channel",
                 "crc_bytes", "dpl", "en_aa", "en_ack_pay", "en_dyn_ack", "features",
                 "pipe_address", "pipe_of", "rate", "rx_pw", "tx_address", "tx_dpl", "tx_esb",
                 "tx_frame", "tx_power_dbm")


class NRF24L01(RegisterChip):
    """One nRF24L01+ (default) or original nRF24L01 on an SPI bus, CE and IRQ lines and a medium.

    Wiring: ``bus.attach(cs, radio.port, mode=0)``, ``radio.connect_pin("CE", pin)`` (driven by
    the MCU) and ``radio.connect_pin("IRQ", pin)`` (driven by the chip, active low).
    """

    def __init__(self, clock: VirtualClock, medium: Medium, *, variant: str = "nrf24l01+",
                 name: str | None = None, misuse: MisuseLog | None = None,
                 rng: np.random.Generator | None = None, oscillator: str = "crystal",
                 crystal_ls_mh: float = CRYSTAL_LS_REF_MH) -> None:
        check_choice("variant", variant, VARIANTS)
        check_choice("oscillator", oscillator, OSCILLATORS)
        ls_ok = (isinstance(crystal_ls_mh, int | float) and not isinstance(crystal_ls_mh, bool)
                 and 0 < crystal_ls_mh <= 90)
        if not ls_ok:
            raise ConfigError("crystal_ls_mh", crystal_ls_mh,
                              "a crystal motional inductance above 0 and up to 90 mH")
        check_rng(rng)
        self.variant = variant
        self.plus = variant == "nrf24l01+"
        self.register_map = r.PLUS_MAP if self.plus else r.ORIGINAL_MAP
        self.part = self.register_map.chip
        super().__init__(clock, name=name, misuse=misuse)
        self.medium = medium
        self.spi_max_hz = SPI_MAX_HZ[variant]
        self.oscillator = oscillator
        self.crystal_ls_mh = float(crystal_ls_mh)
        self.tpd2stby_ns = self._startup_time_ns()
        offset = 0.0 if rng is None else float(rng.uniform(-TX_POWER_TOLERANCE_DB,
                                                            TX_POWER_TOLERANCE_DB))
        self.errors = RadioErrors(offset)
        self.stats = RadioStats()
        self._values = self.regs.values
        self._phase = _OFF
        self._timer: Event | None = None
        self._ce = 0
        self._ce_rise_ns = 0
        self._irq_pin: Pin | None = None
        self._irq_level = 1
        self._tx_fifo: list[TxEntry] = []
        self._rx_fifo: list[tuple[int, bytes]] = []
        self._reuse = False
        self._last_sent: TxEntry | None = None
        self._next_pid = 0
        self._tx_blocked = False
        self._activated = False
        self._settings: _Settings | None = None
        # PTX transaction
        self._tx_entry: TxEntry | None = None
        self._tx_pulse_rise_ns: int | None = None
        self._air_start_ns = 0
        self._air_end_ns = 0
        self._awaiting_ack = False
        self._listen_start_ns = 0
        self._listen_end_ns = 0
        self._on_air: AirPacket | None = None
        self._cuts: dict[int, tuple[AirPacket, int]] = {}
        # PRX
        self._rx_since_ns = _NEVER
        self._rx_busy_until_ns = 0
        self._ack_start_ns = 0
        self._ack_end_ns = 0  # an ACK is under way (turnaround or on air) while now < this
        self._last_rx: list[tuple[int, int] | None] = [None] * r.PIPES
        self._ack_sent: list[TxEntry | None] = [None] * r.PIPES
        self.port = NRF24L01Port(self)
        medium.attach(self)

    def _startup_time_ns(self) -> int:
        if self.oscillator == "external":
            return TPD2STBY_EXTERNAL_NS
        if not self.plus:
            return TPD2STBY_CRYSTAL_NS
        return round(TPD2STBY_CRYSTAL_NS * max(1.0, self.crystal_ls_mh / CRYSTAL_LS_REF_MH))

    # -- wiring -----------------------------------------------------------------------------------
    def connect_pin(self, name: str, pin: Pin) -> None:
        """Wire ``CE`` (an MCU output the chip listens to) or ``IRQ`` (driven by the chip)."""
        check_choice("name", name, ("CE", "IRQ"))
        if not isinstance(pin, Pin):
            raise ConfigError("pin", pin, "an emulator.gpio.Pin")
        if name == "CE":
            pin.on_edge(self._on_ce, "both")
            self._ce = pin.value
        else:
            self._irq_pin = pin
            pin.drive(self._irq_level)

    # -- what the outside may look at -------------------------------------------------------------
    @property
    def mode(self) -> str:
        """The radio state now: power_down, startup, standby_i, standby_ii, tx_settling, tx,
        rx_settling or rx (§3.1)."""
        now = self.clock.now_ns
        phase = self._phase
        if phase == _OFF:
            return "power_down"
        if phase == _STARTUP:
            return "startup"
        if phase == _STANDBY_I:
            return "standby_i"
        if phase == _STANDBY_II:
            return "standby_ii"
        if phase == _CARRIER:
            return "tx_settling" if now < self._air_start_ns else "tx"
        if phase == _PTX:
            if now < self._air_start_ns:
                return "tx_settling"
            if now < self._air_end_ns:
                return "tx"
            if now < self._listen_start_ns:
                return "rx_settling"
            return "rx" if now < self._listen_end_ns else "standby_ii"
        if now < self._ack_end_ns:
            return "tx_settling" if now < self._ack_start_ns else "tx"
        return "rx_settling" if now < self._rx_since_ns else "rx"

    @property
    def rf_channel(self) -> int:
        return self._config().channel

    @property
    def data_rate_bps(self) -> int:
        return self._config().rate

    @property
    def tx_power_dbm(self) -> float:
        return self._config().tx_power_dbm

    @property
    def sensitivity_dbm(self) -> float:
        """Input level for 0.1 % BER at the configured rate (§5), for a channel model."""
        level = SENSITIVITY_DBM[self._config().rate]
        if not self.plus and not self._values[r.RF_SETUP] & r.LNA_HCURR:
            level += LNA_LOW_CURRENT_PENALTY_DB
        return level

    @property
    def tx_fifo_level(self) -> int:
        return len(self._tx_fifo)

    @property
    def rx_fifo_level(self) -> int:
        return len(self._rx_fifo)

    @property
    def irq_level(self) -> int:
        return self._irq_level

    def describe(self) -> dict:
        cfg = self._config()
        return {
            "part": self.part, "name": self.name, "variant": self.variant,
            "oscillator": self.oscillator, "tpd2stby_us": self.tpd2stby_ns / US,
            "errors": asdict(self.errors), "mode": self.mode, "rf_channel": cfg.channel,
            "data_rate_bps": cfg.rate, "tx_power_dbm": cfg.tx_power_dbm,
            "address_bytes": cfg.aw, "crc_bytes": cfg.crc_bytes, "stats": asdict(self.stats),
        }

    # -- registers --------------------------------------------------------------------------------
    def register_bytes(self, addr: int) -> bytes:
        """What R_REGISTER shifts out for ``addr``, LSByte first."""
        reg = self.register_map.by_addr[addr]
        if reg is None:
            return b"\x00"
        return self.regs.read(addr).to_bytes(reg.width, "little")

    def write_register_bytes(self, addr: int, offset: int, data: bytes) -> None:
        """W_REGISTER data bytes ``offset``.. of one frame (LSByte first)."""
        if addr == STATUS and offset == 0 and len(data) == 1 and not data[0] & 0x80:
            self._values[STATUS] &= ~(data[0] & STATUS_FLAGS)  # the W1C flags (§2.9)
            self._refresh()
            return
        reg = self.register_map.by_addr[addr]
        width = reg.width if reg is not None else 1
        if offset >= width:
            self.report(f"W_REGISTER 0x{addr:02X}: {len(data)} data byte(s) beyond its "
                        f"{width}-byte width ignored")
            return
        if offset + len(data) > width:
            self.report(f"W_REGISTER 0x{addr:02X}: data beyond its {width}-byte width ignored")
            data = data[:width - offset]
        if self._phase in _ACTIVE and addr != r.STATUS:
            self.report(f"W_REGISTER {reg.name if reg else hex(addr)} while in {self.mode} "
                        "(the reference allows register writes in power down and standby only; "
                        "the write is applied)")
        if addr != r.STATUS:
            self._settings = None
        if reg is None or width == 1:
            value = data[0]
            if reg is not None:
                self._check_write(reg.addr, value, reg.mask)
            self.regs.write(addr, value)
            return
        shift = 8 * offset
        field = ((1 << 8 * len(data)) - 1) << shift
        old = self._values[addr]
        self.regs.write(addr, (old & ~field) | int.from_bytes(data, "little") << shift)

    def _check_write(self, addr: int, value: int, mask: int) -> None:
        reserved = r.RESERVED_BITS.get(addr, ~mask & 0xFF if mask else 0)
        if value & reserved:
            self.report(f"write 0x{value:02X} to {self.register_map.by_addr[addr].name} sets "
                        f"reserved bits 0x{value & reserved:02X} (kept 0)")
        if r.RX_PW_P0 <= addr < r.RX_PW_P0 + r.PIPES and value & 0x3F > MAX_PAYLOAD:
            self.report(f"RX_PW_P{addr - r.RX_PW_P0} = {value & 0x3F} is beyond 32 bytes "
                        "(the pipe uses 32)")

    def on_write_config(self, old: int, new: int) -> None:
        if (old ^ new) & r.PWR_UP:
            if new & r.PWR_UP:
                self._power_up()
            else:
                self._power_down()
        elif (old ^ new) & r.PRIM_RX and self._phase in (_STANDBY_I, _STANDBY_II):
            self._leave_standby()
        self._refresh()

    def on_write_status(self, old: int, new: int) -> None:
        self._refresh()

    def on_write_rf_ch(self, old: int, new: int) -> None:
        self._values[r.OBSERVE_TX] &= 0x0F  # any RF_CH write resets PLOS_CNT (§2.7)
        if new > 125:
            self.report(f"RF_CH = {new}: {2400 + new} MHz is above the 2525 MHz band edge")

    def on_write_setup_aw(self, old: int, new: int) -> None:
        if new == 0:
            self.report("SETUP_AW = 00 is illegal per the reference; it gives 2-byte addresses")

    def on_write_rf_setup(self, old: int, new: int) -> None:
        if self.plus:
            if new & r.RF_DR_LOW and new & r.RF_DR_HIGH:
                self.report("RF_SETUP: RF_DR_LOW and RF_DR_HIGH both set is reserved; "
                            "RF_DR_LOW wins (250 kbps)")
            if self._phase == _CARRIER and not new & r.CONT_WAVE:
                self._stop_carrier()
            elif self._phase == _STANDBY_II and new & r.CONT_WAVE:
                self._leave_standby()
        elif new & r.RF_DR_LOW:
            self.report("RF_SETUP: 250 kbps requested on an nRF24L01 (not +): the part has "
                        "no 250 kbps and runs at the rate of RF_DR")

    def on_read_dynpd(self) -> int:
        return self._values[r.DYNPD] if self._features_open() else 0

    def on_read_feature(self) -> int:
        return self._values[r.FEATURE] if self._features_open() else 0

    def on_write_dynpd(self, old: int, new: int) -> None:
        self._locked_write(r.DYNPD, old)

    def on_write_feature(self, old: int, new: int) -> None:
        self._locked_write(r.FEATURE, old)

    def _locked_write(self, addr: int, old: int) -> None:
        if not self._features_open():
            self._values[addr] = old
            self.report(f"write to {self.register_map.by_addr[addr].name} ignored: the "
                        "nRF24L01 needs ACTIVATE (0x50, 0x73) first")

    def _features_open(self) -> bool:
        return self.plus or self._activated

    def activate(self, key: int) -> None:
        """ACTIVATE's data byte (§1.4): 0x73 toggles the original part's extra features."""
        if self.plus:
            return
        if key != r.ACTIVATE_KEY:
            self.report(f"ACTIVATE with 0x{key:02X} instead of 0x73 does nothing")
            return
        if self._phase in _ACTIVE:
            self.report(f"ACTIVATE in {self.mode} ignored: power down or standby only")
            return
        self._activated = not self._activated
        self._settings = None

    def _config(self) -> _Settings:
        """The settings the registers imply: kept in ``_settings`` until a register write
        clears it (the per-packet paths take ``self._settings or self._config()``, the same
        object without a call while it is kept)."""
        s = self._settings
        if s is not None:
            return s
        v = self._values
        s = _Settings()
        s.aw = (v[r.SETUP_AW] & 3) + 2  # 01 -> 3 ... 11 -> 5; 00 -> 2 bytes (§2.5, §9 #13)
        s.en_aa = v[r.EN_AA]
        crc_on = v[r.CONFIG] & r.EN_CRC or s.en_aa  # forced on by any EN_AA bit (§2.2)
        s.crc_bytes = (2 if v[r.CONFIG] & r.CRCO else 1) if crc_on else 0
        rf = v[r.RF_SETUP]
        if self.plus:
            s.rate = (250_000 if rf & r.RF_DR_LOW
                      else 2_000_000 if rf & r.RF_DR_HIGH else 1_000_000)
        else:
            s.rate = 2_000_000 if rf & r.RF_DR_HIGH else 1_000_000
        s.bit_ns = esb.bit_time_ns(s.rate)
        s.channel = v[r.RF_CH]
        s.tx_power_dbm = TX_POWER_DBM[(rf & r.RF_PWR) >> 1] + self.errors.tx_power_offset_db
        features = v[r.FEATURE] if self._features_open() else 0
        dynpd = v[r.DYNPD] if self._features_open() else 0
        s.features = features
        s.dpl = dynpd & s.en_aa if features & r.EN_DPL else 0  # DPL needs ENAA_Pn (§4.8)
        s.en_ack_pay = bool(features & r.EN_ACK_PAY)
        s.en_dyn_ack = bool(features & r.EN_DYN_ACK)
        s.rx_pw = [min(v[r.RX_PW_P0 + p] & 0x3F, MAX_PAYLOAD) for p in range(r.PIPES)]
        mask = (1 << 8 * s.aw) - 1
        p1 = v[r.RX_ADDR_P1]
        s.pipe_address = [v[r.RX_ADDR_P0] & mask, p1 & mask]
        s.pipe_address += [((p1 & ~0xFF) | v[r.RX_ADDR_P2 + p - 2]) & mask
                           for p in range(2, r.PIPES)]
        s.pipe_of = {}
        enabled = v[r.EN_RXADDR]
        for pipe in range(r.PIPES - 1, -1, -1):
            if enabled >> pipe & 1:
                s.pipe_of[s.pipe_address[pipe]] = pipe
        s.tx_address = v[r.TX_ADDR] & mask
        s.tx_esb = bool(s.en_aa & 1)  # a PTX sends ESB frames when ENAA_P0 = 1 (§4.2)
        # ShockBurst frames (§4.2) are the address, payload and CRC bytes joined: the framer
        # of this address, width and CRC length
        s.tx_frame = None if s.tx_esb else esb.shockburst_framer(s.tx_address, s.aw,
                                                                 s.crc_bytes)
        s.tx_dpl = bool(features & r.EN_DPL and dynpd & 1)
        s.ack_dpl = bool(s.dpl & 1)
        retr = v[r.SETUP_RETR]
        s.ard_ns = ((retr >> 4) + 1) * ARD_STEP_NS
        s.arc = retr & 0x0F
        s.ack_window_ns = ACK_WINDOW_250K_NS if s.rate == 250_000 else ACK_WINDOW_NS
        self._settings = s
        return s

    # -- STATUS, FIFO_STATUS and the IRQ pin ------------------------------------------------------
    def _refresh(self, raised: int = 0) -> None:
        """STATUS, FIFO_STATUS and the IRQ pin after a change of flags, FIFOs or masks; the
        STATUS flags in ``raised`` are set first (an event of the radio: RX_DR, TX_DS, MAX_RT)."""
        v = self._values
        rx = self._rx_fifo
        tx_level = len(self._tx_fifo)
        flags = (v[STATUS] | raised) & STATUS_FLAGS
        v[STATUS] = flags | (rx[0][0] << 1 if rx else _RX_P_NO_EMPTY) | (tx_level >= FIFO_DEPTH)
        v[FIFO_STATUS] = _FIFO_STATUS[self._reuse][tx_level][len(rx)]
        level = 0 if flags & ~v[CONFIG] else 1  # masks are the same bits in CONFIG (§2.9)
        if level != self._irq_level:
            self._irq_level = level
            if self._irq_pin is not None:
                self._irq_pin.drive(level)

    # -- FIFO commands (called by the SPI front end) ----------------------------------------------
    def rx_head_payload(self) -> bytes:
        if not self._rx_fifo:
            self.report("R_RX_PAYLOAD with the RX FIFO empty reads 0x00")
            return b""
        return self._rx_fifo[0][1]

    def pop_rx_payload(self) -> None:
        if self._rx_fifo:
            del self._rx_fifo[0]
            self._refresh()

    def rx_payload_width(self) -> int:
        if not self._config().features & r.EN_DPL:
            self.report("R_RX_PL_WID without FEATURE.EN_DPL" +
                        ("" if self.plus else " (and ACTIVATE)") + " reads 0x00")
            return 0
        return len(self._rx_fifo[0][1]) if self._rx_fifo else 0

    def load_payload(self, cmd: int, data: bytes) -> None:
        """A payload write ended (CSN rose): W_TX_PAYLOAD, W_TX_PAYLOAD_NOACK or W_ACK_PAYLOAD."""
        if not data:
            self.report(f"payload write 0x{cmd:02X} without data bytes ignored")
            return
        if len(data) > MAX_PAYLOAD:
            self.report(f"payload write 0x{cmd:02X} of {len(data)} bytes: only the first 32 kept")
            data = data[:MAX_PAYLOAD]
        cfg = self._settings or self._config()
        pipe = None
        no_ack = False
        if cmd == r.W_TX_PAYLOAD_NOACK:
            no_ack = True
            if not cfg.en_dyn_ack:
                self.report("W_TX_PAYLOAD_NOACK ignored: FEATURE.EN_DYN_ACK is 0")
                return
        elif cmd != r.W_TX_PAYLOAD:
            pipe = cmd & 7
            if pipe >= r.PIPES:
                self.report(f"W_ACK_PAYLOAD for pipe {pipe} ignored (pipes 0-5)")
                return
            if not cfg.en_ack_pay:
                self.report("W_ACK_PAYLOAD ignored: FEATURE.EN_ACK_PAY is 0")
                return
        if len(self._tx_fifo) >= r.FIFO_DEPTH:
            self.report(f"payload write 0x{cmd:02X} with the TX FIFO full discarded")
            return
        self._tx_fifo.append(TxEntry(data, no_ack, pipe))
        if pipe is None:
            self._reuse = False
        self._refresh()
        if self._phase == _STANDBY_II:
            self._leave_standby()  # CE held high: the upload starts TX when CSN rises (§3.2)

    def flush_tx(self) -> None:
        self._tx_fifo.clear()
        self._reuse = False
        self._last_sent = None
        self._ack_sent = [None] * r.PIPES
        self._refresh()

    def flush_rx(self) -> None:
        self._rx_fifo.clear()
        if self._phase == _PRX and self.clock.now_ns < self._ack_end_ns:
            self.report("FLUSH_RX during an ACK: that ACK does not complete")
            self._abort_ack()
        self._refresh()

    def reuse_tx_payload(self) -> None:
        if self._phase == _PTX:
            self.report("REUSE_TX_PL during a transmission ignored")
            return
        if self._last_sent is None:
            self.report("REUSE_TX_PL with no payload transmitted yet ignored")
            return
        self._reuse = True
        self._refresh()

    # -- power and CE -----------------------------------------------------------------------------
    def _cancel_timer(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def _power_up(self) -> None:
        self._phase = _STARTUP
        self._timer = self.clock.schedule_after(self.tpd2stby_ns, self._startup_done)

    def _startup_done(self) -> None:
        self._timer = None
        self._phase = _STANDBY_I
        self._leave_standby()

    def _power_down(self) -> None:
        """PWR_UP = 0: power down at once from any state (§3.2); registers and FIFOs kept."""
        self._cancel_timer()
        self._cut_transmission()
        self._phase = _OFF
        self._tx_entry = None
        self._awaiting_ack = False
        self._ack_end_ns = 0
        self._rx_since_ns = _NEVER
        self._last_rx = [None] * r.PIPES  # duplicate detection forgets on power down (§4.5)

    def _on_ce(self, pin: Pin, level: int) -> None:
        self._ce = level
        now = self.clock.now_ns
        phase = self._phase
        if level:
            self._ce_rise_ns = now
            if not self._values[r.STATUS] & r.MAX_RT:
                self._tx_blocked = False  # a CE rising edge restarts after MAX_RT (§3.4)
            if phase == _STANDBY_I:
                self._leave_standby(by_ce=True)
            elif phase == _PRX and self._ack_start_ns <= now < self._ack_end_ns:
                self._cancel_timer()  # back high during the ACK: no standby at its end
            return
        if phase == _STANDBY_II:
            self._phase = _STANDBY_I
        elif phase == _PRX:
            if now >= self._ack_end_ns:
                self._end_rx()
            elif now >= self._ack_start_ns:  # the ACK on air completes, then standby
                self._timer = self.clock.schedule_at(self._ack_end_ns, self._end_rx)
            # during the turnaround the ACK still goes out: _send_ack looks at CE
        elif phase == _PTX:
            rise = self._tx_pulse_rise_ns
            if rise is not None and now < self._air_start_ns and now - rise < T_HCE_NS:
                self.report(f"CE pulse of {(now - rise) / US:g} us is shorter than the 10 us "
                            "that starts a transmission: nothing sent")
                self._cancel_timer()
                self._tx_entry = None
                self._phase = _STANDBY_I
        elif phase == _CARRIER:
            self._stop_carrier()
        elif phase == _STARTUP:
            self.report("CE low again before oscillator start-up ended: the pulse started "
                        "nothing")

    def _leave_standby(self, by_ce: bool = False) -> None:
        """Standby with CE high: RX, TX or carrier per PRIM_RX, the TX FIFO and MAX_RT (§3.2)."""
        if not self._ce:
            self._phase = _STANDBY_I
            return
        v = self._values
        now = self.clock.now_ns
        if v[r.CONFIG] & r.PRIM_RX:
            self._start_rx(now)
            return
        if self.plus and v[r.RF_SETUP] & r.CONT_WAVE:
            self._start_carrier(now)
            return
        if self._tx_blocked:
            self._phase = _STANDBY_I
            return
        entry = (self._last_sent if self._reuse and self._last_sent is not None
                 else self._tx_fifo[0] if self._tx_fifo else None)
        if entry is None:
            self._phase = _STANDBY_II
            return
        # a transmit sequence starts: TX settling, then the packet on air
        self._phase = _PTX
        self._tx_entry = entry
        self._tx_pulse_rise_ns = self._ce_rise_ns if by_ce else None
        if entry.pid is None:  # PID counts new payloads, not retransmissions (§4.1)
            entry.pid = self._next_pid
            self._next_pid = (self._next_pid + 1) & 3
        v[r.OBSERVE_TX] &= 0xF0  # ARC_CNT restarts with each transmit sequence
        self._awaiting_ack = False
        self._schedule_air(now + T_STBY2A_NS)

    # -- PTX --------------------------------------------------------------------------------------
    def _schedule_air(self, at_ns: int) -> None:
        self._air_start_ns = at_ns
        self._air_end_ns = _NEVER
        self._timer = self.clock.schedule_at(at_ns, self._air_start)

    def _air_start(self) -> None:
        cfg = self._settings or self._config()
        entry = self._tx_entry
        payload = entry.payload
        if cfg.tx_esb:
            length = len(payload) if cfg.tx_dpl else esb.STATIC_LENGTH_FIELD
            pcf = esb.packet_control(length, entry.pid, entry.no_ack)
            bits, nbits = esb.encode(cfg.tx_address, cfg.aw, pcf, payload, cfg.crc_bytes)
        else:
            bits = cfg.tx_frame(payload)
            nbits = 8 * len(bits)
        now = self.clock.now_ns
        duration = (esb.PREAMBLE_BITS + nbits) * cfg.bit_ns
        packet = _new_tuple(AirPacket, (self, cfg.channel, cfg.rate, bits, nbits, now, duration,
                                        cfg.tx_power_dbm, esb.PREAMBLE_BITS))
        self._on_air = packet
        self._last_sent = entry
        end = self._air_end_ns = now + duration
        self.stats.packets_sent += 1
        if cfg.tx_esb and not entry.no_ack:
            # after the packet: RX settling, the ACK window, and ARD counted from its end
            self._awaiting_ack = True
            self._listen_start_ns = end + T_STBY2A_NS
            self._listen_end_ns = self._listen_start_ns + cfg.ack_window_ns
            self._timer = self.clock.schedule_at(end + cfg.ard_ns, self._ard_expired)
        else:
            self._timer = self.clock.schedule_at(end, self._tx_done)  # sent, no ACK awaited
        self.medium.transmit(packet)

    def _ard_expired(self) -> None:
        """No valid ACK before ARD ran out: retransmit, or MAX_RT after ARC retries (§4.5)."""
        self._timer = None
        self._awaiting_ack = False
        v = self._values
        observe = v[r.OBSERVE_TX]
        if observe & 0x0F >= self._config().arc:
            v[r.OBSERVE_TX] = min(15, (observe >> 4) + 1) << 4 | observe & 0x0F
            self._tx_blocked = True
            self._tx_entry = None
            self._phase = _STANDBY_I
            self.stats.max_rt += 1
            self._refresh(raised=r.MAX_RT)
            return
        v[r.OBSERVE_TX] = observe + 1
        self.stats.retransmits += 1
        self._schedule_air(self.clock.now_ns + T_STBY2A_NS)

    def _tx_done(self) -> None:
        """The packet is through (ACKed, or no ACK expected): TX_DS, next payload or standby.
        Its timer (the end of a packet sent without ACK) has fired or was cancelled."""
        self._timer = None
        entry = self._tx_entry
        self._tx_entry = None
        fifo = self._tx_fifo
        if not self._reuse and fifo and fifo[0] is entry:
            del fifo[0]
        self._phase = _STANDBY_I
        self._refresh(raised=r.TX_DS)
        self._leave_standby()

    def _receive_ack(self, packet: AirPacket, bits: bytes) -> None:
        cfg = self._settings or self._config()
        if packet.rf_channel != cfg.channel or packet.data_rate_bps != cfg.rate:
            return
        # An ACK still arriving when ARD runs out is abandoned (§4.6 [EMU-REC]): the ARD event,
        # scheduled when the packet went on air, fires first and ends the wait.
        start = packet.start_ns
        if start < self._listen_start_ns:
            return
        aw = cfg.aw
        if start + (packet.preamble_bits + 8 * aw) * cfg.bit_ns > self._listen_end_ns:
            return  # the address came too late for the ACK window
        cut = self._cut_at(packet)
        nbits = packet.nbits if cut is None else self._bits_before(packet, cut, cfg.bit_ns)
        head = 8 * aw + esb.PCF_BITS
        if nbits < head:
            return
        # the frame as one integer, its fields as shifts of it (as in on_air)
        frame = int.from_bytes(bits, "big")
        width = 8 * len(bits)
        if frame >> (width - 8 * aw) != cfg.pipe_address[0]:
            return
        length = (frame >> (width - head) & _PCF_MASK) >> 3 if cfg.ack_dpl else 0
        if length > MAX_PAYLOAD:
            return
        total = esb.frame_bits(aw, length, cfg.crc_bytes)
        if nbits < total or esb.crc_fails(cfg.crc_bytes, bits, total):
            self.stats.crc_failures += 1
            return
        if length and cfg.en_ack_pay:  # the ACK's payload lands on pipe 0 with RX_DR (§4.9)
            if len(self._rx_fifo) >= r.FIFO_DEPTH:
                self.stats.rx_fifo_full_drops += 1
                return
            payload_field = frame >> (width - head - 8 * length) & ((1 << 8 * length) - 1)
            self._rx_fifo.append((0, payload_field.to_bytes(length, "big")))
            self._values[r.STATUS] |= r.RX_DR
        self._cancel_timer()
        self._awaiting_ack = False
        self.stats.acks_received += 1
        self._tx_done()

    # -- PRX --------------------------------------------------------------------------------------
    def _start_rx(self, now: int) -> None:
        self._phase = _PRX
        self._rx_since_ns = now + T_STBY2A_NS
        self._ack_end_ns = 0
        self._values[r.RPD] = 0  # the detector starts each RX period at 0 (§2.11)

    def _end_rx(self) -> None:
        self._timer = None
        self._ack_end_ns = 0
        self._rx_since_ns = _NEVER
        self._phase = _STANDBY_I

    def _store(self, pipe: int, payload: bytes) -> None:
        self._rx_fifo.append((pipe, payload))
        self.stats.received += 1
        self._refresh(raised=r.RX_DR)

    def _schedule_ack(self, pipe: int, pid: int) -> None:
        now = self.clock.now_ns
        self._ack_start_ns = now + T_STBY2A_NS  # RX -> TX turnaround (§4.5)
        self._ack_end_ns = _NEVER
        self._rx_since_ns = _NEVER
        self._timer = self.clock.schedule_at(self._ack_start_ns, self._send_ack, pipe, pid)

    def _send_ack(self, pipe: int, pid: int) -> None:
        cfg = self._settings or self._config()
        entry = None
        if cfg.en_ack_pay:
            for candidate in self._tx_fifo:
                if candidate.pipe == pipe:
                    entry = candidate
                    break
        payload = entry.payload if entry is not None else b""
        pcf = esb.packet_control(len(payload), pid, False)
        bits, nbits = esb.encode(cfg.pipe_address[pipe], cfg.aw, pcf, payload, cfg.crc_bytes)
        now = self.clock.now_ns
        duration = (esb.PREAMBLE_BITS + nbits) * cfg.bit_ns
        packet = _new_tuple(AirPacket, (self, cfg.channel, cfg.rate, bits, nbits, now, duration,
                                        cfg.tx_power_dbm, esb.PREAMBLE_BITS))
        self._ack_sent[pipe] = entry
        self._ack_end_ns = now + duration
        self._rx_since_ns = self._ack_end_ns + T_STBY2A_NS
        self._on_air = packet
        self.stats.acks_sent += 1
        self._timer = (None if self._ce
                       else self.clock.schedule_at(self._ack_end_ns, self._end_rx))
        self.medium.transmit(packet)

    def _abort_ack(self) -> None:
        self._cancel_timer()
        self._cut_transmission()
        self._ack_end_ns = 0
        if not self._ce:
            self._end_rx()
        else:
            self._rx_since_ns = self.clock.now_ns + T_STBY2A_NS

    # -- power detector ---------------------------------------------------------------------------
    def _detect_power(self, start_ns: int, end_ns: int) -> None:
        """RPD (+) / CD (original): in-channel power long enough in a settled RX (§2.11)."""
        valid_from = self._rx_since_ns + RPD_AGC_NS
        if valid_from >= _NEVER:
            return
        present = end_ns - max(start_ns, valid_from)
        if present >= (RPD_MIN_NS if self.plus else CD_MIN_NS):
            self._values[r.RPD] = 1

    # -- constant carrier (+ test mode, §4.13) ----------------------------------------------------
    def _start_carrier(self, now: int) -> None:
        self._phase = _CARRIER
        self._air_start_ns = now + T_STBY2A_NS
        self._timer = self.clock.schedule_at(self._air_start_ns, self._carrier_piece)

    def _carrier_piece(self) -> None:
        """One piece of carrier: no data, so constant 0 bits for its length, no preamble."""
        cfg = self._config()
        nbits = CARRIER_CHUNK_NS // cfg.bit_ns
        packet = AirPacket(self, cfg.channel, cfg.rate, bytes((nbits + 7) // 8), nbits,
                           self.clock.now_ns, CARRIER_CHUNK_NS, cfg.tx_power_dbm,
                           preamble_bits=0)
        self._on_air = packet
        self._timer = self.clock.schedule_at(packet.end_ns, self._carrier_piece)
        self.medium.transmit(packet)

    def _stop_carrier(self) -> None:
        self._cancel_timer()
        self._cut_transmission()
        self._phase = _STANDBY_I

    # -- the air ----------------------------------------------------------------------------------
    def _cut_transmission(self) -> None:
        """Our packet on air stops now: receivers get only the bits sent so far."""
        packet = self._on_air
        now = self.clock.now_ns
        if packet is None or packet.end_ns <= now:
            return
        self._on_air = None
        self._cuts = {k: v for k, v in self._cuts.items() if v[0].end_ns > now}
        self._cuts[id(packet)] = (packet, now)

    @staticmethod
    def _cut_at(packet: AirPacket) -> int | None:
        """When the sender stopped this packet early, or None."""
        cuts = getattr(packet.sender, "_cuts", None)
        if cuts and isinstance(packet.sender, NRF24L01):
            cut = cuts.get(id(packet))
            if cut is not None and cut[0] is packet:
                return cut[1]
        return None

    @staticmethod
    def _bits_before(packet: AirPacket, cut_ns: int, bit_ns: int) -> int:
        sent = (cut_ns - packet.start_ns) // bit_ns - packet.preamble_bits
        return max(0, min(packet.nbits, sent))

    def on_air(self, packet: AirPacket, bits: bytes, rx_power_dbm: float) -> None:
        """The medium delivers a packet's bits at its end (AirReceiver): a PRX applies the
        receiver's rules here, a PTX waiting for an ACK in :meth:`_receive_ack`."""
        if self._phase != _PRX:
            if self._phase == _PTX and self._awaiting_ack:
                self._receive_ack(packet, bits)
            return
        cfg = self._settings or self._config()
        if packet.rf_channel != cfg.channel:
            return
        # (a sender that has cut nothing short has no cut for this packet either)
        cut = self._cut_at(packet) if getattr(packet.sender, "_cuts", None) else None
        start = packet.start_ns
        end = start + packet.duration_ns
        if rx_power_dbm > RPD_THRESHOLD_DBM and not self._values[r.RPD]:
            self._detect_power(start, end if cut is None else cut)
        if packet.data_rate_bps != cfg.rate or start < self._rx_since_ns \
                or start < self._rx_busy_until_ns:
            return
        aw = cfg.aw
        nbits = packet.nbits if cut is None else self._bits_before(packet, cut, cfg.bit_ns)
        if nbits < 8 * aw:
            return
        # the frame as one MSB-first integer of all its bytes' bits: each field below is the
        # field esb.read_bits gives (a shift and a mask of the same bits), taken without a
        # slice and a conversion of its own
        frame = int.from_bytes(bits, "big")
        width = 8 * len(bits)
        head = 8 * aw
        pipe = cfg.pipe_of.get(frame >> (width - head))
        if pipe is None:
            return
        self._rx_busy_until_ns = end  # locked on this packet until it ends (§4.10)
        auto_ack = cfg.en_aa >> pipe & 1
        pcf = 0
        if auto_ack:  # a pipe with ENAA_Pn expects ESB frames (§4.2)
            if nbits < head + esb.PCF_BITS:
                return
            head += esb.PCF_BITS
            pcf = frame >> (width - head) & _PCF_MASK
        if cfg.dpl >> pipe & 1:
            length = pcf >> 3
            if length > MAX_PAYLOAD:
                return
        else:
            length = cfg.rx_pw[pipe]
        if not length:
            return  # RX_PW = 0: the pipe receives nothing (§2.12)
        crc_bits = 8 * cfg.crc_bytes
        total = head + 8 * length + crc_bits
        if nbits < total or esb.crc_fails(cfg.crc_bytes, bits, total):
            # a frame shorter than this pipe expects ends in noise: its CRC fails too
            self.stats.crc_failures += 1
            return
        if len(self._rx_fifo) >= r.FIFO_DEPTH:
            self.stats.rx_fifo_full_drops += 1
            return  # neither stored nor acknowledged (§4.5)
        payload_field = frame >> (width - total + crc_bits) & ((1 << 8 * length) - 1)
        payload = payload_field.to_bytes(length, "big")
        if not auto_ack:
            self._store(pipe, payload)
            return
        record = ((pcf >> 1) & 3, frame >> (width - total) & ((1 << crc_bits) - 1))
        if record == self._last_rx[pipe]:
            self.stats.duplicates += 1  # same PID and CRC: ACKed again, not delivered (§4.5)
        else:
            self._last_rx[pipe] = record
            delivered = self._ack_sent[pipe]
            if delivered is not None:  # a new packet proves the last ACK payload arrived (§4.9)
                self._ack_sent[pipe] = None
                for i, entry in enumerate(self._tx_fifo):
                    if entry is delivered:
                        del self._tx_fifo[i]
                        break
                self._values[r.STATUS] |= r.TX_DS
            self._store(pipe, payload)
        if not pcf & 1:
            self._schedule_ack(pipe, record[0])

"""nRF24L01(+) driver, written the way MCU firmware drives the part, over the HAL only.

Hardware: an SPI device (mode 0, CS held for each command), the CE line (an output) and,
optionally, the IRQ line (an input, active low). Time: a ``Delay`` for busy waits and a ``Clock``
for timeouts; every wait in here ends at a deadline.

    radio = NRF24L01Driver(spi, ce, irq, delay=board, clock=board)
    radio.init()
    radio.configure(channel=40, data_rate_bps=250_000, address=b"\\x01\\x02\\x03\\x04\\x05",
                    payload_size=12)
    result = radio.send(b"twelve bytes")          # TxResult(ok, retransmits, lost, ...)
    radio.start_listening(); radio.receive()      # (pipe, payload) or None

Addresses are bytes in register order (LSByte first, the byte that goes on air last), as the
part's TX_ADDR/RX_ADDR_Px registers take them; an int is taken as the register value.
References to sections are to the register reference (nrf24l01.md).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import NamedTuple

from .hal import Clock, Delay, GPIOLine, SPIDevice

# commands and registers (§1.3, §8)
_R_REGISTER, _W_REGISTER = 0x00, 0x20
_ACTIVATE, _ACTIVATE_KEY = 0x50, 0x73
_R_RX_PL_WID, _R_RX_PAYLOAD = 0x60, 0x61
_W_TX_PAYLOAD, _W_TX_PAYLOAD_NOACK, _W_ACK_PAYLOAD = 0xA0, 0xB0, 0xA8
_FLUSH_TX, _FLUSH_RX, _NOP = 0xE1, 0xE2, 0xFF
_CONFIG, _EN_AA, _EN_RXADDR, _SETUP_AW, _SETUP_RETR, _RF_CH, _RF_SETUP = range(7)
_STATUS, _OBSERVE_TX, _RPD = 0x07, 0x08, 0x09
_RX_ADDR_P0, _TX_ADDR, _RX_PW_P0, _FIFO_STATUS = 0x0A, 0x10, 0x11, 0x17
_DYNPD, _FEATURE = 0x1C, 0x1D
_EN_CRC, _CRCO, _PWR_UP, _PRIM_RX = 0x08, 0x04, 0x02, 0x01
_RX_DR, _TX_DS, _MAX_RT, _TX_FULL = 0x40, 0x20, 0x10, 0x01
_EN_DPL, _EN_ACK_PAY, _EN_DYN_ACK = 0x04, 0x02, 0x01
_RX_P_NO_EMPTY = 7

# timing (§3.3, §4.4, §4.6)
T_HCE_US = 10.0            # CE high that starts a transmission
T_STBY2A_US = 130.0        # TX/RX settling, also each turnaround
TPD2STBY_US = 1500.0       # power down -> standby with a crystal (Ls < 30 mH)
ARD_STEP_US = 250
RATES_BPS = {250_000: 0x20, 1_000_000: 0x00, 2_000_000: 0x08}   # RF_SETUP RF_DR_LOW/HIGH
POWERS_DBM = {-18: 0x00, -12: 0x02, -6: 0x04, 0: 0x06}          # RF_SETUP RF_PWR
MAX_PAYLOAD = 32
PIPES = 6
_BYTE = tuple(bytes((value,)) for value in range(256))  # one-byte frames without building them
# the frames of the per-packet commands, made once: W_REGISTER STATUS with each flag byte,
# R_REGISTER OBSERVE_TX, and R_RX_PAYLOAD with 0..32 dummy bytes
_WRITE_STATUS = tuple(bytes((_W_REGISTER | _STATUS, value)) for value in range(256))
_READ_OBSERVE_TX = bytes((_R_REGISTER | _OBSERVE_TX, 0xFF))
_READ_PAYLOAD = tuple(bytes((_R_RX_PAYLOAD,)) + b"\xff" * n for n in range(MAX_PAYLOAD + 1))


class NRF24L01Error(Exception):
    """The radio did not behave as the part should."""


class NotRespondingError(NRF24L01Error):
    """Nothing that behaves like an nRF24L01 answers on this SPI device."""


class RadioConfigError(ValueError):
    """A driver argument is not allowed; the message names it, its value and what is allowed."""

    def __init__(self, argument: str, value: object, allowed: str) -> None:
        self.argument = argument
        self.value = value
        super().__init__(f"{argument}={value!r} is not allowed: {allowed}")


# a result of every packet built from its fields' tuple in C (the named tuple's own constructor
# is a Python function); all six fields are given
_new_tuple = tuple.__new__


class TxResult(NamedTuple):
    """What became of one packet (immutable; a named tuple, one is made per packet).

    ``ok``: TX_DS (acknowledged, or sent when no ACK was asked for); ``lost``: MAX_RT after
    ``retransmits`` retries (the payload was flushed); ``timed_out``: neither flag came before the
    deadline (the radio is not transmitting: not powered up, CE not seen...).
    """

    ok: bool
    retransmits: int
    lost: bool
    timed_out: bool = False
    ack_payload: bytes | None = None
    elapsed_ns: int = 0


@dataclass(frozen=True)
class RadioSettings:
    """What :meth:`NRF24L01Driver.configure` set up."""

    channel: int = 76
    data_rate_bps: int = 1_000_000
    power_dbm: int = 0
    address: bytes = b"\xe7\xe7\xe7\xe7\xe7"
    crc_bytes: int = 2
    auto_ack: bool = True
    retries: int = 3
    retry_delay_us: int = 1500
    payload_size: int = 32
    dynamic: bool = False
    ack_payloads: bool = False


def time_on_air_us(address_bytes: int, payload_bytes: int, crc_bytes: int, data_rate_bps: int,
                   pcf: bool = True) -> float:
    """T_OA = (8 (1 + AW + PL + CRC) + 9) / R; no 9-bit PCF in ShockBurst (§4.4)."""
    bits = 8 * (1 + address_bytes + payload_bytes + crc_bytes) + (9 if pcf else 0)
    return bits * 1e6 / data_rate_bps


def minimum_retry_delay_us(data_rate_bps: int, ack_payloads: bool) -> int:
    """Smallest ARD that lets an ACK arrive (§4.6): 500 us at 250 kbps (1500 us with ACK
    payloads of any size), 250 us otherwise (500 us with ACK payloads)."""
    if data_rate_bps == 250_000:
        return 1500 if ack_payloads else 500
    return 500 if ack_payloads else 250


def _address_bytes(argument: str, address: bytes | int, width: int | None = None) -> bytes:
    if isinstance(address, int) and not isinstance(address, bool):
        if address < 0 or address >= 1 << 40:
            raise RadioConfigError(argument, address, "a register value of at most 5 bytes")
        return address.to_bytes(width or 5, "little")
    if not isinstance(address, bytes | bytearray) or not 3 <= len(address) <= 5:
        raise RadioConfigError(argument, address, "3 to 5 bytes, LSByte first")
    return bytes(address)


class NRF24L01Driver:
    """One nRF24L01(+) behind the HAL."""

    def __init__(self, spi: SPIDevice, ce: GPIOLine, irq: GPIOLine | None = None, *,
                 delay: Delay, clock: Clock, powerup_delay_us: float = TPD2STBY_US,
                 poll_us: float = 20.0) -> None:
        if not isinstance(powerup_delay_us, int | float) or powerup_delay_us < 0:
            raise RadioConfigError("powerup_delay_us", powerup_delay_us, "a delay >= 0 us")
        if not isinstance(poll_us, int | float) or not poll_us > 0:
            raise RadioConfigError("poll_us", poll_us, "a polling interval > 0 us")
        self.spi = spi
        self.ce = ce
        self.irq = irq
        self.delay = delay
        self.clock = clock
        self.powerup_delay_us = float(powerup_delay_us)
        self.poll_us = float(poll_us)
        self.settings = RadioSettings()
        self.features_unlocked = False
        self.needed_activate = False
        self.corrupt_payloads = 0
        self._config_base = _EN_CRC | _CRCO | _PWR_UP
        self._listening = False
        self._rx_more = True
        self._pipe_width = [0] * PIPES
        self._pipe0_rx_address: bytes | None = None
        self._rx_pipes = 0x01
        self._tx_timing: dict[int, tuple[float, int]] = {}

    # -- low level --------------------------------------------------------------------------------
    def command(self, cmd: int, data: bytes = b"") -> tuple[int, bytes]:
        """One SPI frame: returns STATUS (shifted out with the command) and the data bytes."""
        reply = self.spi.transfer((_BYTE[cmd] if 0 <= cmd <= 0xFF else bytes((cmd,))) + data)
        return reply[0], reply[1:]

    def read_register(self, register: int, length: int = 1) -> bytes:
        return self.command(_R_REGISTER | register, b"\xff" * length)[1]

    def write_register(self, register: int, data: bytes | int) -> int:
        """Write ``data`` (an int is one byte); returns STATUS."""
        if isinstance(data, int):
            payload = _BYTE[data] if 0 <= data <= 0xFF else bytes((data,))
        else:
            payload = bytes(data)
        return self.command(_W_REGISTER | register, payload)[0]

    def status(self) -> int:
        return self.command(_NOP)[0]

    # -- bring-up ---------------------------------------------------------------------------------
    def init(self) -> None:
        """Check the part answers, unlock its features, power it up and apply the settings."""
        self.ce.value = 0
        self._listening = False
        self.write_register(_CONFIG, _EN_CRC)  # power down while setting up
        probe = b"\xa5\x5a\xc3\x3c\x96"
        self.write_register(_TX_ADDR, probe)
        self.write_register(_SETUP_AW, 0x01)
        got_addr = self.read_register(_TX_ADDR, 5)
        got_aw = self.read_register(_SETUP_AW)[0]
        if got_addr != probe or got_aw != 0x01:
            raise NotRespondingError(
                f"no nRF24L01 answers: TX_ADDR written {probe.hex()} read {got_addr.hex()}, "
                f"SETUP_AW written 0x01 read 0x{got_aw:02X}")
        self._unlock_features()
        self.write_register(_STATUS, _RX_DR | _TX_DS | _MAX_RT)
        self.command(_FLUSH_RX)
        self.command(_FLUSH_TX)
        self.write_register(_CONFIG, self._config_base)
        self.delay.delay_us(self.powerup_delay_us)
        self.configure(**asdict(self.settings))

    def _unlock_features(self) -> None:
        """FEATURE is locked on the original part until ACTIVATE (§1.4): try, and unlock."""
        wanted = _EN_DPL | _EN_ACK_PAY | _EN_DYN_ACK
        self.write_register(_FEATURE, wanted)
        if self.read_register(_FEATURE)[0] != wanted:
            self.command(_ACTIVATE, bytes((_ACTIVATE_KEY,)))
            self.needed_activate = True
            self.write_register(_FEATURE, wanted)
        self.features_unlocked = self.read_register(_FEATURE)[0] == wanted
        if self.needed_activate and not self.features_unlocked:
            self.command(_ACTIVATE, bytes((_ACTIVATE_KEY,)))  # toggle back as it was
        self.write_register(_FEATURE, 0)

    def configure(self, *, channel: int = 76, data_rate_bps: int = 1_000_000,
                  power_dbm: int = 0, address: bytes | int = b"\xe7\xe7\xe7\xe7\xe7",
                  crc_bytes: int = 2, auto_ack: bool = True, retries: int = 3,
                  retry_delay_us: int = 1500, payload_size: int = 32, dynamic: bool = False,
                  ack_payloads: bool = False) -> RadioSettings:
        """Set the link up (radio in standby afterwards; :meth:`start_listening` to receive)."""
        if not isinstance(channel, int) or not 0 <= channel <= 125:
            raise RadioConfigError("channel", channel, "an integer from 0 to 125 (2400-2525 MHz)")
        if data_rate_bps not in RATES_BPS:
            raise RadioConfigError("data_rate_bps", data_rate_bps, "250000, 1000000 or 2000000")
        if power_dbm not in POWERS_DBM:
            raise RadioConfigError("power_dbm", power_dbm, "-18, -12, -6 or 0")
        addr = _address_bytes("address", address)
        if crc_bytes not in ((1, 2) if auto_ack else (0, 1, 2)):
            raise RadioConfigError("crc_bytes", crc_bytes,
                                   "1 or 2 (auto-ack forces CRC on)" if auto_ack else "0, 1 or 2")
        if not isinstance(retries, int) or not 0 <= retries <= 15:
            raise RadioConfigError("retries", retries, "an integer from 0 to 15")
        least = minimum_retry_delay_us(data_rate_bps, ack_payloads)
        if (not isinstance(retry_delay_us, int) or retry_delay_us % ARD_STEP_US
                or not least <= retry_delay_us <= 4000):
            raise RadioConfigError("retry_delay_us", retry_delay_us,
                                   f"a multiple of 250 from {least} to 4000 us at "
                                   f"{data_rate_bps} bps" + (" with ACK payloads"
                                                             if ack_payloads else ""))
        if not isinstance(payload_size, int) or not 1 <= payload_size <= MAX_PAYLOAD:
            raise RadioConfigError("payload_size", payload_size, "1 to 32 bytes")
        if (dynamic or ack_payloads) and not auto_ack:
            raise RadioConfigError("auto_ack", auto_ack,
                                   "True when dynamic payloads or ACK payloads are used")
        if ack_payloads and not dynamic:
            raise RadioConfigError("dynamic", dynamic, "True when ACK payloads are used")
        if dynamic and not self.features_unlocked:
            raise NRF24L01Error("dynamic payloads need FEATURE, which this part did not unlock")
        self.ce.value = 0
        self._listening = False
        self.settings = RadioSettings(channel, data_rate_bps, power_dbm, addr, crc_bytes,
                                      bool(auto_ack), retries, retry_delay_us, payload_size,
                                      bool(dynamic), bool(ack_payloads))
        crc = (_EN_CRC | (_CRCO if crc_bytes == 2 else 0)) if crc_bytes else 0
        self._config_base = crc | _PWR_UP
        self.write_register(_CONFIG, self._config_base)
        self.write_register(_SETUP_AW, len(addr) - 2)
        self.write_register(_TX_ADDR, addr)
        self.write_register(_RX_ADDR_P0, addr)
        self._pipe0_rx_address = addr
        self._rx_pipes = 0x01
        self.write_register(_EN_RXADDR, self._rx_pipes)
        self.write_register(_EN_AA, 0x3F if auto_ack else 0x00)
        self.write_register(_SETUP_RETR, (retry_delay_us // ARD_STEP_US - 1) << 4 | retries)
        self.write_register(_RF_CH, channel)
        self.write_register(_RF_SETUP, RATES_BPS[data_rate_bps] | POWERS_DBM[power_dbm])
        width = 0 if dynamic else payload_size
        self._pipe_width = [width] * PIPES
        for pipe in range(PIPES):
            self.write_register(_RX_PW_P0 + pipe, width)
        if self.features_unlocked:
            feature = _EN_DYN_ACK | (_EN_DPL if dynamic else 0) | (_EN_ACK_PAY if ack_payloads
                                                                  else 0)
            self.write_register(_DYNPD, 0x3F if dynamic else 0x00)
            self.write_register(_FEATURE, feature)
        self.write_register(_STATUS, _RX_DR | _TX_DS | _MAX_RT)
        self.command(_FLUSH_RX)
        self.command(_FLUSH_TX)
        self._tx_timing = {}
        self._rx_more = True
        return self.settings

    def open_reading_pipe(self, pipe: int, address: bytes | int) -> None:
        """Listen on ``pipe`` too (MultiCeiver, §4.10): pipes 0/1 take a full address; pipes
        2-5 one byte, or a full address whose upper bytes are pipe 1's."""
        if not isinstance(pipe, int) or not 0 <= pipe < PIPES:
            raise RadioConfigError("pipe", pipe, "0 to 5")
        aw = len(self.settings.address)
        if pipe >= 2 and isinstance(address, bytes | bytearray) and len(address) == 1:
            data = bytes(address)
        else:
            full = _address_bytes("address", address, aw)
            if len(full) != aw:
                raise RadioConfigError("address", address, f"{aw} bytes (the configured width)")
            if pipe >= 2:
                upper = self.read_register(_RX_ADDR_P0 + 1, aw)[1:]
                if full[1:] != upper:
                    raise RadioConfigError("address", address,
                                           f"upper bytes {upper.hex()} of pipe 1 (pipes 2-5 "
                                           "differ only in the first byte)")
                full = full[:1]
            data = full
        self.write_register(_RX_ADDR_P0 + pipe, data)
        if pipe == 0:
            self._pipe0_rx_address = data
        self._rx_pipes |= 1 << pipe
        self.write_register(_EN_RXADDR, self._rx_pipes)

    def close_reading_pipe(self, pipe: int) -> None:
        if not isinstance(pipe, int) or not 0 <= pipe < PIPES:
            raise RadioConfigError("pipe", pipe, "0 to 5")
        self._rx_pipes &= ~(1 << pipe)
        self.write_register(_EN_RXADDR, self._rx_pipes)

    def power_down(self) -> None:
        self.ce.value = 0
        self._listening = False
        self.write_register(_CONFIG, self._config_base & ~_PWR_UP)

    def power_up(self) -> None:
        self.write_register(_CONFIG, self._config_base)
        self.delay.delay_us(self.powerup_delay_us)

    # -- transmitting -----------------------------------------------------------------------------
    def _timing(self, length: int) -> tuple[float, int]:
        """(expected time to TX_DS after the CE pulse in us, deadline in ns) for ``length``."""
        cached = self._tx_timing.get(length)
        if cached is not None:
            return cached
        s = self.settings
        aw = len(s.address)
        toa = time_on_air_us(aw, length, s.crc_bytes, s.data_rate_bps, s.auto_ack)
        if s.auto_ack:
            ack_max = MAX_PAYLOAD if s.ack_payloads else 0
            ack = time_on_air_us(aw, 0, s.crc_bytes, s.data_rate_bps)
            expected = T_STBY2A_US + toa + T_STBY2A_US + ack
            worst = ((s.retries + 1) * (T_STBY2A_US + toa + s.retry_delay_us) + T_STBY2A_US
                     + time_on_air_us(aw, ack_max, s.crc_bytes, s.data_rate_bps))
        else:
            expected = worst = T_STBY2A_US + toa
        timing = (max(0.0, expected - T_HCE_US), round((worst + 1000.0) * 1000))
        self._tx_timing[length] = timing
        return timing

    def send(self, payload: bytes, *, no_ack: bool = False) -> TxResult:
        """Load one payload, pulse CE, wait for TX_DS or MAX_RT (IRQ or STATUS), clean up."""
        s = self.settings
        data = bytes(payload)
        if s.dynamic:
            if not 1 <= len(data) <= MAX_PAYLOAD:
                raise RadioConfigError("payload", data, "1 to 32 bytes")
        elif len(data) > s.payload_size:
            raise RadioConfigError("payload", data, f"at most {s.payload_size} bytes "
                                   "(the configured static size)")
        else:
            data = data.ljust(s.payload_size, b"\x00")
        if no_ack and not self.features_unlocked:
            raise NRF24L01Error("no_ack needs FEATURE.EN_DYN_ACK, which this part did not unlock")
        if self._listening:
            self.stop_listening()
        clock, delay, transfer = self.clock, self.delay, self.spi.transfer
        start = clock.monotonic_ns()
        status = transfer(_BYTE[_W_TX_PAYLOAD_NOACK if no_ack else _W_TX_PAYLOAD] + data)[0]
        if status & (_TX_FULL | _MAX_RT):  # leftovers of someone else's failure: start clean
            self.write_register(_STATUS, _TX_DS | _MAX_RT)
            self.command(_FLUSH_TX)
            self.command(_W_TX_PAYLOAD_NOACK if no_ack else _W_TX_PAYLOAD, data)
        expected_us, budget_ns = self._timing(len(data))
        deadline = start + budget_ns
        self.ce.value = 1
        delay.delay_us(T_HCE_US)
        self.ce.value = 0
        delay.delay_us(expected_us)
        irq = self.irq
        while True:
            if irq is None or not irq.value:
                reply = transfer(_READ_OBSERVE_TX)
                status = reply[0]
                if status & (_TX_DS | _MAX_RT):
                    break
            if clock.monotonic_ns() >= deadline:
                return self._give_up(start)
            delay.delay_us(self.poll_us)
        retransmits = reply[1] & 0x0F
        ack_payload = None
        clear = _TX_DS | _MAX_RT
        if status & _TX_DS and status & _RX_DR:
            ack_payload = self._read_payload()
            clear |= _RX_DR
        transfer(_WRITE_STATUS[clear])
        lost = bool(status & _MAX_RT)
        if lost:
            self.command(_FLUSH_TX)
        return _new_tuple(TxResult, (bool(status & _TX_DS), retransmits, lost, False,
                                     ack_payload, clock.monotonic_ns() - start))

    def _give_up(self, start: int) -> TxResult:
        observe = self.read_register(_OBSERVE_TX)[0]
        self.command(_FLUSH_TX)
        self.write_register(_STATUS, _TX_DS | _MAX_RT)
        return TxResult(False, observe & 0x0F, False, True, None,
                        self.clock.monotonic_ns() - start)

    def write_ack_payload(self, pipe: int, payload: bytes) -> bool:
        """Queue a payload for the next ACK on ``pipe``; False if the TX FIFO was full."""
        if not self.settings.ack_payloads:
            raise NRF24L01Error("ACK payloads are not configured (configure(ack_payloads=True))")
        if not isinstance(pipe, int) or not 0 <= pipe < PIPES:
            raise RadioConfigError("pipe", pipe, "0 to 5")
        data = bytes(payload)
        if not 1 <= len(data) <= MAX_PAYLOAD:
            raise RadioConfigError("payload", data, "1 to 32 bytes")
        return not self.command(_W_ACK_PAYLOAD | pipe, data)[0] & _TX_FULL

    # -- receiving --------------------------------------------------------------------------------
    def start_listening(self) -> None:
        """PRX: PRIM_RX and PWR_UP, flags cleared, pipe 0's own address back, CE high (§6.3)."""
        self.write_register(_CONFIG, self._config_base | _PRIM_RX)
        self.write_register(_STATUS, _RX_DR | _TX_DS | _MAX_RT)
        if self._pipe0_rx_address is not None and self._pipe0_rx_address != \
                self.settings.address:
            self.write_register(_RX_ADDR_P0, self._pipe0_rx_address)
        self.ce.value = 1
        self._listening = True
        self._rx_more = True

    def stop_listening(self) -> None:
        """Back to PTX: CE low, let a last ACK go out, stale ACK payloads flushed (§6.2)."""
        s = self.settings
        self.ce.value = 0
        self._listening = False
        if s.auto_ack:
            ack = time_on_air_us(len(s.address), MAX_PAYLOAD if s.ack_payloads else 0,
                                 s.crc_bytes, s.data_rate_bps)
            self.delay.delay_us(T_STBY2A_US + ack)
        if s.ack_payloads:
            self.command(_FLUSH_TX)
        self.write_register(_CONFIG, self._config_base)
        if self._pipe0_rx_address != s.address:
            self.write_register(_RX_ADDR_P0, s.address)

    def receive(self, timeout_us: float = 0.0) -> tuple[int, bytes] | None:
        """The next payload as (pipe, bytes), or None if none came within ``timeout_us``."""
        got = self.poll()
        if got is not None or timeout_us <= 0:
            return got
        deadline = self.clock.monotonic_ns() + round(timeout_us * 1000)
        while self.clock.monotonic_ns() < deadline:
            self.delay.delay_us(self.poll_us)
            got = self.poll()
            if got is not None:
                return got
        return None

    def poll(self) -> tuple[int, bytes] | None:
        """One look at the RX FIFO: the next payload as (pipe, bytes), or None; it never waits
        (what an IRQ handler calls, and :meth:`receive` between its waits)."""
        irq = self.irq
        if not self._rx_more and irq is not None and irq.value:
            return None  # the RX FIFO was empty at the last look, and IRQ is high
        # one frame clears RX_DR and shows STATUS as it was (RF24's whatHappened, §6.3); a
        # payload that lands after it sets RX_DR again, so nothing is missed
        status = self.spi.transfer(_WRITE_STATUS[_RX_DR])[0]
        pipe = status >> 1 & 7
        if pipe == _RX_P_NO_EMPTY:
            self._rx_more = False
            return None
        if self.settings.dynamic:
            width = self.command(_R_RX_PL_WID, b"\xff")[1][0]
            if not 1 <= width <= MAX_PAYLOAD:  # a corrupt length: flush (§4.8)
                self.corrupt_payloads += 1
                self.command(_FLUSH_RX)
                self._rx_more = False
                return None
        else:
            width = self._pipe_width[pipe]
        payload = self.spi.transfer(_READ_PAYLOAD[width])[1:]
        self._rx_more = True  # more may be queued: the next call looks
        return pipe, payload

    def _read_payload(self) -> bytes:
        width = self.command(_R_RX_PL_WID, b"\xff")[1][0]
        if not 1 <= width <= MAX_PAYLOAD:
            self.corrupt_payloads += 1
            self.command(_FLUSH_RX)
            return b""
        return self.command(_R_RX_PAYLOAD, b"\xff" * width)[1]

    # -- diagnostics ------------------------------------------------------------------------------
    def observe_tx(self) -> tuple[int, int]:
        """(PLOS_CNT lost packets since the last channel write, ARC_CNT of the last packet)."""
        value = self.read_register(_OBSERVE_TX)[0]
        return value >> 4, value & 0x0F

    def fifo_status(self) -> int:
        return self.read_register(_FIFO_STATUS)[0]

    def carrier_detected(self) -> bool:
        """RPD (+) / CD (original): power on the channel during the current RX period."""
        return bool(self.read_register(_RPD)[0] & 1)

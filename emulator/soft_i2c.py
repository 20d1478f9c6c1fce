"""Bus timing of bit-banged IIC as the firmware's delay code makes it, as :class:`I2CTiming`.

Bit-banged IIC takes the time its code takes: each phase (START, a written byte with its ACK
check, a read byte with the master's ACK/NACK, STOP) is a fixed sequence of GPIO writes, GPIO
reads, SDA direction changes and delay calls. The sequences of the two code styles in common use
on the STM32F103 (timing-notes 1.2) are written below as data; a phase lasts the sum of its
steps' costs on the MCU that runs it:

    w   GPIO write (set/reset SCL or SDA)          MCU.gpio_write_ps
    r   GPIO read of SDA (IDR)                     MCU.gpio_read_ps
    up  SCL released high: a write, plus a read of SCL when the code waits out clock stretching
    m   SDA direction change (CRL/CRH rewrite)     MCU.gpio_mode_ps
    d:<name>  one delay call                       the style's delay of that name

``alientek`` (myiic.c [S10]): ``delay_us(n)`` on SysTick, each call n us plus its fixed cost
(MCU.delay_call_ps). ``gy80`` (GY-80/GY-85 demo [S10c]): one ``I2C_delay()`` countdown loop of
``i`` iterations whose duration is given in picoseconds (hil.costs counts the loop's code on the
MCU model). Both sequences are also what :mod:`drivers.soft_i2c` executes line by line, so the
two models agree; the test suite checks it.

Changes to the published code, kept in both models: a START first reads SDA and recovers a bus
held low (ALIENTEK's code does not check); optional read-back of SCL for clock stretching.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

from .errors import ConfigError
from .i2c import I2CTiming
from .mcu import MCU

Step = str
Program = tuple[Step, ...]


# -- ALIENTEK myiic.c (timing-notes 1.2, [S10]) ---------------------------------------------------
# one data bit of IIC_Send_Byte: SDA=bit; delay(2); SCL=1; delay(2); SCL=0; delay(2)
_A_WRITE_BIT: Program = ("w", "d:write_bit", "up", "d:write_bit", "w", "d:write_bit")
# one data bit of IIC_Read_Byte: SCL=0; delay(2); SCL=1; read SDA; delay(1)
_A_READ_BIT: Program = ("w", "d:read_low", "up", "r", "d:read_high")
ALIENTEK_PROGRAMS: dict[str, Program] = {
    # SDA_OUT(); SDA=1; [SDA idle check]; SCL=1; delay(4); SDA=0; delay(4); SCL=0
    "start": ("m", "w", "r", "up", "d:start", "w", "d:start", "w"),
    # SDA_OUT(); SCL=0; SDA=0; delay(4); SCL=1; SDA=1; delay(4)
    "stop": ("m", "w", "w", "d:stop", "up", "w", "d:stop"),
    "write_bit": _A_WRITE_BIT,
    "send_byte": ("m", "w") + _A_WRITE_BIT * 8,  # SDA_OUT(); SCL=0; 8 bits
    # SDA_IN(); SDA=1; delay(1); SCL=1; delay(1); while (READ_SDA) ...; SCL=0
    "wait_ack": ("m", "w", "d:wait_ack", "up", "d:wait_ack", "r", "w"),
    "read_bit": _A_READ_BIT,
    "read_byte": ("m",) + _A_READ_BIT * 8,  # SDA_IN(); 8 bits
    # SCL=0; SDA_OUT(); SDA=ack?0:1; delay(2); SCL=1; delay(2); SCL=0
    "ack": ("w", "m", "w", "d:ack", "up", "d:ack", "w"),
}

# -- GY-80 / GY-85 demo I2C (timing-notes 1.2, [S10c]); every delay is one I2C_delay() -----------
# one bit of I2C_SendByte: SCL_L; D; SDA=bit; D; SCL_H; D
_G_WRITE_BIT: Program = ("w", "d:loop", "w", "d:loop", "up", "d:loop")
# one bit of I2C_RadeByte: SCL_L; D; SCL_H; D; read SDA
_G_READ_BIT: Program = ("w", "d:loop", "up", "d:loop", "r")
GY80_PROGRAMS: dict[str, Program] = {
    # SDA_H; SCL_H; D; SDA idle?; SDA_L; D; SDA low?; SDA_L; D
    "start": ("w", "up", "d:loop", "r", "w", "d:loop", "r", "w", "d:loop"),
    # SCL_L; D; SDA_L; D; SCL_H; D; SDA_H; D
    "stop": ("w", "d:loop", "w", "d:loop", "up", "d:loop", "w", "d:loop"),
    "write_bit": _G_WRITE_BIT,
    "send_byte": _G_WRITE_BIT * 8 + ("w",),  # 8 bits; SCL_L
    # SCL_L; D; SDA_H; D; SCL_H; D; read SDA; SCL_L; D
    "wait_ack": ("w", "d:loop", "w", "d:loop", "up", "d:loop", "r", "w", "d:loop"),
    "read_bit": _G_READ_BIT,
    "read_byte": ("w",) + _G_READ_BIT * 8 + ("w",),  # SDA_H; 8 bits; SCL_L
    # SCL_L; D; SDA=ack?L:H; D; SCL_H; D; SCL_L; D
    "ack": ("w", "d:loop", "w", "d:loop", "up", "d:loop", "w", "d:loop"),
}

STYLE_PROGRAMS: dict[str, dict[str, Program]] = {"alientek": ALIENTEK_PROGRAMS,
                                                 "gy80": GY80_PROGRAMS}


@dataclass(frozen=True)
class AlientekDelays:
    """The ``delay_us`` arguments of each phase of myiic.c, in microseconds ([S10])."""

    start: int = 4
    stop: int = 4
    wait_ack: int = 1
    ack: int = 2
    write_bit: int = 2
    read_low: int = 2
    read_high: int = 1

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, int) or isinstance(value, bool) or not 1 <= value <= 1000:
                raise ConfigError(f"delays.{f.name}", value,
                                  "an integer delay_us argument from 1 to 1000")

    @classmethod
    def bit_delay(cls, us: int) -> AlientekDelays:
        """A variant with ``us`` instead of 2 in the bit and ACK delays (read high half: us/2).

        Variants in circulation change the bit delay to 1, 5, 6 or 10 us [S10b]; START/STOP
        and the ACK wait keep the original 4 and 1 us.
        """
        if not isinstance(us, int) or isinstance(us, bool) or not 1 <= us <= 1000:
            raise ConfigError("us", us, "an integer delay_us argument from 1 to 1000")
        return cls(write_bit=us, read_low=us, ack=us, read_high=max(1, (us + 1) // 2))


@dataclass(frozen=True)
class StepCosts:
    """What each step of a program costs, in picoseconds."""

    write_ps: int
    read_ps: int
    mode_ps: int
    delays_ps: Mapping[str, int]
    stretch_aware: bool = False

    def step_ps(self, step: Step) -> int:
        if step == "w":
            return self.write_ps
        if step == "r":
            return self.read_ps
        if step == "m":
            return self.mode_ps
        if step == "up":
            return self.write_ps + (self.read_ps if self.stretch_aware else 0)
        return self.delays_ps[step[2:]]

    def program_ps(self, program: Program) -> int:
        return sum(self.step_ps(step) for step in program)


@dataclass(frozen=True)
class SoftI2CModel:
    """A bit-banged master's phase durations and the :class:`I2CTiming` the bus uses."""

    style: str
    phases_ps: Mapping[str, int]
    timing: I2CTiming

    @property
    def write_bit_ps(self) -> int:
        """One written data bit (the body of the send loop)."""
        return self.phases_ps["write_bit"]

    @property
    def read_bit_ps(self) -> int:
        """One read data bit (the body of the receive loop)."""
        return self.phases_ps["read_bit"]

    @property
    def effective_scl_hz(self) -> tuple[float, float]:
        """SCL rate while writing and while reading data bits."""
        return 1e12 / self.write_bit_ps, 1e12 / self.read_bit_ps


def _model(style: str, costs: StepCosts, name: str) -> SoftI2CModel:
    phases = {phase: costs.program_ps(program)
              for phase, program in STYLE_PROGRAMS[style].items()}
    timing = I2CTiming(name, phases["start"], phases["start"], phases["stop"],
                       phases["send_byte"] + phases["wait_ack"],
                       phases["read_byte"] + phases["ack"])
    return SoftI2CModel(style, phases, timing)


def _gpio(mcu: MCU, delays_ps: Mapping[str, int], stretch_aware: bool) -> StepCosts:
    return StepCosts(mcu.gpio_write_ps, mcu.gpio_read_ps, mcu.gpio_mode_ps, delays_ps,
                     stretch_aware)


def alientek(mcu: MCU, delays: AlientekDelays | None = None, *,
             stretch_aware: bool = False) -> SoftI2CModel:
    """ALIENTEK-style soft IIC (``delay_us`` per half bit) on ``mcu``."""
    delays = delays or AlientekDelays()
    delays_ps = {f.name: mcu.delay_call_ps(getattr(delays, f.name)) for f in fields(delays)}
    tag = "" if delays == AlientekDelays() else f"-bit{delays.write_bit}us"
    return _model("alientek", _gpio(mcu, delays_ps, stretch_aware), f"soft-alientek{tag}")


def gy80(mcu: MCU, delay_ps: int, *, loop_count: int | None = None,
         stretch_aware: bool = False) -> SoftI2CModel:
    """GY-80-demo-style soft IIC whose ``I2C_delay()`` lasts ``delay_ps`` on ``mcu``."""
    if not isinstance(delay_ps, int) or isinstance(delay_ps, bool) or delay_ps < 0:
        raise ConfigError("delay_ps", delay_ps, "an integer duration >= 0 ps")
    tag = "" if loop_count is None else f"-i{loop_count}"
    return _model("gy80", _gpio(mcu, {"loop": delay_ps}, stretch_aware), f"soft-gy80{tag}")


def hardware_polled(hz: int, mcu: MCU, event_cycles: float = 80.0) -> I2CTiming:
    """The STM32 hardware IIC at ``hz`` driven by polled Standard Peripheral Library calls.

    The peripheral holds SCL low after SB (START sent) and ADDR (address acknowledged) until
    software reacts (RM0008 26.3.3); data bytes are double-buffered and do not wait at these
    rates. Each reaction costs ``event_cycles``: polling I2C_CheckEvent (a call that reads SR1
    and SR2 through the APB1 bridge, about 45 cycles a round; on average one and a half rounds)
    and the next library call [E]. So START and repeated START carry two reactions (SB, ADDR),
    STOP one.
    """
    base = I2CTiming.hardware(hz)
    if not isinstance(event_cycles, int | float) or isinstance(event_cycles, bool) \
            or not event_cycles >= 0:
        raise ConfigError("event_cycles", event_cycles, "a number of cycles >= 0")
    event = mcu.cycles_to_ps(event_cycles)
    return I2CTiming(f"{base.name}-spl", base.start_ps + 2 * event, base.restart_ps + 2 * event,
                     base.stop_ps + event, base.write_byte_ps, base.read_byte_ps,
                     base.bit_period_ps)


def transaction_ps(timing: I2CTiming, kind: str, *, data_bytes: int = 6) -> int:
    """Duration of one of the firmware's transaction shapes on ``timing``.

    ``register_read``: S addr+W reg Sr addr+R data... P (``data_bytes`` read);
    ``register_write``: S addr+W reg data... P (``data_bytes`` written after the register).
    """
    if kind == "register_read":
        return timing.transaction_ps(2, 3, data_bytes)
    if kind == "register_write":
        return timing.transaction_ps(1, 2 + data_bytes, 0)
    raise ConfigError("kind", kind, "'register_read' or 'register_write'")

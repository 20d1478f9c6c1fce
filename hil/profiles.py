"""Timing profiles: named parameter sets of the firmware and its build, and what they predict.

A profile fixes what decides the paper's timing figures (docs/timing-model.md): the IIC master
and its delays, which reads each sensor gets and how many samples the mean filter takes, the
HMC5883L mode, the sensors' output data rates, and how the fusion code is compiled. ``predict``
computes the acquisition and attitude-solution times of a profile from the models alone: bus
transactions times phase durations (:mod:`emulator.soft_i2c`), operation counts of the code
times the MCU's cycle table (:mod:`hil.costs`, :mod:`emulator.mcu`).

``PAPER`` is the profile chosen to explain the paper (hypotheses H2 and S5 of timing-notes 1.6
and 2.3); the others are the alternatives, named after their hypothesis. ``what_if`` derives
the audit's variants (IIC master, CPU, mean samples, float).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from emulator import soft_i2c
from emulator.clock import VirtualClock
from emulator.errors import ConfigError, check_choice
from emulator.i2c import I2CTiming
from emulator.mcu import ARITHMETICS, CORES, MCU, arithmetic_for
from fusion import PaperFilter, PaperFilterAsPrinted
from hil import costs

# How the filter code evaluates the gradient of eq. 21-22: with shared subexpressions
# (fusion.PaperFilter) or term by term as the paper prints it, the full 6 x 4 Jacobian times the
# residuals (fusion.PaperFilterAsPrinted). Same results; different operation counts.
GRADIENTS = {"factored": PaperFilter, "as-printed": PaperFilterAsPrinted}

# The sensors' data blocks (datasheets): 6 data bytes each, little-endian X, Y, Z for the ADXL345
# (DATAX0 0x32, adxl345.md 2.1) and the L3G4200D (OUT_X_L 0x28, SUB bit 7 = auto-increment,
# l3g4200d.md 2.1); X, Z, Y big-endian for the HMC5883L (0x03, hmc5883l.md 1.3).
SENSOR_PARTS = {"accel": ("ADXL345", 0x53, 0x32), "gyro": ("L3G4200D", 0x69, 0x28 | 0x80),
                "mag": ("HMC5883L", 0x1E, 0x03)}
SENSORS = tuple(SENSOR_PARTS)
DATA_BYTES = 6
HMC5883L_SINGLE_MEASUREMENT_US = 6000.0  # command to data ready, typ. (hmc5883l.md 3.3, DS p2)
SENSOR_MAX_SCL_HZ = 400_000  # fast mode: ADXL345 Table 12, L3G4200D Table 8, HMC5883L DS p9

BUS_KINDS = ("alientek", "gy80", "hardware")
READ_MODES = ("burst", "single_register")
MAG_MODES = ("continuous", "single")
I2C_CHOICES = ("soft", "hw-100k", "hw-400k")


@dataclass(frozen=True)
class BusConfig:
    """The IIC master: bit-banged in one of the code styles, or the hardware peripheral."""

    kind: str
    bit_delay_us: int | None = None  # ALIENTEK variant's bit delay (None: the published code)
    loop_count: int | None = None  # GY-80 I2C_delay() iterations
    hz: int | None = None  # hardware SCL
    # The GY-80 loop is empty: an optimising compiler deletes it unless its counter is volatile,
    # so it runs as -O0 code whatever the rest of the build.
    loop_optimisation: str = "O0"

    def __post_init__(self) -> None:
        check_choice("bus.kind", self.kind, BUS_KINDS)
        needed = {"alientek": None, "gy80": "loop_count", "hardware": "hz"}[self.kind]
        if needed and getattr(self, needed) is None:
            raise ConfigError(f"bus.{needed}", None, f"a value for a {self.kind} bus")

    def install(self, mcu: MCU) -> None:
        """Give ``mcu`` the cost of the master's own compute routine (the GY-80 delay loop)."""
        if self.kind == "gy80":
            mcu.set_costs({costs.I2C_DELAY: costs.delay_loop_counts(self.loop_count)},
                          optimisation=self.loop_optimisation)

    def soft_model(self, mcu: MCU) -> soft_i2c.SoftI2CModel | None:
        """The bit-banged master's phase model on ``mcu`` (None for the hardware peripheral)."""
        if self.kind == "alientek":
            delays = None if self.bit_delay_us is None \
                else soft_i2c.AlientekDelays.bit_delay(self.bit_delay_us)
            return soft_i2c.alientek(mcu, delays)
        if self.kind == "gy80":
            delay = costs.delay_loop_ps(mcu, self.loop_count, self.loop_optimisation)
            return soft_i2c.gy80(mcu, delay, loop_count=self.loop_count)
        return None

    def timing(self, mcu: MCU) -> I2CTiming:
        """The master's phase durations on ``mcu``."""
        model = self.soft_model(mcu)
        return model.timing if model is not None else soft_i2c.hardware_polled(self.hz, mcu)

    def scl_hz(self, mcu: MCU) -> tuple[float, float]:
        """SCL rate while the master writes and while it reads data bits."""
        model = self.soft_model(mcu)
        return model.effective_scl_hz if model is not None else (self.hz, self.hz)

    @property
    def label(self) -> str:
        if self.kind == "alientek":
            delay = "published delays" if self.bit_delay_us is None \
                else f"bit delay {self.bit_delay_us} us"
            return f"soft IIC, ALIENTEK delay_us ({delay})"
        if self.kind == "gy80":
            return f"soft IIC, GY-80 I2C_delay loop i={self.loop_count}"
        return f"hardware IIC {self.hz // 1000} kHz, polled SPL"


@dataclass(frozen=True)
class SensorCounts:
    """One number per sensor."""

    accel: float
    gyro: float
    mag: float

    def __getitem__(self, sensor: str) -> float:
        check_choice("sensor", sensor, SENSORS)
        return getattr(self, sensor)


@dataclass(frozen=True)
class AcquisitionConfig:
    """What one acquisition reads and how it averages."""

    read_mode: str  # "burst" (one 6-byte read) or "single_register" (six 1-byte reads)
    mean_samples: SensorCounts  # reads per sensor in one acquisition, averaged
    mag_mode: str  # HMC5883L "continuous" or "single" measurement
    odr_hz: SensorCounts
    mag_wait: bool = False  # single mode: wait for this frame's conversion (else read the last)
    mean_window: int | None = None  # sliding mean over this many frames (None: this frame's)

    def __post_init__(self) -> None:
        check_choice("read_mode", self.read_mode, READ_MODES)
        check_choice("mag_mode", self.mag_mode, MAG_MODES)
        for sensor in SENSORS:
            n = self.mean_samples[sensor]
            if not isinstance(n, int) or isinstance(n, bool) or n < 1:
                raise ConfigError(f"mean_samples.{sensor}", n, "an integer >= 1")
        if self.mag_wait and self.mag_mode != "single":
            raise ConfigError("mag_wait", self.mag_wait, "False unless mag_mode is 'single'")


@dataclass(frozen=True)
class ComputeConfig:
    """The MCU and how the firmware's real-number code is compiled."""

    core: str = "stm32f103-72"
    arithmetic: str = "gcc-single"
    optimisation: str = "O2"
    inv_sqrt: str = "fast"
    accel_mag_attitude: bool = False  # the section 3.3 attitude computed every frame too
    gradient: str = "factored"  # how the filter code evaluates grad f (GRADIENTS)

    def __post_init__(self) -> None:
        check_choice("core", self.core, CORES)
        check_choice("arithmetic", self.arithmetic, CORES[self.core].arithmetics)
        check_choice("inv_sqrt", self.inv_sqrt, ("fast", "exact"))
        check_choice("gradient", self.gradient, tuple(GRADIENTS))

    @property
    def filter_type(self) -> type:
        """The fusion class whose code this build runs (and whose operations are counted)."""
        return GRADIENTS[self.gradient]

    def mcu(self, clock: VirtualClock | None = None) -> MCU:
        return MCU(clock or VirtualClock(), self.core, self.arithmetic,
                   optimisation=self.optimisation)


@dataclass(frozen=True)
class TimingProfile:
    """A named explanation of the paper's timing: bus, acquisition, compute."""

    name: str
    hypotheses: tuple[str, str]
    bus: BusConfig
    acquisition: AcquisitionConfig
    compute: ComputeConfig
    rationale: str
    evidence: str
    frame_period_us: float = 10_000.0

    def cost_table(self, mean_filter: Callable[[Sequence[Any]], Any] | None = None) -> dict:
        """Routine counts for ``mcu.set_costs`` (mean filter counted when given)."""
        acq = self.acquisition
        window = acq.mean_window or max(int(acq.mean_samples[s]) for s in SENSORS)
        return costs.cost_table(inv_sqrt=self.compute.inv_sqrt, mean_filter=mean_filter,
                                mean_samples=window, filter_type=self.compute.filter_type)

    def mcu(self, clock: VirtualClock | None = None, mean_filter: Callable | None = None
            ) -> MCU:
        """An MCU of this profile with every routine's cost set (the firmware's Compute)."""
        mcu = self.compute.mcu(clock)
        mcu.set_costs(self.cost_table(mean_filter))
        self.bus.install(mcu)
        return mcu


def what_if(profile: TimingProfile, *, i2c: str | None = None, cpu: str | None = None,
            mean_samples: int | None = None, float_precision: str | None = None
            ) -> TimingProfile:
    """``profile`` with the audit's what-if options applied."""
    bus, acq, compute = profile.bus, profile.acquisition, profile.compute
    changes = []
    if i2c is not None:
        check_choice("i2c", i2c, I2C_CHOICES)
        if i2c != "soft":
            bus = BusConfig("hardware", hz=100_000 if i2c == "hw-100k" else 400_000)
            changes.append(i2c)
        elif bus.kind == "hardware":  # a soft master for a hardware profile: the paper's
            bus = PAPER.bus
            changes.append(i2c)
    if mean_samples is not None:
        n = mean_samples
        acq = replace(acq, mean_samples=SensorCounts(n, n, n))
        changes.append(f"mean{n}")
    precision = ARITHMETICS[compute.arithmetic].precision
    if float_precision is not None:
        check_choice("float", float_precision, ("single", "double"))
        precision = float_precision
        changes.append(float_precision)
    if cpu is not None:
        check_choice("cpu", cpu, CORES)
        changes.append(cpu)
    core = cpu or compute.core
    if core != compute.core or float_precision is not None:
        inv_sqrt = "exact" if precision == "double" else compute.inv_sqrt
        compute = replace(compute, core=core, arithmetic=arithmetic_for(core, precision),
                          inv_sqrt=inv_sqrt)
    name = "+".join([profile.name, *changes])
    return replace(profile, name=name, bus=bus, acquisition=acq, compute=compute)


# -- prediction -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class BudgetLine:
    """One item of a frame budget: ``count`` repetitions of something lasting ``each_ns``."""

    part: str  # "acquisition" or "fusion"
    item: str
    count: int
    each_ns: float
    written: int = 0  # bytes the master drives per repetition, address bytes included
    read: int = 0
    scl_clocks: int = 0

    @property
    def total_ns(self) -> float:
        return self.count * self.each_ns


@dataclass(frozen=True)
class Budget:
    """The modelled time of one frame's acquisition and attitude solution."""

    profile: str
    lines: tuple[BudgetLine, ...]
    frame_period_ns: float
    mean_samples: SensorCounts
    bus: str
    scl_hz: tuple[float, float]  # while writing, while reading
    read_spacing_ns: SensorCounts = field(repr=False)
    odr_hz: SensorCounts = field(repr=False)

    def part_ns(self, part: str) -> float:
        return sum(line.total_ns for line in self.lines if line.part == part)

    @property
    def acquisition_ms(self) -> float:
        return self.part_ns("acquisition") / 1e6

    @property
    def fusion_ms(self) -> float:
        return self.part_ns("fusion") / 1e6

    @property
    def busy_ms(self) -> float:
        return self.acquisition_ms + self.fusion_ms

    @property
    def slack_ms(self) -> float:
        """Frame time left for the radio, the UART and everything else."""
        return self.frame_period_ns / 1e6 - self.busy_ms

    def fresh_samples(self, sensor: str) -> int:
        """How many of a sensor's averaged reads can hold a new sample (ODR permitting)."""
        n = int(self.mean_samples[sensor])
        spacing, rate = self.read_spacing_ns[sensor], self.odr_hz[sensor]
        if n == 1:
            return 1
        return min(n, 1 + int((n - 1) * spacing * rate / 1e9))

    @property
    def warnings(self) -> tuple[str, ...]:
        """What in this budget a datasheet forbids or that makes the mean filter pointless."""
        out = []
        fastest = max(self.scl_hz)
        if fastest > SENSOR_MAX_SCL_HZ:
            out.append(f"SCL {fastest / 1000:.0f} kHz exceeds the sensors' 400 kHz "
                       "(ADXL345 Table 12, L3G4200D Table 8, HMC5883L p9)")
        for sensor in SENSORS:
            n, fresh = int(self.mean_samples[sensor]), self.fresh_samples(sensor)
            if fresh < n:
                out.append(f"{SENSOR_PARTS[sensor][0]}: {n} reads average only {fresh} "
                           f"new sample(s) at {self.odr_hz[sensor]:g} Hz")
        if self.busy_ms * 1e6 > self.frame_period_ns:
            out.append(f"acquisition + fusion {self.busy_ms:.2f} ms overrun the "
                       f"{self.frame_period_ns / 1e6:g} ms frame")
        return tuple(out)


def _read_line(sensor: str, count: int, timing: I2CTiming, read_mode: str) -> BudgetLine:
    part, address, register = SENSOR_PARTS[sensor]
    if read_mode == "burst":
        reads, n_bytes, what = count, DATA_BYTES, f"{DATA_BYTES}-byte read"
    else:
        reads, n_bytes, what = count * DATA_BYTES, 1, "1-byte register read"
    reg = register & 0x7F
    each = soft_i2c.transaction_ps(timing, "register_read", data_bytes=n_bytes) / 1000
    return BudgetLine("acquisition", f"{part} 0x{address:02X} {what} from 0x{reg:02X}", reads,
                      each, 3, n_bytes, timing.scl_clocks(3, n_bytes))


def predict(profile: TimingProfile, *, mean_filter: Callable[[Sequence[Any]], Any] | None
            = None) -> Budget:
    """The frame budget ``profile`` gives, from the bus and compute models alone."""
    mcu = profile.mcu(mean_filter=mean_filter)
    timing = profile.bus.timing(mcu)
    acq = profile.acquisition
    lines = [_read_line(s, int(acq.mean_samples[s]), timing, acq.read_mode) for s in SENSORS]
    round_ns = sum(line.each_ns * (line.count // int(acq.mean_samples[s]))
                   for line, s in zip(lines, SENSORS, strict=True))
    if acq.mag_mode == "single":
        each = soft_i2c.transaction_ps(timing, "register_write", data_bytes=1) / 1000
        lines.append(BudgetLine("acquisition", "HMC5883L 0x1E single-measurement trigger "
                                "(MODE 0x02 = 0x01)", 1, each, 3, 0, timing.scl_clocks(3, 0)))
        if acq.mag_wait:
            reads_during = lines[0].total_ns + lines[1].total_ns
            wait = max(0.0, HMC5883L_SINGLE_MEASUREMENT_US * 1000 - reads_during)
            lines.append(BudgetLine("acquisition", "wait for the HMC5883L measurement "
                                    "(6 ms typ.)", 1, wait))
    if mean_filter is not None:
        lines.append(BudgetLine("acquisition", "mean filter arithmetic (per sensor)",
                                len(SENSORS), mcu.routine_ns(costs.MEAN_FILTER)))
    fusion = [(costs.CALIBRATE, "calibration (eq. 3, 4, 7)"),
              (costs.ATTITUDE, "fusion step with RK2 and Euler extraction")]
    if profile.compute.accel_mag_attitude:
        fusion.append((costs.ACCEL_MAG_ATTITUDE, "accelerometer/magnetometer attitude (3.3)"))
    lines.extend(BudgetLine("fusion", text, 1, mcu.routine_ns(routine))
                 for routine, text in fusion)
    spacing = SensorCounts(round_ns, round_ns, round_ns)
    return Budget(profile.name, tuple(lines), profile.frame_period_us * 1000,
                  acq.mean_samples, profile.bus.label, profile.bus.scl_hz(mcu), spacing,
                  acq.odr_hz)


# -- the hypotheses ------------------------------------------------------------------------------
_ODR_FAST = SensorCounts(800.0, 800.0, 75.0)
_ODR_400 = SensorCounts(400.0, 400.0, 75.0)

# Acquisition hypotheses (timing-notes 1.6)
H1 = (BusConfig("alientek"), AcquisitionConfig("burst", SensorCounts(5, 5, 5), "continuous",
                                               _ODR_FAST))
H1_FIFO = (BusConfig("alientek"), AcquisitionConfig("burst", SensorCounts(6, 6, 1), "single",
                                                    _ODR_FAST))
H2 = (BusConfig("gy80", loop_count=6),
      AcquisitionConfig("single_register", SensorCounts(2, 2, 2), "continuous", _ODR_400))
H3 = (BusConfig("alientek", bit_delay_us=3),
      AcquisitionConfig("single_register", SensorCounts(1, 1, 1), "continuous", _ODR_400,
                        mean_window=5))
H4 = (BusConfig("alientek"), AcquisitionConfig("burst", SensorCounts(5, 5, 1), "single",
                                               _ODR_FAST, mag_wait=True))
H5 = (BusConfig("hardware", hz=100_000),
      AcquisitionConfig("burst", SensorCounts(2, 2, 2), "continuous", _ODR_400))

# Compute hypotheses (timing-notes 2.3), all on the STM32F103 at 72 MHz with 2 wait states
S1 = ComputeConfig(arithmetic="gcc-single", optimisation="O2", inv_sqrt="fast")
S2 = ComputeConfig(arithmetic="gcc-single-double-libm", optimisation="O2", inv_sqrt="fast")
S3 = ComputeConfig(arithmetic="gcc-single-double-libm", optimisation="O0", inv_sqrt="fast")
S4 = ComputeConfig(arithmetic="gcc-double", optimisation="O2", inv_sqrt="exact")
S5 = ComputeConfig(arithmetic="gcc-double", optimisation="O0", inv_sqrt="exact")
S5_WITH_TILT = replace(S5, accel_mag_attitude=True)
# The paper's build: S3's arithmetic (float code calling the double libm, -O0), the filter
# transcribed from the printed equations (J^T e term by term, normalisation by sqrt and
# division), and the section 3.3 accelerometer/magnetometer attitude computed every frame.
S3_AS_PRINTED = replace(S3, inv_sqrt="exact", gradient="as-printed", accel_mag_attitude=True)

_PAPER_RATIONALE = (
    "Acquisition H2: the paper's sensor set is exactly the GY-80 module's, whose vendor demo "
    "reads every data register in its own transaction through an I2C_delay() countdown loop "
    "(i=6 is a value in circulation); that loop only survives an unoptimised build. Two "
    "samples per sensor are averaged. Compute S3 as printed: the same -O0 build (one build for "
    "the whole firmware) of float code that calls the double libm (sqrt/atan2/asin without the "
    "f suffix, timing-notes 2.3), with the filter transcribed from the paper's equations: the "
    "gradient as J^T e with the full printed Jacobian (eq. 21-22), vectors normalised by sqrt "
    "and division, and the section 3.3 accelerometer/magnetometer attitude (eq. 14-16) "
    "computed every frame as the paper's algorithm section presents it.")
_PAPER_EVIDENCE = (
    "A logic-analyser trace of SCL/SDA tells the bus hypotheses apart at once (transaction "
    "shape: 36 clocks per 1-byte register read vs 81 per 6-byte burst; SCL rate and its "
    "write/read asymmetry: ~220/320 kHz for the GY-80 loop vs ~130/230 kHz for ALIENTEK "
    "delay_us(2) at -O0); the ADXL345 FIFO in stream mode rules out single-register reads (each "
    "read pops a sample, adxl345.md 5.3); HMC5883L MODE writes every frame mean single-"
    "measurement mode. The map file's library symbols (__aeabi_d* vs __aeabi_f*) and a GPIO "
    "toggle around the fusion call settle the compute hypotheses; the listing of the fusion "
    "routine shows whether the Jacobian is formed entry by entry.")

PAPER = TimingProfile("paper", ("H2", "S3P"), *H2, S3_AS_PRINTED, _PAPER_RATIONALE,
                      _PAPER_EVIDENCE)

_ALTERNATIVES = {
    "h1": (("H1", "S5"), *H1, S5,
           "ALIENTEK myiic.c with delay_us(2), 6-byte burst reads, N = 5 samples per sensor.",
           "SCL about 134 kHz writing / 250 kHz reading, 15 bursts of 81 clocks per frame."),
    "h1-fifo": (("H1'", "S5"), *H1_FIFO, S5,
                "ALIENTEK delay_us(2) bursts: 6 samples of accelerometer (FIFO in stream mode) "
                "and gyro, one magnetometer read, a single-measurement trigger every frame.",
                "FIFO_CTL = stream; HMC5883L MODE writes each frame; 13 bursts + 1 write."),
    "h3": (("H3", "S5"), *H3, S5,
           "Sliding mean over frames: one set of 1-byte register reads per frame with an "
           "ALIENTEK-style 3 us bit delay (a tuned value, not one in circulation).",
           "18 transactions per frame; the mean filter's window spans frames."),
    "h4": (("H4", "S5"), *H4, S5,
           "HMC5883L single measurement each frame: trigger, read accelerometer and gyro "
           "during its 6 ms, wait for it, read the magnetometer (ALIENTEK delay_us(2)).",
           "MODE writes every frame, DRDY/status polling, acquisition insensitive to N."),
    "h5": (("H5", "S5"), *H5, S5,
           "Hardware IIC at 100 kHz, polled SPL, two 6-byte bursts per sensor (the paper "
           "says soft IIC, so this is the unlikely one).",
           "SCL exactly 100 kHz with hardware-regular timing."),
    "s1": (("H2", "S1"), *H2, S1, "Careful single-precision build: GCC -O2, float maths, fast "
           "inverse square root.", "Symbols of the map file: __aeabi_f* only, no __aeabi_d*."),
    "s2": (("H2", "S2"), *H2, S2, "Single precision with the double library (atan2/asin/sqrt "
           "without f), -O2.", "__aeabi_f2d/__aeabi_d2f around each library call."),
    "s3": (("H2", "S3"), *H2, S3, "As S2 at -O0.", "As S2; no inlining, every value on the stack."),
    "s4": (("H2", "S4"), *H2, S4, "Double precision throughout, -O2.", "__aeabi_d* only."),
    "s5": (("H2", "S5"), *H2, S5, "Double precision throughout, -O0, exact 1/sqrt, the filter "
           "with shared subexpressions.", "__aeabi_d* only; no inlining."),
    "s5-printed": (("H2", "S5P"), *H2, replace(S5, gradient="as-printed"),
                   "S5 with the filter transcribed from the printed equations (J^T e).",
                   "As S5; the Jacobian formed entry by entry in the listing."),
    "s5-tilt": (("H2", "S5+"), *H2, S5_WITH_TILT,
                "S5 and the accelerometer/magnetometer attitude of section 3.3 computed every "
                "frame as well (extra work inside the timed region).",
                "A GPIO toggle around the fusion call alone vs around the whole solution."),
}

PROFILES: dict[str, TimingProfile] = {"paper": PAPER, **{
    name: TimingProfile(name, hyp, bus, acq, comp, why, evidence)
    for name, (hyp, bus, acq, comp, why, evidence) in _ALTERNATIVES.items()}}


def profile(name: str) -> TimingProfile:
    """The profile called ``name`` (``--profile``)."""
    check_choice("profile", name, PROFILES)
    return PROFILES[name]

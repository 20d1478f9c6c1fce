"""Scenarios: the bench's phases, its calibration, the radio runs and the rig, from TOML.

A scenario file has top-level keys (``seed``, ``description``) and the tables ``[rig]``,
``[calibration]``, ``[radio]``, ``[[phase]]`` (one per phase, run in order) and ``[[fault]]``.
Every key is declared below; :func:`load_scenario` refuses anything else with a one-line
message naming the file, the table, the key, the value and what is allowed.
``docs/scenarios.md`` is generated from the same declarations (:func:`schema_docs`).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .profiles import PROFILES
from .schema import Field, ScenarioError, check_value, schema_markdown, validate_table

PHASE_KINDS = ("static", "vibration", "turntable", "trajectory")
PAPER_AIRFRAME_HARD_IRON_GAUSS = (0.06, -0.04, 0.03)
TURNTABLE_AXES = ("pitch", "roll", "yaw")

TOP = {
    "seed": Field(int, 0, minimum=0, help="rig seed: same seed, same report"),
    "description": Field(str, "", help="free text, copied into the report"),
}
RIG = {
    "profile": Field(str, "paper", choices=tuple(PROFILES),
                     help="timing profile (see docs/timing-model.md)"),
    "i2c": Field(str, "profile", choices=("profile", "soft", "hw-100k", "hw-400k"),
                 help="IIC master; 'profile' keeps the profile's"),
    "cpu": Field(str, "stm32f103-72", choices=("stm32f103-72", "stm32f407-168"),
                 help="MCU model"),
    "mean_samples": Field(int, 0, minimum=0, maximum=64,
                          help="mean-filter samples per sensor; 0 keeps the profile's"),
    "frame_rate_hz": Field(float, 100.0, minimum=1.0, maximum=1000.0, unit="Hz",
                           help="firmware frame rate"),
    "hard_iron_gauss": Field(list, [0.0, 0.0, 0.0], items=float, minimum=-2.0, maximum=2.0,
                             help="airframe hard iron in body axes"),
    "misalignment_deg": Field(list, [0.0, 0.0, 0.0], items=float, minimum=-10.0, maximum=10.0,
                              help="sensor board rotation about body x, y, z"),
}
CALIBRATION = {
    "accel": Field(bool, True, help="six-position accelerometer calibration"),
    "gyro": Field(bool, True, help="static gyro bias"),
    "mag": Field(bool, True, help="magnetometer min/max"),
    "face_hold_s": Field(float, 2.0, minimum=0.2, maximum=60.0, unit="s",
                         help="hold time per accelerometer face"),
    "gyro_still_s": Field(float, 4.0, minimum=0.1, maximum=600.0, unit="s",
                          help="still period for the gyro bias"),
    "mag_tumble_s": Field(float, 40.0, minimum=5.0, maximum=600.0, unit="s",
                          help="tumbling time for the magnetometer"),
}
RADIO = {
    "distance_m": Field((float, list), [100.0, 200.0], items=float, minimum=0.0,
                        maximum=2000.0, unit="m", help="ground distance(s) of the radio runs"),
    "packets": Field(int, 20_000, minimum=1, maximum=10_000_000,
                     help="telemetry packets per distance"),
    "retransmits": Field(int, 0, minimum=0, maximum=15,
                         help="auto-retransmit count (ARC); the paper's figures are per packet"),
}
PHASE = {
    "name": Field(str, help="phase name, used in the report"),
    "kind": Field(str, choices=PHASE_KINDS, help="motion of the phase"),
    "samples": Field(int, 0, minimum=0, maximum=10_000_000,
                     help="length in firmware frames (0: use duration_s)"),
    "duration_s": Field(float, 0.0, minimum=0.0, maximum=36_000.0, unit="s",
                        help="length in seconds (when samples = 0)"),
    "settle_s": Field(float, 0.0, minimum=0.0, maximum=600.0, unit="s",
                      help="start of the phase left out of its statistics"),
    "prepare_s": Field(float, 5.0, minimum=0.0, maximum=600.0, unit="s",
                       help="the board holds the phase's starting attitude this long first, "
                            "unrecorded (the filter converges after the move)"),
    "pitch_deg": Field(float, 0.0, minimum=-90.0, maximum=90.0, unit="deg",
                       help="held pitch (static, vibration)"),
    "roll_deg": Field(float, 0.0, minimum=-180.0, maximum=180.0, unit="deg",
                      help="held roll (static, vibration)"),
    "yaw_deg": Field(float, 0.0, minimum=-180.0, maximum=180.0, unit="deg",
                     help="held yaw (static, vibration)"),
    "axes": Field(list, ["pitch", "roll", "yaw"], items=str, item_choices=TURNTABLE_AXES,
                  help="turntable axes that swing"),
    "csv": Field(str, "", help="trajectory file (kind = 'trajectory'), relative to the scenario"),
    "burst_rate_hz": Field(float, 0.5, minimum=0.0, maximum=50.0, unit="Hz",
                           help="vibration bursts per second"),
    "burst_s": Field(float, 0.8, minimum=0.01, maximum=60.0, unit="s",
                     help="length of one vibration burst"),
    "vibration_accel_mps2": Field(float, 0.6, minimum=0.0, maximum=50.0, unit="m/s^2",
                                  help="peak linear acceleration in a burst"),
    "vibration_jitter_deg": Field(float, 0.35, minimum=0.0, maximum=10.0, unit="deg",
                                  help="peak angular jitter in a burst"),
    "vibration_hz": Field(list, [2.0, 8.0], items=float, minimum=0.01, maximum=500.0,
                          unit="Hz", help="(low, high) vibration frequency band"),
}


@dataclass(frozen=True)
class PhaseSpec:
    name: str
    kind: str
    samples: int
    duration_s: float
    settle_s: float
    prepare_s: float
    pitch_deg: float
    roll_deg: float
    yaw_deg: float
    axes: tuple[str, ...]
    csv: str
    burst_rate_hz: float
    burst_s: float
    vibration_accel_mps2: float
    vibration_jitter_deg: float
    vibration_hz: tuple[float, float]

    def frames(self, frame_rate_hz: float) -> int:
        """Length of the phase in firmware frames."""
        return self.samples or max(1, round(self.duration_s * frame_rate_hz))


@dataclass(frozen=True)
class Scenario:
    """A validated scenario; :func:`paper_bench` gives the default one."""

    seed: int = 0
    description: str = ""
    rig: dict[str, Any] = field(default_factory=lambda: _defaults(RIG))
    calibration: dict[str, Any] = field(default_factory=lambda: _defaults(CALIBRATION))
    radio: dict[str, Any] = field(default_factory=lambda: _defaults(RADIO))
    phases: tuple[PhaseSpec, ...] = ()
    faults: tuple[dict[str, Any], ...] = ()
    source: str = "<built-in>"

    @property
    def distances_m(self) -> list[float]:
        d = self.radio["distance_m"]
        return [float(x) for x in d] if isinstance(d, list) else [float(d)]

    def with_seed(self, seed: int) -> Scenario:
        check_value("--seed", "seed", TOP["seed"], seed)
        return replace(self, seed=seed)


def _defaults(schema: dict[str, Field]) -> dict[str, Any]:
    return {k: f.default for k, f in schema.items()}


def _phase(source: str, index: int, table: Any) -> PhaseSpec:
    values = validate_table(source, f"phase {index + 1}", table, PHASE)
    where = f"{source}: [phase {index + 1}]"
    if values["samples"] == 0 and values["duration_s"] == 0:
        raise ScenarioError(where, "set samples or duration_s (both are 0)")
    if values["kind"] == "trajectory" and not values["csv"]:
        raise ScenarioError(where, "kind = 'trajectory' needs csv = '<file>'")
    band = values["vibration_hz"]
    if len(band) != 2 or band[0] > band[1]:
        raise ScenarioError(where, f"vibration_hz = {band!r} is not allowed: [low, high] Hz")
    if not values["axes"]:
        raise ScenarioError(where, "axes = [] is not allowed: at least one turntable axis")
    values["axes"] = tuple(values["axes"])
    values["vibration_hz"] = (float(band[0]), float(band[1]))
    return PhaseSpec(**values)


def parse_scenario(data: dict[str, Any], source: str = "<scenario>",
                   fault_schema: Any = None) -> Scenario:
    """Validate a parsed TOML document."""
    tables = {"rig", "calibration", "radio", "phase", "fault"}
    top = {k: v for k, v in data.items() if k not in tables}
    top_values = validate_table(source, "", top, TOP)
    rig = validate_table(source, "rig", data.get("rig", {}), RIG)
    for key in ("hard_iron_gauss", "misalignment_deg"):
        if len(rig[key]) != 3:
            raise ScenarioError(f"{source}: [rig]", f"{key} = {rig[key]!r} is not allowed: "
                                                    "three numbers (x, y, z)")
    calibration = validate_table(source, "calibration", data.get("calibration", {}),
                                 CALIBRATION)
    radio = validate_table(source, "radio", data.get("radio", {}), RADIO)
    if isinstance(radio["distance_m"], list) and not radio["distance_m"]:
        raise ScenarioError(f"{source}: [radio]", "distance_m = [] is not allowed: "
                                                  "at least one distance")
    phases_raw = data.get("phase", [])
    if not isinstance(phases_raw, list):
        raise ScenarioError(f"{source}: [phase]", "phases are written [[phase]] (an array of "
                                                  "tables)")
    phases = tuple(_phase(source, i, t) for i, t in enumerate(phases_raw))
    names = [p.name for p in phases]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ScenarioError(f"{source}: [phase]", f"name {duplicates[0]!r} is used twice")
    faults_raw = data.get("fault", [])
    if not isinstance(faults_raw, list):
        raise ScenarioError(f"{source}: [fault]", "faults are written [[fault]]")
    faults = tuple(fault_schema(source, i, t) if fault_schema else t
                   for i, t in enumerate(faults_raw))
    return Scenario(top_values["seed"], top_values["description"], rig, calibration, radio,
                    phases, faults, source)


def load_scenario(path: str | Path, fault_schema: Any = None) -> Scenario:
    """Read and validate a scenario file; every problem is a one-line ScenarioError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(str(path), f"cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ScenarioError(str(path), "is not UTF-8 text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(str(path), f"malformed TOML: {exc}") from None
    return parse_scenario(data, str(path), fault_schema)


def paper_bench(quick: bool = False, seed: int = 0) -> Scenario:
    """The paper's whole bench (NOTES section 7); ``quick`` shortens every part."""
    frames = 1_000 if quick else 11_793
    turn_s = 4.0 if quick else 12.0

    def phase(name: str, kind: str, **values: Any) -> dict[str, Any]:
        return {"name": name, "kind": kind, **values}

    raw = {
        "seed": seed,
        "description": "Peng et al. 2015 bench" + (" (quick)" if quick else ""),
        # a small airframe's own magnetisation (motors, battery leads), so the magnetometer
        # calibration has an offset to remove, as in the paper's Fig. 2
        "rig": {"hard_iron_gauss": list(PAPER_AIRFRAME_HARD_IRON_GAUSS)},
        "calibration": {"face_hold_s": 1.0 if quick else 2.0,
                        "gyro_still_s": 1.0 if quick else 4.0,
                        "mag_tumble_s": 12.0 if quick else 40.0},
        "radio": {"distance_m": [100.0, 200.0], "packets": 2_000 if quick else 20_000},
        "phase": [
            phase("static", "static", samples=frames),
            phase("vibration", "vibration", samples=frames),
            phase("turntable-pitch", "turntable", axes=["pitch"], duration_s=turn_s,
                  settle_s=1.0),
            phase("turntable-roll", "turntable", axes=["roll"], duration_s=turn_s,
                  settle_s=1.0),
            phase("turntable-yaw", "turntable", axes=["yaw"], duration_s=turn_s, settle_s=1.0),
            phase("turntable-all", "turntable", duration_s=turn_s, settle_s=1.0),
        ],
    }
    return parse_scenario(raw, "<paper bench>")


def schema_docs() -> str:
    """Markdown tables of every scenario table's keys (for docs/scenarios.md)."""
    parts = [schema_markdown("top level", TOP), schema_markdown("[rig]", RIG),
             schema_markdown("[calibration]", CALIBRATION), schema_markdown("[radio]", RADIO),
             schema_markdown("[[phase]]", PHASE)]
    return "\n\n".join(parts)

"""The paper's reported figures (Peng et al. 2015, paper/NOTES.md section 7): what the report,
the timing audit and the suite compare the emulation's results with. No model uses them, except
the radio loss: the channel is calibrated to it, so it is read from the calibration's targets
(``emulator.radio.calibration.PAPER_TARGETS``), where it is written.
"""

from emulator.radio.calibration import PAPER_TARGETS

PAPER = {
    "static": {"pitch": (0.317, -0.152), "roll": (0.315, -0.151), "yaw": (1.392, 14.939)},
    "vibration": {"pitch": (0.530, -0.346), "roll": (0.591, -0.097), "yaw": (1.657, 13.715)},
    "acquisition_ms": 6.2, "fusion_ms": 0.96, "frame_rate_hz": 100.0,
    "radio_loss": {target.distance_m: target.loss for target in PAPER_TARGETS},
}

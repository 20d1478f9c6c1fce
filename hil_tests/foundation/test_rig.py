"""The paper rig's wiring."""

import pytest

from emulator.errors import ConfigError
from emulator.rigs import paper_rig
from emulator.seeds import component_rng


def test_paper_rig_boards_buses_and_pins():
    rig = paper_rig(seed=3)
    assert rig.uav.i2c(1) is not None and rig.uav.spi(0) is not None
    assert rig.ground.spi(0) is not None
    for name in ("NRF_CE", "NRF_IRQ", "ADXL_INT1", "L3G_DRDY", "HMC_DRDY"):
        rig.uav.pin(name)
    rig.ground.pin("NRF_CE")
    assert rig.uav.clock is rig.ground.clock is rig.world.clock is rig.clock
    assert rig.ground.uart(1).format.baud == 115_200


def test_ground_uart_reaches_the_pc_port():
    rig = paper_rig()
    rig.ground.uart(1).write(b"\xaa\x55")
    rig.ground.uart(1).flush()
    assert rig.pc_port.read() == b"\xaa\x55"


def test_component_streams_depend_only_on_seed_and_name():
    a = component_rng(7, "adxl345").standard_normal(4)
    b = component_rng(7, "adxl345").standard_normal(4)
    c = component_rng(7, "l3g4200d").standard_normal(4)
    assert (a == b).all() and not (a == c).all()
    with pytest.raises(ConfigError, match="seed=-1"):
        paper_rig(seed=-1)


def test_paper_rig_answers_smbus_calls_like_the_gy80():
    rig = paper_rig()
    bus = rig.uav.smbus(1)
    assert bytes(bus.read_i2c_block_data(0x1E, 0x0A, 3)) == b"H43"  # HMC5883L identification


def test_radio_channel_distance_is_settable():
    rig = paper_rig(distance_m=150.0)
    assert rig.channel.distance_m == 150.0
    rig.channel.distance_m = 200.0
    assert rig.channel.distance_m == 200.0

"""The nRF24L01's in-line paths hold to the general ones they stand for: a received payload's
store, a STATUS flag clear, a payload pop, a payload upload and a TX done set STATUS, FIFO_STATUS
and the IRQ pin as the change followed by ``_refresh`` does, from any state a change leaves
(nrf24l01.md §2.9 STATUS and the masks in CONFIG, §2.13 FIFO_STATUS)."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from emulator.chips import nrf24l01_regs as regs
from emulator.chips.nrf24l01 import _STANDBY_I, TxEntry
from emulator.clock import VirtualClock
from hil_tests.chips.test_nrf24l01_rig import ScriptedMedium, make_radio


def _radio_in(config: int, flags: int, tx: int, rx: list[int], reuse: bool):
    clock = VirtualClock()
    radio = make_radio(clock, ScriptedMedium(clock))
    chip = radio.chip
    values = chip.regs.values
    values[regs.CONFIG] = config
    values[regs.STATUS] |= flags
    chip._tx_fifo[:] = [TxEntry(bytes([i + 1])) for i in range(tx)]
    chip._rx_fifo[:] = [(pipe, b"\x01") for pipe in rx]
    chip._reuse = reuse
    chip._refresh()  # a consistent start: what every change leaves
    return radio


@given(st.integers(0, 0x7F), st.sampled_from([0, 0x10, 0x20, 0x30, 0x40, 0x70]),
       st.integers(0, regs.FIFO_DEPTH), st.lists(st.integers(0, 5), max_size=2),
       st.booleans(), st.integers(0, 5), st.binary(min_size=1, max_size=32))
def test_store_sets_what_the_append_and_refresh_set(config, flags, tx, rx, reuse, pipe, payload):
    fast = _radio_in(config, flags, tx, rx, reuse)
    general = _radio_in(config, flags, tx, rx, reuse)
    fast.chip._store(pipe, payload)
    general.chip._rx_fifo.append((pipe, payload))
    general.chip.stats.received += 1
    general.chip._refresh(raised=regs.RX_DR)
    assert fast.chip.regs.values == general.chip.regs.values
    assert fast.chip._rx_fifo == general.chip._rx_fifo
    assert fast.chip.irq_level == general.chip.irq_level
    assert (fast.irq.value, fast.irq.edges) == (general.irq.value, general.irq.edges)
    assert fast.chip.stats == general.chip.stats


@given(st.integers(0, 0x7F), st.sampled_from([0, 0x10, 0x20, 0x30, 0x40, 0x70]),
       st.integers(0, regs.FIFO_DEPTH), st.lists(st.integers(0, 5), max_size=3),
       st.booleans(), st.integers(0, 0x7F))
def test_status_clear_sets_what_the_clear_and_refresh_set(config, flags, tx, rx, reuse, clear):
    fast = _radio_in(config, flags, tx, rx, reuse)
    general = _radio_in(config, flags, tx, rx, reuse)
    fast.chip.write_register_bytes(regs.STATUS, 0, bytes([clear]))
    general.chip.regs.values[regs.STATUS] &= ~(clear & regs.STATUS_FLAGS)
    general.chip._refresh()
    assert fast.chip.regs.values == general.chip.regs.values
    assert fast.chip.irq_level == general.chip.irq_level
    assert (fast.irq.value, fast.irq.edges) == (general.irq.value, general.irq.edges)


@given(st.integers(0, 0x7F), st.sampled_from([0, 0x10, 0x20, 0x30, 0x40, 0x70]),
       st.integers(0, regs.FIFO_DEPTH), st.lists(st.integers(0, 5), max_size=3),
       st.booleans())
def test_payload_pop_sets_what_the_pop_and_refresh_set(config, flags, tx, rx, reuse):
    fast = _radio_in(config, flags, tx, rx, reuse)
    general = _radio_in(config, flags, tx, rx, reuse)
    fast.chip.pop_rx_payload()
    if general.chip._rx_fifo:
        del general.chip._rx_fifo[0]
        general.chip._refresh()
    assert fast.chip.regs.values == general.chip.regs.values
    assert fast.chip._rx_fifo == general.chip._rx_fifo
    assert fast.chip.irq_level == general.chip.irq_level
    assert (fast.irq.value, fast.irq.edges) == (general.irq.value, general.irq.edges)


@given(st.integers(0, 0x7F), st.sampled_from([0, 0x10, 0x20, 0x30, 0x40, 0x70]),
       st.integers(0, regs.FIFO_DEPTH - 1), st.lists(st.integers(0, 5), max_size=3),
       st.booleans(), st.binary(min_size=1, max_size=32))
def test_payload_upload_sets_what_the_upload_and_refresh_set(config, flags, tx, rx, reuse,
                                                            payload):
    fast = _radio_in(config & ~regs.PWR_UP, flags, tx, rx, reuse)
    general = _radio_in(config & ~regs.PWR_UP, flags, tx, rx, reuse)
    fast.chip.load_payload(regs.W_TX_PAYLOAD, payload)
    general.chip._tx_fifo.append(TxEntry(payload))
    general.chip._reuse = False
    general.chip._refresh()
    assert fast.chip.regs.values == general.chip.regs.values
    assert [e.payload for e in fast.chip._tx_fifo] == [e.payload for e in general.chip._tx_fifo]
    assert fast.chip._reuse is general.chip._reuse is False
    assert fast.chip.irq_level == general.chip.irq_level
    assert (fast.irq.value, fast.irq.edges) == (general.irq.value, general.irq.edges)


@given(st.integers(0, 0x7F), st.sampled_from([0, 0x10, 0x20, 0x30, 0x40, 0x70]),
       st.integers(0, regs.FIFO_DEPTH), st.lists(st.integers(0, 5), max_size=3),
       st.booleans(), st.booleans())
def test_tx_done_sets_what_the_fifo_step_and_refresh_set(config, flags, tx, rx, reuse, head):
    fast = _radio_in(config, flags, tx, rx, reuse)
    general = _radio_in(config, flags, tx, rx, reuse)
    for radio in (fast, general):  # the entry sent: the FIFO's head, or a reused one
        chip = radio.chip
        chip._tx_entry = chip._tx_fifo[0] if head and chip._tx_fifo else TxEntry(b"\x05")
    fast.chip._tx_done()
    chip = general.chip
    if not chip._reuse and chip._tx_fifo and chip._tx_fifo[0] is chip._tx_entry:
        del chip._tx_fifo[0]
    chip._tx_entry = None
    chip._phase = _STANDBY_I
    chip._refresh(raised=regs.TX_DS)
    assert fast.chip.regs.values == general.chip.regs.values
    assert len(fast.chip._tx_fifo) == len(general.chip._tx_fifo)
    assert fast.chip.mode == general.chip.mode == "standby_i"
    assert fast.chip.irq_level == general.chip.irq_level
    assert (fast.irq.value, fast.irq.edges) == (general.irq.value, general.irq.edges)

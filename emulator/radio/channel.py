"""The physical radio channel between nRF24L01+ radios: a :class:`~.air.Medium` with loss physics.

For every packet a radio transmits, each other attached radio receives, at the packet's last
bit, the packet's bits with the errors the physics gives them, and the power they arrived with:

1. Mean received power: P = P_tx + 2 G_ant - PL(d) (:mod:`.propagation`), with the packet's
   transmit power, the antenna gain of each end, and the distance of that pair of radios.
2. Block fading: P + 10 log10 g, one Rician power gain g per packet from the pair's fading
   process (:mod:`.fading`), shared by both directions, so an ACK sees its packet's channel.
3. Thermal noise: every bit is wrong independently with the receiver's BER at that power and
   data rate (:mod:`.receiver`): the steep cliff around the sensitivity.
4. Other users of the band: bits sampled while the receiver's RF channel is occupied by a
   foreign burst are random (:mod:`.interference`): the distance-independent floor.
5. Collisions between attached radios: bits of a packet overlapped, on the same RF channel, by
   another packet whose power is not at least the co-channel capture ratio C/I below it are
   random (datasheet section 5: 7 dB at 250 kbps, 12 dB at 1 Mbps, 11 dB at 2 Mbps).

The receiver applies its own channel, data-rate, address and CRC rules to what it gets, so a
corrupted packet fails its CRC rather than being dropped by fiat. Every radio receives every
packet, whatever it is tuned to: the channel cannot see a chip's registers, and the chip finds
nothing valid in a packet on another RF channel or rate. Errors in the preamble are not
modelled (the receiver locks onto the address).

Faults (:mod:`emulator.faults.radio`) listed in ``faults`` may override a pair's distance for a
packet and add spans of random bits to a delivery, on top of the physics.

The defaults of :class:`ChannelModel` are the calibration of :mod:`.calibration` to the
paper's configuration; see docs/radio-model.md for the derivation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType
from typing import NamedTuple, Protocol

import numpy as np

from ..clock import VirtualClock
from ..errors import ConfigError, check_range
from .air import AirPacket, AirReceiver
from .draws import UniformDraws
from .fading import FadingProcess, coherence_time_s
from .interference import OccupancyProcess
from .propagation import carrier_frequency_hz, path_loss_db, wavelength_m
from .receiver import bit_error_rate

_log, _log10 = math.log, math.log10

# Datasheet section 5: sensitivity at 0.1 % BER, and the co-channel C/I for an nRF-modulated
# interferer, per air data rate.
DATASHEET_SENSITIVITY_DBM = MappingProxyType({250_000: -94.0, 1_000_000: -85.0,
                                              2_000_000: -82.0})
DATASHEET_SENSITIVITY_BER = 1e-3
DATASHEET_CAPTURE_RATIO_DB = MappingProxyType({250_000: 7.0, 1_000_000: 12.0, 2_000_000: 11.0})


@dataclass(frozen=True)
class ChannelModel:
    """The channel's physical parameters (defaults: fitted by :func:`.calibration.calibrate`).

    * ``antenna_gain_dbi``: gain of each radio's antenna, both ends alike, including any
      external amplification and cable loss (fitted).
    * ``path_loss_exponent``, ``reference_distance_m``: log-distance law, free space up to d0.
    * ``rician_k_db``: line-of-sight to scattered power; ``-inf`` is Rayleigh fading.
    * ``relative_speed_m_s``: sets the coherence time; ``inf`` makes every packet's fade
      independent. It does not change the long-run loss, only how losses cluster.
    * ``interference_duty``: fraction of the time a receiver's RF channel is occupied by other
      users strong enough to swamp the link (fitted); ``interference_burst_s`` their mean burst.
    * ``sensitivity_dbm``, ``sensitivity_ber``: the receiver's BER anchor per data rate.
    * ``capture_ratio_db``: co-channel C/I per data rate, for collisions between attached radios.
    """

    antenna_gain_dbi: float = 0.8107
    path_loss_exponent: float = 2.0
    reference_distance_m: float = 1.0
    rician_k_db: float = 6.0
    relative_speed_m_s: float = 5.0
    interference_duty: float = 0.002908
    interference_burst_s: float = 1e-3
    sensitivity_dbm: Mapping[int, float] = field(
        default_factory=lambda: DATASHEET_SENSITIVITY_DBM)
    sensitivity_ber: float = DATASHEET_SENSITIVITY_BER
    capture_ratio_db: Mapping[int, float] = field(
        default_factory=lambda: DATASHEET_CAPTURE_RATIO_DB)

    def __post_init__(self) -> None:
        check_range("antenna_gain_dbi", self.antenna_gain_dbi, -30.0, 40.0, "dBi")
        check_range("path_loss_exponent", self.path_loss_exponent, 1.0, 6.0)
        check_range("reference_distance_m", self.reference_distance_m, 0.01, 1000.0, "m")
        if not (self.rician_k_db == -math.inf
                or (isinstance(self.rician_k_db, int | float)
                    and -40.0 <= self.rician_k_db <= 40.0)):
            raise ConfigError("rician_k_db", self.rician_k_db,
                              "-inf (Rayleigh) or a number from -40 dB to 40 dB")
        if not (isinstance(self.relative_speed_m_s, int | float)
                and 0.0 < self.relative_speed_m_s <= math.inf):
            raise ConfigError("relative_speed_m_s", self.relative_speed_m_s,
                              "a speed > 0 m/s, or inf for independent fades")
        check_range("interference_duty", self.interference_duty, 0.0, 0.99)
        check_range("interference_burst_s", self.interference_burst_s, 1e-6, 10.0, "s")
        check_range("sensitivity_ber", self.sensitivity_ber, 1e-9, 0.1)
        for name in ("sensitivity_dbm", "capture_ratio_db"):
            table = getattr(self, name)
            if not isinstance(table, Mapping) or set(table) != set(DATASHEET_SENSITIVITY_DBM):
                raise ConfigError(name, table, "a mapping with a value for each data rate "
                                  f"{sorted(DATASHEET_SENSITIVITY_DBM)} (bps)")
            object.__setattr__(self, name, MappingProxyType(dict(table)))

    def mean_rx_power_dbm(self, tx_power_dbm: float, distance_m: float, rf_channel: int) -> float:
        """P_tx + 2 G_ant - PL(d) at RF channel ``rf_channel``."""
        loss = path_loss_db(distance_m, carrier_frequency_hz(rf_channel),
                            self.path_loss_exponent, self.reference_distance_m)
        return tx_power_dbm + 2.0 * self.antenna_gain_dbi - loss

    def bit_error_rate(self, rx_power_dbm: float, data_rate_bps: int) -> float:
        return bit_error_rate(rx_power_dbm, self.sensitivity_dbm[data_rate_bps],
                              self.sensitivity_ber)


MODEL_PARAMETERS = tuple(f.name for f in fields(ChannelModel))


Seed = np.random.SeedSequence | np.random.Generator | int


def seed_sequence(rng: Seed) -> np.random.SeedSequence:
    """The root seed of a channel: a SeedSequence as given, a Generator's own, or an int's."""
    if isinstance(rng, np.random.SeedSequence):
        return rng
    if isinstance(rng, np.random.Generator):
        return rng.bit_generator.seed_seq
    if isinstance(rng, int) and not isinstance(rng, bool) and rng >= 0:
        return np.random.SeedSequence(rng)
    raise ConfigError("rng", rng, "a numpy SeedSequence, a numpy Generator or an int >= 0")


class ChannelFault(Protocol):
    """A fault of the air, consulted for every delivery while installed."""

    def distance_m(self, packet: AirPacket, receiver: AirReceiver, distance_m: float) -> float:
        """The distance to use for ``packet`` reaching ``receiver``."""

    def corrupt_spans(self, packet: AirPacket, receiver: AirReceiver, receiver_index: int,
                      spans: list[tuple[float, float]]) -> None:
        """Append time spans (ns) in which ``receiver`` gets random bits of ``packet``."""


@dataclass
class ChannelStats:
    """What the channel has carried: one delivery per receiver per transmission."""

    transmissions: int = 0
    deliveries: int = 0
    corrupted: int = 0
    interference_hits: int = 0
    collisions: int = 0


class _Arrival(NamedTuple):
    """One packet as it reaches one receiver (``errors``: the bit-error stream of the link from
    its sender to that receiver; ``end_ns``: the packet's, kept as a field of its own because
    every later delivery at that receiver compares it). A named tuple, built from its fields'
    tuple in C (``_new_tuple``): one is made per packet and receiver."""

    packet: AirPacket
    errors: UniformDraws
    power_dbm: float
    end_ns: int


_new_tuple = tuple.__new__


class _Node:
    """An attached radio with what only its location knows: arrivals and foreign occupancy,
    and the other radios its packets reach, each with the key of the pair and the bit-error
    stream of the link to it (``peers``: set by :meth:`RadioChannel.attach` for every node
    whenever a radio is attached, the only change of who is on the channel)."""

    __slots__ = ("arrivals", "index", "occupancy", "peers", "radio")

    def __init__(self, radio: AirReceiver, index: int) -> None:
        self.radio = radio
        self.index = index
        self.arrivals: list[_Arrival] = []
        self.occupancy: dict[int, OccupancyProcess] = {}
        self.peers: tuple[tuple[_Node, tuple[int, int], UniformDraws], ...] = ()


# Sub-stream keys under the channel's SeedSequence: fading per pair, bit errors per direction,
# foreign occupancy per receiver and RF channel.
_FADING, _ERRORS, _OCCUPANCY = 0, 1, 2
_MEAN_POWER_ENTRIES = 256  # mean powers kept (a few per link unless a fault moves the radios)


class RadioChannel:
    """The air between attached radios (see the module docstring for the physics).

    ``distance_m`` is the distance of every pair without an override (:meth:`set_distance`);
    model parameters are given as keywords (names of :class:`ChannelModel` fields) or as a whole
    ``model``.
    """

    def __init__(self, clock: VirtualClock, rng: Seed, *,
                 distance_m: float = 100.0, model: ChannelModel | None = None,
                 **parameters: float) -> None:
        unknown = sorted(set(parameters) - set(MODEL_PARAMETERS))
        if unknown:
            raise ConfigError(unknown[0], parameters[unknown[0]],
                              f"a channel model parameter: one of {', '.join(MODEL_PARAMETERS)}")
        self.clock = clock
        self._mean_power: dict[tuple[float, float, int], float] = {}
        self.model = replace(model or ChannelModel(), **parameters)
        self._seed = seed_sequence(rng)
        self.distance_m = distance_m
        self._nodes: list[_Node] = []
        self._node_of: dict[int, _Node] = {}
        self._pair_distance: dict[tuple[int, int], float] = {}
        self._fading: dict[tuple[int, int], FadingProcess] = {}
        self._errors: dict[tuple[int, int], UniformDraws] = {}
        self._longest_ns = 0
        self.stats = ChannelStats()
        self.faults: list[ChannelFault] | None = None

    # -- configuration ----------------------------------------------------------------------------
    @property
    def model(self) -> ChannelModel:
        """The physical parameters; setting a new model forgets the mean powers it gave."""
        return self._model

    @model.setter
    def model(self, model: ChannelModel) -> None:
        self._model = model
        self._mean_power = {}

    def _mean_rx_power_dbm(self, tx_power_dbm: float, distance_m: float, rf_channel: int) -> float:
        """The model's mean received power, computed once per (power, distance, RF channel): a
        pure function of those and the model, which is all the key and the cache hold. A fault
        may move a pair every packet, so the cache starts over when it is full."""
        key = (tx_power_dbm, distance_m, rf_channel)
        cache = self._mean_power
        power = cache.get(key)
        if power is None:
            if len(cache) >= _MEAN_POWER_ENTRIES:
                cache.clear()
            power = cache[key] = self._model.mean_rx_power_dbm(*key)
        return power

    @property
    def distance_m(self) -> float:
        """Distance of every pair of radios without an override, in metres."""
        return self._distance_m

    @distance_m.setter
    def distance_m(self, value: float) -> None:
        check_range("distance_m", value, 0.01, 1e6, "m")
        self._distance_m = float(value)

    def add_fault(self, fault: ChannelFault) -> None:
        self.faults = [*(self.faults or ()), fault]

    def remove_fault(self, fault: ChannelFault) -> None:
        remaining = [f for f in self.faults or () if f is not fault]
        self.faults = remaining or None

    def attached(self, radio: object) -> bool:
        """Whether ``radio`` is attached to this channel."""
        return id(radio) in self._node_of

    def attach(self, radio: AirReceiver) -> None:
        if id(radio) in self._node_of:
            raise ConfigError("radio", radio, "a radio not yet attached to this channel")
        node = _Node(radio, len(self._nodes))
        self._nodes.append(node)
        self._node_of[id(radio)] = node
        for each in self._nodes:
            each.peers = tuple((other, self._pair_key(each, other), self._errors_of(each, other))
                               for other in self._nodes if other is not each)

    def _node(self, radio: object, argument: str) -> _Node:
        node = self._node_of.get(id(radio))
        if node is None:
            raise ConfigError(argument, radio, "a radio attached to this channel")
        return node

    @staticmethod
    def _pair_key(a: _Node, b: _Node) -> tuple[int, int]:
        return (a.index, b.index) if a.index < b.index else (b.index, a.index)

    def set_distance(self, radio_a: AirReceiver, radio_b: AirReceiver,
                     distance_m: float | None) -> None:
        """Distance of one pair (``None``: back to the channel's ``distance_m``)."""
        a, b = self._node(radio_a, "radio_a"), self._node(radio_b, "radio_b")
        if a is b:
            raise ConfigError("radio_b", radio_b, "a radio other than radio_a")
        key = self._pair_key(a, b)
        if distance_m is None:
            self._pair_distance.pop(key, None)
            return
        check_range("distance_m", distance_m, 0.01, 1e6, "m")
        self._pair_distance[key] = float(distance_m)

    def distance_between(self, radio_a: AirReceiver, radio_b: AirReceiver) -> float:
        key = self._pair_key(self._node(radio_a, "radio_a"), self._node(radio_b, "radio_b"))
        return self._pair_distance.get(key, self._distance_m)

    # -- random streams -----------------------------------------------------------------------
    def _draws(self, *key: int) -> UniformDraws:
        root = self._seed
        return UniformDraws(np.random.SeedSequence(root.entropy,
                                                   spawn_key=(*root.spawn_key, *key)))

    def _errors_of(self, sender: _Node, receiver: _Node) -> UniformDraws:
        """The bit-error stream of the link from ``sender`` to ``receiver`` (made once: a new
        stream draws nothing until its first delivery, so when it is made does not matter)."""
        link = (sender.index, receiver.index)
        errors = self._errors.get(link)
        if errors is None:
            errors = self._errors[link] = self._draws(_ERRORS, *link)
        return errors

    def _fading_of(self, key: tuple[int, int], rf_channel: int) -> FadingProcess:
        process = self._fading.get(key)
        if process is None:
            model = self.model
            wavelength = wavelength_m(carrier_frequency_hz(rf_channel))
            coherence_ns = coherence_time_s(model.relative_speed_m_s, wavelength) * 1e9
            process = FadingProcess(model.rician_k_db, coherence_ns, self._draws(_FADING, *key))
            self._fading[key] = process
        return process

    def _occupancy_of(self, node: _Node, rf_channel: int) -> OccupancyProcess:
        process = node.occupancy.get(rf_channel)
        if process is None:
            model = self.model
            process = OccupancyProcess(model.interference_duty, model.interference_burst_s * 1e9,
                                       self._draws(_OCCUPANCY, node.index, rf_channel))
            node.occupancy[rf_channel] = process
        return process

    # -- the air ------------------------------------------------------------------------------
    def transmit(self, packet: AirPacket) -> None:
        """Carry ``packet`` to every other attached radio; each receives it at ``packet.end_ns``."""
        sender = self._node_of.get(id(packet.sender))
        if sender is None:
            sender = self._node(packet.sender, "packet.sender")  # (raises)
        if packet.data_rate_bps not in self._model.sensitivity_dbm:
            raise ConfigError("packet.data_rate_bps", packet.data_rate_bps,
                              f"one of {sorted(self._model.sensitivity_dbm)}")
        if not 0 < packet.nbits <= 8 * len(packet.bits):
            raise ConfigError("packet.nbits", packet.nbits,
                              f"from 1 to 8 x len(bits) = {8 * len(packet.bits)}")
        self.stats.transmissions += 1
        duration_ns = packet.duration_ns
        if duration_ns > self._longest_ns:
            self._longest_ns = duration_ns
        start_ns = packet.start_ns
        end_ns = start_ns + duration_ns
        now_ns = self.clock.now_ns
        due_ns = end_ns if end_ns > now_ns else now_ns
        rf_channel = packet.rf_channel
        tx_power_dbm = packet.tx_power_dbm
        fading = self._fading
        for node, key, errors in sender.peers:
            distance = self._pair_distance.get(key, self._distance_m)
            if self.faults is not None:
                for fault in self.faults:
                    distance = fault.distance_m(packet, node.radio, distance)
            process = fading.get(key)
            if process is None:
                process = self._fading_of(key, rf_channel)
            gain = process.power_gain(start_ns)
            mean = self._mean_power.get((tx_power_dbm, distance, rf_channel))
            if mean is None:
                mean = self._mean_rx_power_dbm(tx_power_dbm, distance, rf_channel)
            # (max(gain, 1e-300) as a comparison: the same value, NaN included)
            power = mean + 10.0 * _log10(1e-300 if gain < 1e-300 else gain)
            arrival = _new_tuple(_Arrival, (packet, errors, power, end_ns))
            node.arrivals.append(arrival)
            self.clock.call_at(due_ns, self._deliver, node, arrival)

    def _deliver(self, node: _Node, arrival: _Arrival) -> None:
        packet = arrival.packet
        model = self._model
        forget_ns = self.clock.now_ns - self._longest_ns
        arrivals = node.arrivals
        # arrivals that ended before any packet still on air began cannot collide any more;
        # the usual list is this arrival alone, which is kept as it is, or the one before and
        # this one, of which the first has gone (the filter's result, without a loop)
        count = len(arrivals)
        if count == 2 and arrivals[0].end_ns <= forget_ns < arrivals[1].end_ns:
            node.arrivals = [arrivals[1]]
        elif count != 1 or arrivals[0].end_ns <= forget_ns:
            node.arrivals = [a for a in arrivals if a.end_ns > forget_ns]
        errors = arrival.errors
        total = 8 * len(packet.bits)
        nbits = packet.nbits
        rate = packet.data_rate_bps
        start_ns = packet.start_ns
        end_ns = arrival.end_ns
        mask = noise_error_mask(errors, nbits, total,
                                bit_error_rate(arrival.power_dbm, model.sensitivity_dbm[rate],
                                               model.sensitivity_ber))
        occupancy = node.occupancy.get(packet.rf_channel)
        if occupancy is None:
            occupancy = self._occupancy_of(node, packet.rf_channel)
        spans = occupancy.busy_spans(start_ns, end_ns, forget_ns)
        if spans:
            self.stats.interference_hits += 1
        capture_db = model.capture_ratio_db[rate]
        collided = False
        for other in node.arrivals:
            rival = other.packet
            if (other is arrival or rival.rf_channel != packet.rf_channel
                    or other.end_ns <= start_ns or rival.start_ns >= end_ns):
                continue
            if arrival.power_dbm - other.power_dbm < capture_db:
                spans.append((rival.start_ns, other.end_ns))
                collided = True
        if collided:
            self.stats.collisions += 1
        if self.faults is not None:
            for fault in self.faults:
                fault.corrupt_spans(packet, node.radio, node.index, spans)
        if spans:
            bit_ns = 1e9 / rate
            for span_start, span_end in spans:
                mask = randomise_span(mask, errors, start_ns + packet.preamble_bits * bit_ns,
                                      bit_ns, nbits, total, span_start, span_end)
        self.stats.deliveries += 1
        bits = packet.bits
        if mask:
            self.stats.corrupted += 1
            bits = (int.from_bytes(bits, "big") ^ mask).to_bytes(len(bits), "big")
        node.radio.on_air(packet, bits, arrival.power_dbm)


def noise_error_mask(draws: UniformDraws, nbits: int, total: int, ber: float) -> int:
    """XOR mask of independent bit errors with probability ``ber`` over the first ``nbits`` of a
    ``total``-bit big-endian word: the gaps between errors are geometric, so an error-free
    packet costs one draw."""
    if ber <= 0.0:
        return 0
    step = math.log1p(-ber)
    open_uniform = draws.open_uniform
    mask = 0
    i = -1
    while True:
        gap = _log(open_uniform()) / step
        if gap >= nbits - i:
            return mask
        i += 1 + int(gap)
        if i >= nbits:
            return mask
        mask |= 1 << (total - 1 - i)


def randomise_span(mask: int, draws: UniformDraws, first_bit_ns: float, bit_ns: float,
                   nbits: int, total: int, span_start: float, span_end: float) -> int:
    """Make the bits whose centre falls in [span_start, span_end) fair coin tosses."""
    lo = max(0, math.ceil((span_start - first_bit_ns) / bit_ns - 0.5))
    hi = min(nbits, math.ceil((span_end - first_bit_ns) / bit_ns - 0.5))
    if hi <= lo:
        return mask
    width = hi - lo
    shift = total - hi
    field_mask = ((1 << width) - 1) << shift
    return (mask & ~field_mask) | (draws.bits(width) << shift)

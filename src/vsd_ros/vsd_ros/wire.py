"""CDR encoding and decoding of the 1 kHz topics without rclpy's message objects (no rclpy
import: the ROS-free tools can use it too).

Why: in rclpy every message crossing a topic is converted between a Python object and C
(``convert_from_py`` / ``convert_to_py``, plus a Python ``__init__`` per nested message). In
the lockstep loop that costs more than the physics and the control law together (a JointState
/ EffortCommand ping-pong in one process: ~20 k round trips/s with objects, ~60 k/s with
serialized bytes, measured on the 2-core dev machine). The nodes therefore publish
``bytes`` built here and subscribe with ``raw=True``; the wire format is the standard one
(XCDR1 little-endian, what rmw_fastrtps sends), so every other subscriber, the recorder and
``ros2 topic echo`` see ordinary messages.

Every encoder and decoder works through the :class:`vsd_ros.cdr.Layout` of its message,
derived from the installed definition (:mod:`vsd_ros.msgdefs`) -- the same layout machinery
the bag analysis decodes columns with:

- :class:`JointStateEncoder`, :class:`EffortCommandEncoder` and :class:`TFMessageEncoder`
  encode sensor_msgs/JointState, vsd_msgs/EffortCommand and tf2_msgs/TFMessage with fixed
  names (one ``struct.pack`` each);
- :class:`JointStateDecoder` and :class:`EffortCommandDecoder` return read-only views with the
  attribute names of the messages (``msg.header.stamp.sec``, ``msg.name``, ``msg.position``
  ...), the float arrays as tuples (rclpy gives array.array). A message whose strings or
  lengths differ from the previous one's gets its layout derived again.

Decoders raise :class:`WireError` on anything they do not understand; called as functions they
hand such bytes to the ``fallback`` they were given (the nodes pass rclpy's
``deserialize_message``), so a valid message is never refused because of this module.

The compiled codecs (issue 21): :func:`compiled` gives, for a ``JointStateEncoder`` or
``EffortCommandEncoder``, the C codec of its layout (``vsd_ros/_wire.c``, built by colcon):
``encode(sec, nanosec, *arrays)`` writes the same bytes as the Python encoder, taking numpy
float64 arrays as they are (MjData's, no list per step), and ``decode_into(data, *arrays)``
reads a message of exactly that layout into preallocated arrays, the same numbers as the Python
decoders' :meth:`~_Decoder.decode_into` (None for any other layout: decode that one the Python
way). The Python classes stay the reference; tests/test_fast_wire.py holds the two equal
byte for byte. Without the built extension :func:`compiled` is None and
:data:`COMPILED_MISSING` says why.
"""
from __future__ import annotations

import struct

from vsd_ros import cdr, msgdefs

try:
    from vsd_ros import _wire
    COMPILED_MISSING = None
except ImportError as exc:          # a source tree without `colcon build`: the Python codecs
    _wire = None
    COMPILED_MISSING = f'vsd_ros._wire not built ({exc}): using the Python CDR codecs (slower)'

ENCAPSULATION = cdr.ENCAPSULATION
JOINT_STATE = 'sensor_msgs/msg/JointState'
EFFORT_COMMAND = 'vsd_msgs/msg/EffortCommand'
TF_MESSAGE = 'tf2_msgs/msg/TFMessage'
_STAMP = ('header.stamp.sec', 'header.stamp.nanosec')


class WireError(ValueError):
    """The bytes are not a message of the expected layout."""


def header_stamp(data):
    """(sec, nanosec) of the CDR bytes of a message whose first field is a std_msgs/Header (its
    stamp: the 8 bytes after the 4-byte encapsulation), None if too short or not CDR. For a
    1 kHz subscriber that needs only the time of most messages (the goal node)."""
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        return None
    return struct.unpack_from('<iI' if data[1] else '>iI', data, 4)


def layout(msgtype, data=None, **variable):
    """The :class:`vsd_ros.cdr.Layout` of ``msgtype`` from its installed definition; the
    variable parts from the example ``data`` or as ``strings=``, ``lengths=`` (see
    :func:`vsd_ros.cdr.layout`)."""
    definitions = msgdefs.default()
    msgtype = definitions.ensure(msgtype)
    return cdr.layout(definitions.typestore, msgtype, data, **variable)


def _named_arrays(msgtype, names, frame_id, arrays):
    """The layout of header + ``names`` (string[]) + float64[len(names)] ``arrays``."""
    return layout(msgtype, strings={'header.frame_id': frame_id, 'name': list(names)},
                  lengths={a: len(names) for a in arrays})


class JointStateEncoder:
    """sensor_msgs/JointState with fixed joint names and n-element arrays."""

    arrays = ('position', 'velocity', 'effort')

    def __init__(self, names, frame_id=''):
        self.layout = _named_arrays(JOINT_STATE, names, frame_id, self.arrays)
        self._pack = self.layout.packer([*_STAMP, *self.arrays]).pack
        self.n = len(names)

    def encode(self, ns, position, velocity, effort):
        """Bytes of the message stamped ``ns`` (integer ns); sequences of n floats each."""
        sec, nanosec = divmod(ns, 1_000_000_000)
        return self._pack(sec, nanosec, position, velocity, effort)


class EffortCommandEncoder:
    """vsd_msgs/EffortCommand (header, name[], effort[]) with fixed joint names."""

    arrays = ('effort',)

    def __init__(self, names, frame_id=''):
        self.layout = _named_arrays(EFFORT_COMMAND, names, frame_id, self.arrays)
        self._pack = self.layout.packer([*_STAMP, *self.arrays]).pack
        self.n = len(names)

    def encode(self, sec, nanosec, effort):
        """Bytes of the command stamped (sec, nanosec); ``effort``: n floats, N m."""
        return self._pack(sec, nanosec, effort)


def compiled(encoder):
    """The C codec (``vsd_ros._wire.Codec``) of ``encoder``'s layout (a
    :class:`JointStateEncoder` or :class:`EffortCommandEncoder`: header, fixed names, float64
    arrays ``encoder.arrays``), None if the extension is not built (:data:`COMPILED_MISSING`)."""
    if _wire is None:
        return None
    lay = encoder.layout
    template = lay.packer([]).pack()            # the strings and lengths, zero numbers
    arrays = []
    for path in encoder.arrays:
        offset, dtype, shape = lay.fields[path]
        if dtype != '<f8' or len(shape) != 1:
            raise ValueError(f'{lay.msgtype}.{path}: not a float64 array')
        arrays.append((offset, shape[0]))
    return _wire.Codec(template, [(off, len(raw)) for off, raw in lay.fixed], arrays)


class TFMessageEncoder:
    """tf2_msgs/TFMessage of fixed ``(parent, child)`` frame pairs, all with one stamp.

    Each TransformStamped is header (stamp, frame_id = parent), child_frame_id, translation
    (x, y, z) m and rotation (x, y, z, w): geometry_msgs' order, not vsd's ``[w, x, y, z]``.
    """

    def __init__(self, pairs):
        strings = {}
        items = []
        for i, (parent, child) in enumerate(pairs):
            t = f'transforms[{i}]'
            strings[f'{t}.header.frame_id'], strings[f'{t}.child_frame_id'] = parent, child
            items += [f'{t}.header.stamp.sec', f'{t}.header.stamp.nanosec',
                      (f'{t}.transform.translation.x', f'{t}.transform.rotation.w')]
        self.n = len(pairs)
        self.layout = layout(TF_MESSAGE, strings=strings, lengths={'transforms': self.n})
        self._pack = self.layout.packer(items).pack

    def encode(self, ns, translations, rotations_xyzw):
        """Bytes of the message stamped ``ns`` (integer ns); ``translations`` (n, 3) m,
        ``rotations_xyzw`` (n, 4) unit quaternions ``x, y, z, w``."""
        sec, nanosec = divmod(ns, 1_000_000_000)
        values = []
        for t, r in zip(translations, rotations_xyzw):
            values += (sec, nanosec, (*t, *r))
        return self._pack(*values)


# ---- decoding ------------------------------------------------------------------------------
class Stamp:
    """builtin_interfaces/Time as read from the wire."""
    __slots__ = ('sec', 'nanosec')

    def __init__(self, sec, nanosec):
        self.sec, self.nanosec = sec, nanosec


class Header:
    """std_msgs/Header as read from the wire."""
    __slots__ = ('stamp', 'frame_id')

    def __init__(self, stamp, frame_id):
        self.stamp, self.frame_id = stamp, frame_id


class JointStateView:
    """A decoded sensor_msgs/JointState: same attribute names, float arrays as tuples."""
    __slots__ = ('header', 'name', 'position', 'velocity', 'effort')


class EffortCommandView:
    """A decoded vsd_msgs/EffortCommand: same attribute names, effort as a tuple."""
    __slots__ = ('header', 'name', 'effort')


class _Decoder:
    """Decodes messages of one type through the layout of the last one; a message whose size,
    strings or lengths differ gets its layout derived again (the first one too)."""

    msgtype = ''
    arrays = ()

    def __init__(self, fallback=None):
        self._fallback = fallback
        self._layout = None
        self._slices = None

    def __call__(self, data):
        """``decode(data)``; on :class:`WireError` the ``fallback(data)`` given at construction
        (the nodes pass rclpy's ``deserialize_message``, so a valid message is never refused)."""
        try:
            return self.decode(data)
        except WireError:
            if self._fallback is None:
                raise
            return self._fallback(data)

    def _values(self, data):
        """(layout, the numbers of ``data``, slices of the arrays among them)."""
        lay = self._layout
        if lay is None or not lay.matches(data):
            try:
                lay = layout(self.msgtype, data)
            except (cdr.LayoutError, LookupError) as exc:   # LookupError: no definition
                raise WireError(f'not a {self.msgtype}: {exc}') from None
            self._layout = lay
            self._slices = [slice(*lay.index[a]) for a in self.arrays]
        return lay, lay.numbers.unpack_from(data), self._slices

    def _header(self, lay, values):
        return Header(Stamp(values[0], values[1]), lay.strings['header.frame_id'])

    def decode_into(self, data, *arrays):
        """The stamp ``(sec, nanosec)`` of ``data``, its float arrays (this decoder's
        ``arrays`` order) written into ``arrays`` (float64, of their lengths); WireError as
        :meth:`decode`. The reference of the compiled codec's ``decode_into``."""
        _, values, slices = self._values(data)
        if len(arrays) != len(slices):
            raise TypeError(f'decode_into takes data and {len(slices)} arrays')
        for out, s in zip(arrays, slices):
            out[:] = values[s]
        return values[0], values[1]


class JointStateDecoder(_Decoder):
    """``decode(data)`` -> :class:`JointStateView`; one decoder per subscription."""

    msgtype = JOINT_STATE
    arrays = ('position', 'velocity', 'effort')

    def decode(self, data):
        lay, values, (p, v, e) = self._values(data)
        m = JointStateView()
        m.header = self._header(lay, values)
        m.name = lay.strings['name']
        m.position, m.velocity, m.effort = values[p], values[v], values[e]
        return m


class EffortCommandDecoder(_Decoder):
    """``decode(data)`` -> :class:`EffortCommandView`; one decoder per subscription."""

    msgtype = EFFORT_COMMAND
    arrays = ('effort',)

    def decode(self, data):
        lay, values, (e,) = self._values(data)
        m = EffortCommandView()
        m.header = self._header(lay, values)
        m.name = lay.strings['name']
        m.effort = values[e]
        return m

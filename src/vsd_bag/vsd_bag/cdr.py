"""Columnar CDR decoding with numpy (ROS-free).

A ROS 2 message is CDR (XCDR1, little endian, 8-byte alignment for 8-byte primitives,
alignment counted from byte 4, after the encapsulation header). When the variable-length
parts of a type (strings, sequence lengths) are the same in every message of a topic -- a
``JointState`` with the same seven names, a ``ControllerState`` with seven-element torque
arrays -- every numeric field sits at the same byte offset in every message. :func:`layout`
walks one example message once to find those offsets; :meth:`Layout.decode` then reads a
block of N messages (an N x size byte matrix) into one array per field, after checking that
the strings and lengths of all N match the example's.
"""

import struct

import numpy as np
from rosbags.typesys.base import Nodetype

_PRIMITIVES = {
    'bool': '?', 'byte': 'u1', 'char': 'u1', 'int8': 'i1', 'uint8': 'u1',
    'int16': '<i2', 'uint16': '<u2', 'int32': '<i4', 'uint32': '<u4',
    'int64': '<i8', 'uint64': '<u8', 'float32': '<f4', 'float64': '<f8',
}
CDR_LE = b'\x00\x01'


class LayoutError(ValueError):
    """The messages do not share one fixed layout (use a generic decoder instead)."""


class Layout:
    """Byte offsets of the numeric fields of one message type with fixed variable parts.

    ``fields``: ``{path: (offset, dtype, shape)}``, e.g. ``'position': (64, '<f8', (7,))``;
    ``strings``: ``{path: value}`` of the example; ``size``: bytes per message.
    """

    def __init__(self, msgtype, size, fields, strings, structure):
        self.msgtype, self.size = msgtype, size
        self.fields, self.strings = fields, strings
        self._structure = np.asarray(structure, dtype=np.intp)
        self._expected = None

    def check(self, rows):
        """Raise LayoutError unless every row's strings and lengths equal the example's."""
        if rows.ndim != 2 or rows.shape[1] != self.size:
            raise LayoutError(f'{self.msgtype}: message size differs from {self.size} bytes')
        if len(rows) and len(self._structure):
            bad = rows[:, self._structure] != self._expected
            if bad.any():
                first = int(np.flatnonzero(bad.any(axis=1))[0])
                raise LayoutError(f'{self.msgtype}: message {first} has other strings or '
                                  'sequence lengths than the first')

    def allocate(self, n, paths=None):
        """Empty output arrays ``{path: (n, *shape)}`` for :meth:`decode_into`."""
        paths = list(self.fields) if paths is None else paths
        unknown = [p for p in paths if p not in self.fields]
        if unknown:
            raise KeyError(f'{self.msgtype} has no numeric field {", ".join(unknown)}')
        return {p: np.empty((n,) + tuple(self.fields[p][2]), self.fields[p][1]) for p in paths}

    def decode_into(self, rows, out, pos=0):
        """Decode ``rows`` (uint8, N x size) into ``out[path][pos:pos + N]`` for each path."""
        self.check(rows)
        n = len(rows)
        for path, target in out.items():
            offset, dtype, shape = self.fields[path]
            width = int(np.prod(shape, dtype=np.int64)) * np.dtype(dtype).itemsize if shape \
                else np.dtype(dtype).itemsize
            if width == 0:
                continue
            col = np.ascontiguousarray(rows[:, offset:offset + width]).view(dtype)
            target[pos:pos + n] = col.reshape((n,) + tuple(shape))

    def decode(self, rows, paths=None):
        """``{path: array}`` of N messages in ``rows`` (uint8, N x size), each (N, *shape)."""
        out = self.allocate(len(rows), paths)
        self.decode_into(rows, out)
        return out


def layout(typestore, msgtype, data):
    """The :class:`Layout` of ``msgtype`` found by walking the example message ``data``."""
    data = bytes(data)
    if data[:2] != CDR_LE:
        raise LayoutError(f'{msgtype}: not little-endian CDR (header {data[:4].hex()})')
    walker = _Walker(typestore, data)
    end = walker.walk(msgtype, 4, '')
    if end > len(data) or len(data) - end > 8:
        raise LayoutError(f'{msgtype}: walked {end} bytes of a {len(data)}-byte message')
    result = Layout(msgtype, len(data), walker.fields, walker.strings, walker.structure)
    result._expected = np.frombuffer(data, np.uint8)[result._structure]
    return result


class _Walker:
    def __init__(self, typestore, data):
        self.typestore, self.data = typestore, data
        self.fields, self.strings, self.structure = {}, {}, []

    @staticmethod
    def _align(pos, size):
        return 4 + ((pos - 4 + size - 1) // size) * size

    def _u32(self, pos):
        if pos + 4 > len(self.data):
            raise LayoutError('message ends inside a length field')
        self.structure.extend(range(pos, pos + 4))
        return struct.unpack_from('<I', self.data, pos)[0]

    def _string(self, pos):
        pos = self._align(pos, 4)
        n = self._u32(pos)
        pos += 4
        if pos + n > len(self.data):
            raise LayoutError('message ends inside a string')
        self.structure.extend(range(pos, pos + n))
        return pos + n, self.data[pos:pos + n].rstrip(b'\x00').decode('utf-8', 'replace')

    def _primitive(self, pos, path, typ, count=None):
        dtype = _PRIMITIVES[typ]
        size = np.dtype(dtype).itemsize
        if count == 0:
            self.fields[path] = (pos, dtype, (0,))
            return pos
        pos = self._align(pos, size)
        self.fields[path] = (pos, dtype, () if count is None else (count,))
        return pos + size * (1 if count is None else count)

    def walk(self, msgtype, pos, prefix):
        _, fields = self.typestore.fielddefs[msgtype]
        for name, (kind, detail) in fields:
            path = f'{prefix}.{name}' if prefix else name
            pos = self._field(pos, path, kind, detail)
        return pos

    def _field(self, pos, path, kind, detail):
        if kind == Nodetype.BASE:
            if detail[0] == 'string' or detail[0] == 'wstring':
                pos, self.strings[path] = self._string(pos)
                return pos
            return self._primitive(pos, path, detail[0])
        if kind == Nodetype.NAME:
            return self.walk(detail, pos, path)
        (subkind, subdetail), bound = detail
        if kind == Nodetype.ARRAY:
            count = bound
        else:
            pos = self._align(pos, 4)
            count = self._u32(pos)
            pos += 4
        if subkind == Nodetype.BASE and subdetail[0] not in ('string', 'wstring'):
            return self._primitive(pos, path, subdetail[0], count)
        values = []
        for i in range(count):
            if subkind == Nodetype.BASE:
                pos, value = self._string(pos)
                values.append(value)
            else:
                pos = self.walk(subdetail, pos, f'{path}[{i}]')
        if subkind == Nodetype.BASE:
            self.strings[path] = values
        return pos

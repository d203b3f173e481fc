"""rosbag2 MCAP bag reader (ROS-free).

Opens a bag directory (``metadata.yaml`` + ``.mcap``) or an ``.mcap`` file, checks it is a
complete MCAP file with a summary, and gives

- :meth:`BagReader.messages`: ``(topic, log_time_ns, data)`` in log-time order (for play);
- :meth:`BagReader.decoded`: messages decoded with the bag's own schemas (rosbags);
- :meth:`BagReader.columns`: one numpy array per field of a topic, decoded straight from
  the chunks through the message indices (the fast path for analysis, > 1 M msgs/s).

Every problem is a :class:`BagError` whose message names the file and the problem.
"""

import mmap
import struct
from pathlib import Path

import numpy as np
import yaml
import zstandard
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Chunk

from vsd_bag import cdr
from vsd_bag.schemas import normalize_type, typestore_from_schemas
from vsd_bag.writer import find_mcap, load_qos

MAGIC = b'\x89MCAP0\r\n'
_FOOTER_SIZE = 1 + 8 + 8 + 8 + 4  # opcode, length, summary start, summary offset start, crc
_MESSAGE_HEADER = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log, publish time
_INDEX_ENTRY = np.dtype([('t', '<u8'), ('o', '<u8')])


class BagError(Exception):
    """A bag cannot be read; the message names the file and the problem."""


class Topic:
    """One topic of the bag: name, type, message count, offered QoS profiles, channel ids."""

    def __init__(self, name, msgtype, count, qos, channel_ids, schema_id):
        self.name, self.type, self.count = name, msgtype, count
        self.qos, self.channel_ids, self.schema_id = qos, channel_ids, schema_id

    def __repr__(self):
        return f'Topic({self.name!r}, {self.type!r}, count={self.count})'


class BagReader:
    """Read-only view of one bag; ``path`` is the bag directory or its ``.mcap`` file."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.exists():
            raise BagError(f'{self.path}: no such file or directory')
        mcap_path = find_mcap(self.path)
        if mcap_path is None:
            raise BagError(f'{self.path}: not a bag (no metadata.yaml naming an .mcap file and '
                           'no .mcap file)')
        self.mcap_path = mcap_path
        self._file = open(mcap_path, 'rb')
        try:
            self._open()
        except BaseException:
            self._file.close()
            raise

    def _fail(self, problem):
        raise BagError(f'{self.mcap_path}: {problem}')

    def _open(self):
        size = self.mcap_path.stat().st_size
        head = self._file.read(len(MAGIC))
        if head != MAGIC:
            self._fail(f'not an MCAP file (starts with {head[:8]!r})')
        self._file.seek(max(0, size - len(MAGIC)))
        if size < 2 * len(MAGIC) + _FOOTER_SIZE or self._file.read(len(MAGIC)) != MAGIC:
            self._fail('truncated: no MCAP footer (was the recorder killed?); '
                       f'run `record --recover {self.mcap_path.parent}` to rebuild its summary')
        self._file.seek(0)
        try:
            reader = SeekingReader(self._file, validate_crcs=True)
            summary = reader.get_summary()
            self.header = reader.get_header()
        except (McapError, ValueError, EOFError, struct.error) as exc:
            self._fail(f'corrupt MCAP summary ({exc}); try `record --recover '
                       f'{self.mcap_path.parent}`')
        if summary is None or summary.statistics is None:
            self._fail('has no summary section; run `record --recover '
                       f'{self.mcap_path.parent}` to rebuild it')
        self._reader, self.summary = reader, summary
        self._map = mmap.mmap(self._file.fileno(), 0, access=mmap.ACCESS_READ)
        stats = summary.statistics
        self.message_count = stats.message_count
        self.start_ns, self.end_ns = stats.message_start_time, stats.message_end_time
        self.schema_errors = {}
        self._schema_texts = {}
        for sid, schema in summary.schemas.items():
            if schema.encoding != 'ros2msg':
                self.schema_errors[sid] = (f"schema '{schema.name}' has encoding "
                                           f"'{schema.encoding}', not ros2msg")
                continue
            text = schema.data.decode('utf-8', 'replace')
            try:
                typestore_from_schemas({schema.name: text})
                self._schema_texts[schema.name] = text
            except ValueError as exc:
                self.schema_errors[sid] = str(exc)
        self.topics = {}
        for cid, ch in summary.channels.items():
            schema = summary.schemas.get(ch.schema_id)
            msgtype = schema.name if schema else ''
            count = stats.channel_message_counts.get(cid, 0)
            qos = load_qos(ch.metadata.get('offered_qos_profiles', ''))
            if ch.topic in self.topics:
                t = self.topics[ch.topic]
                t.count += count
                t.channel_ids.append(cid)
            else:
                self.topics[ch.topic] = Topic(ch.topic, msgtype, count, qos, [cid], ch.schema_id)
            if ch.message_encoding != 'cdr':
                self.schema_errors.setdefault(ch.schema_id, (
                    f"topic {ch.topic} has message encoding '{ch.message_encoding}', not cdr"))
        self._typestore = None
        self._decompressor = zstandard.ZstdDecompressor()

    def close(self):
        if getattr(self, '_map', None) is not None:
            try:
                self._map.close()
            except BufferError:
                pass  # arrays still view the map (e.g. an error's traceback): it closes with them
            self._map = None
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- metadata ---------------------------------------------------------------------------
    def metadata(self):
        """``{name: {key: value}}`` of the MCAP metadata records."""
        try:
            return {m.name: dict(m.metadata) for m in self._reader.iter_metadata()}
        except (McapError, ValueError, EOFError) as exc:
            self._fail(f'corrupt metadata record ({exc})')

    def attachments(self):
        """``{name: bytes}`` of the MCAP attachments (e.g. config files)."""
        try:
            return {a.name: bytes(a.data) for a in self._reader.iter_attachments()}
        except (McapError, ValueError, EOFError) as exc:
            self._fail(f'corrupt attachment ({exc})')

    def bag_metadata(self):
        """The parsed ``metadata.yaml`` of the bag directory, or None if there is none."""
        meta = self.mcap_path.parent / 'metadata.yaml'
        if not meta.is_file():
            return None
        try:
            return yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
        except (yaml.YAMLError, KeyError, TypeError) as exc:
            raise BagError(f'{meta}: not a rosbag2 metadata file ({exc})') from None

    # -- checks -----------------------------------------------------------------------------
    def require(self, topic, msgtype=None):
        """The :class:`Topic`; BagError if it is missing, of another type or has a bad schema."""
        t = self.topics.get(topic)
        if t is None:
            self._fail(f'has no topic {topic} (topics: {", ".join(sorted(self.topics)) or "none"})')
        if t.schema_id in self.schema_errors:
            self._fail(f'topic {topic}: unknown schema ({self.schema_errors[t.schema_id]})')
        if msgtype is not None and t.type != msgtype:
            self._fail(f"topic {topic} has type '{t.type}', expected '{msgtype}'")
        return t

    @property
    def typestore(self):
        """A rosbags typestore with every type the bag's schemas define."""
        if self._typestore is None:
            self._typestore = typestore_from_schemas(self._schema_texts)
        return self._typestore

    # -- generic reading --------------------------------------------------------------------
    def messages(self, topics=None):
        """Iterate ``(topic, log_time_ns, data)`` in log-time order (all topics if None).

        BagError if a chunk does not decode, or if fewer messages come out than the summary
        counts (a chunk whose damaged header made it read as empty: no CRC covers that).
        """
        expected = (self.message_count if topics is None else
                    sum(self.topics[t].count for t in set(topics) if t in self.topics))
        count = 0
        try:
            for _, channel, message in self._reader.iter_messages(
                    topics=list(topics) if topics is not None else None, log_time_order=True):
                count += 1
                yield channel.topic, message.log_time, message.data
        except (McapError, ValueError, EOFError, zstandard.ZstdError) as exc:
            self._fail(f'corrupt chunk ({exc})')
        except MemoryError:   # mcap allocates what a damaged length field claims
            self._fail('corrupt chunk (a record length beyond any file)')
        if count < expected:
            self._fail(f'corrupt: {expected - count} of the {expected} messages the summary counts '
                       'are not in the chunks')

    def decoded(self, topic):
        """Iterate ``(log_time_ns, message)`` of ``topic`` decoded with the bag's schema."""
        t = self.require(topic)
        store = self.typestore
        for _, log_time, data in self.messages([topic]):
            try:
                yield log_time, store.deserialize_cdr(data, t.type)
            except Exception as exc:  # rosbags raises several errors on bad data
                self._fail(f'topic {topic}: a message does not decode as {t.type} ({exc})')

    # -- fast columnar reading --------------------------------------------------------------
    def columns(self, topic, paths=None, msgtype=None):
        """``(log_times ns, {field path: array})`` of ``topic`` in log-time order.

        Field paths are dotted (``header.stamp.sec``, ``pose.position.x``, ``position``);
        arrays are (N, *shape). See :meth:`columns_many`.
        """
        return self.columns_many({topic: paths}, {topic: msgtype})[topic]

    def columns_many(self, wanted, types=None):
        """:meth:`columns` of several topics in one pass over the chunks.

        ``wanted``: ``{topic: field paths or None for all}``; ``types``: optional
        ``{topic: expected type}``. Topics whose messages all share one layout are decoded
        with numpy straight from the chunks (:mod:`vsd_bag.cdr`), through the message
        indices, each chunk decompressed once; others message by message.
        """
        types = types or {}
        topics = {name: self.require(name, types.get(name)) for name in wanted}
        results, generic = {}, set()
        if any(ci.message_index_length == 0 for ci in self.summary.chunk_indexes):
            generic = set(topics)
        else:
            results, generic = self._columns_fast(topics, wanted)
        for name in generic:
            results[name] = self._columns_generic(name, wanted[name])
        for name, (log_times, cols) in results.items():
            if len(log_times) > 1 and (np.diff(log_times) < 0).any():
                order = np.argsort(log_times, kind='stable')
                results[name] = (log_times[order], {k: v[order] for k, v in cols.items()})
        return results

    def _columns_fast(self, topics, wanted):
        """Fixed-layout decoding into preallocated arrays; returns (results, topics left)."""
        ids = {name: set(t.channel_ids) for name, t in topics.items()}
        state = {name: {'layout': None, 'out': None, 'pos': 0,
                        'times': np.empty(t.count, np.int64)} for name, t in topics.items()}
        left = set()
        chunks = [ci for ci in self.summary.chunk_indexes
                  if any(c in ci.message_index_offsets for s in ids.values() for c in s)]
        for blocks in (self._chunk_blocks(ci, ids) for ci in chunks):
            for name, (log_times, rows) in blocks.items():
                if name in left:
                    continue
                st, t = state[name], topics[name]
                try:
                    if rows is None:
                        raise cdr.LayoutError('messages of several sizes')
                    if st['layout'] is None:
                        st['layout'] = cdr.layout(self.typestore, normalize_type(t.type),
                                                  rows[0].tobytes())
                        numeric = None if wanted[name] is None else [
                            p for p in wanted[name] if p not in st['layout'].strings]
                        st['out'] = st['layout'].allocate(t.count, numeric)
                    n, pos = len(rows), st['pos']
                    if pos + n > t.count:
                        self._fail(f'topic {name}: the message indices list more messages than '
                                   'the statistics')
                    st['layout'].decode_into(rows, st['out'], pos)
                except cdr.LayoutError:
                    left.add(name)
                    continue
                st['times'][pos:pos + n] = log_times
                st['pos'] = pos + n
        results = {}
        for name, st in state.items():
            if name in left:
                continue
            if st['layout'] is None:
                if topics[name].count:
                    left.add(name)
                else:
                    results[name] = (st['times'][:0], {})
                continue
            pos = st['pos']
            cols = {k: v[:pos] for k, v in st['out'].items()}
            for path, value in st['layout'].strings.items():
                if wanted[name] is None or path in wanted[name]:
                    # The same in every message (the layout checked it): a broadcast view.
                    cols[path] = np.broadcast_to(np.array(value), (pos,) + np.shape(value))
            results[name] = (st['times'][:pos], cols)
        return results, left

    def _chunk_blocks(self, index, ids):
        """``{topic: (log_times, rows)}`` of one chunk: each topic's messages as an (n, size)
        uint8 block found through the message index (rows None if their sizes differ)."""
        entries = {}
        for name, cids in ids.items():
            found = [self._index_entries(index.message_index_offsets[c]) for c in cids
                     if c in index.message_index_offsets]
            found = [e for e in found if len(e)]
            if found:
                entries[name] = found[0] if len(found) == 1 else np.concatenate(found)
        if not entries:
            return {}
        try:
            buf = np.frombuffer(self._chunk_data(index), np.uint8)
            out = {}
            for name, e in entries.items():
                starts = e['o'].astype(np.intp)
                lengths = (_gather(buf, starts + 1, 8).view('<u8').ravel()
                           - (_MESSAGE_HEADER - 9))
                size = int(lengths[0])
                rows = (_gather(buf, starts + _MESSAGE_HEADER, size)
                        if (lengths == size).all() else None)
                out[name] = (e['t'].astype(np.int64), rows)
            return out
        except (McapError, ValueError, EOFError, struct.error, zstandard.ZstdError) as exc:
            self._fail(f'corrupt chunk at byte {index.chunk_start_offset} ({exc})')

    def _chunk_data(self, index):
        start = index.chunk_start_offset + 1 + 8  # skip opcode and record length
        chunk = Chunk.read(_Stream(self._map, start, index.chunk_length - 9))
        if chunk.compression == 'zstd':
            return self._decompressor.decompress(
                chunk.data, max_output_size=chunk.uncompressed_size)
        if chunk.compression == '':
            return chunk.data
        if chunk.compression == 'lz4':
            import lz4.frame
            return lz4.frame.decompress(chunk.data)
        self._fail(f'unsupported chunk compression {chunk.compression!r}')

    def _index_entries(self, offset):
        m = self._map
        if m[offset] != 0x07:
            self._fail(f'no message index record at byte {offset}')
        n = struct.unpack_from('<I', m, offset + 1 + 8 + 2)[0] // _INDEX_ENTRY.itemsize
        # A copy: a view would keep the map open after close().
        return np.frombuffer(m, _INDEX_ENTRY, count=n, offset=offset + 1 + 8 + 2 + 4).copy()

    def _columns_generic(self, topic, paths):
        times, values = [], {}
        for log_time, msg in self.decoded(topic):
            times.append(log_time)
            flat = _flatten(msg)
            for path in (paths or flat):
                values.setdefault(path, []).append(flat[path])
        return (np.asarray(times, dtype=np.int64),
                {k: np.asarray(v) for k, v in values.items()})


class _Stream:
    """A bounded ReadDataStream-like view of the mapped file for mcap's record readers."""

    def __init__(self, buf, start, length):
        self._buf, self._pos, self._end = buf, start, start + length
        self.count = 0

    def read(self, n):
        if self._pos + n > self._end:
            raise EOFError('record runs past its length')
        out = self._buf[self._pos:self._pos + n]
        self._pos += n
        self.count += n
        return out

    def read1(self):
        return self.read(1)[0]

    def read2(self):
        return struct.unpack('<H', self.read(2))[0]

    def read4(self):
        return struct.unpack('<I', self.read(4))[0]

    def read8(self):
        return struct.unpack('<Q', self.read(8))[0]


def _gather(buf, starts, width):
    """Rows ``buf[s:s+width]`` for every s in ``starts`` as an (N, width) uint8 array."""
    if len(starts) and int(starts.max()) + width > len(buf):
        raise ValueError('message runs past the end of its chunk')
    windows = np.lib.stride_tricks.as_strided(buf, shape=(max(len(buf) - width + 1, 0), width),
                                              strides=(1, 1), writeable=False)
    return windows[starts]


def _flatten(msg, prefix=''):
    """``{dotted path: value}`` of a rosbags message object (numeric leaves and strings)."""
    out = {}
    for name in getattr(msg, '__dataclass_fields__', {}):
        value = getattr(msg, name)
        path = f'{prefix}.{name}' if prefix else name
        if hasattr(value, '__dataclass_fields__'):
            out.update(_flatten(value, path))
        else:
            out[path] = value
    return out


__all__ = ['BagError', 'BagReader', 'Topic']

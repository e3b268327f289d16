"""CDR decoding (and encoding) of navrl's DDS messages, as Fast DDS 2.9 writes them.

A sample is the 4-byte RTPS encapsulation header (00 01 = CDR little-endian, 00 00 = CDR
big-endian; then 2 option bytes whose low 2 bits count the padding at the end) and the XCDR1
body: fields in IDL order, each primitive aligned to its size (8 for 64-bit) relative to the
start of the body; strings as u32 length (with the NUL) + bytes + NUL; enums as u32;
sequences as u32 count + elements; arrays as their elements. @appendable / @final make no
difference on the wire in XCDR1.

Before the types (idl/*.idl) were declared @final they gained fields at the end, so older
logs hold shorter samples. A sample that ends exactly before one of those appended fields
decodes with that field and all after it as None. A sample that ends before a field of the
first version, or inside any field, is truncated: CdrError names the type, the field, the
offset and the bytes missing. Bytes after the last known field are ignored.
"""

import struct
from typing import NamedTuple

import numpy as np


class CdrError(ValueError):
    """A sample is not a valid CDR encoding of its navrl type."""


# IDL primitive -> (struct format, size, numpy type).
_PRIMITIVES = {
    "boolean": ("?", 1, np.bool_),
    "octet": ("B", 1, np.uint8),
    "uint16": ("H", 2, np.uint16),
    "int32": ("i", 4, np.int32),
    "uint32": ("I", 4, np.uint32),
    "uint64": ("Q", 8, np.uint64),
    "float": ("f", 4, np.float32),
}


class Enum(NamedTuple):
    names: tuple  # literal names in declaration order (the wire value is the index)


class Seq(NamedTuple):
    element: str  # a primitive
    as_bytes: bool = False  # octet sequences that are opaque blobs: bytes, not numpy


class Array(NamedTuple):
    element: str
    length: int
    as_bytes: bool = False


class Struct(NamedTuple):
    name: str  # the IDL type name as navrl's logs record it
    fields: tuple  # ((name, kind), ...); kind: "string", a primitive, Enum, Seq or Array
    first_version: int  # how many leading fields every sample has; the rest were appended


ACTOR_STATE = Enum(("STARTING", "RUNNING", "PAUSED", "STOPPING"))
CONTROL_COMMAND = Enum(("RUN", "PAUSE", "STOP"))
EPISODE_OUTCOME = Enum(("TIMEOUT", "COLLISION", "OUT_OF_BOUNDS"))
WEIGHTS_KIND = Enum(("POLICY", "ENCODER"))

# Field lists of idl/*.idl; first_version counts the fields of the IDL's first commit.
EXPERIENCE_CHUNK = Struct(
    "navrl::msg::ExperienceChunk",
    (
        ("run_id", "string"), ("actor_id", "uint32"), ("sequence_number", "uint64"),
        ("policy_version", "uint64"), ("encoder_version", "uint64"),
        ("curriculum_level", "uint32"), ("stamp_ns", "uint64"), ("num_steps", "uint32"),
        ("num_envs", "uint32"), ("obs_dim", "uint32"), ("act_dim", "uint32"),
        ("obs", Seq("float")), ("action", Seq("float")), ("action_mean", Seq("float")),
        ("action_log_std", Seq("float")), ("log_prob", Seq("float")), ("value", Seq("float")),
        ("reward", Seq("float")), ("terminated", Seq("octet")), ("truncated", Seq("octet")),
        ("last_obs", Seq("float")), ("last_value", Seq("float")), ("checksum", "uint32"),
        ("depth_frames", "uint32"),
    ),
    23,
)
# V2 (issue #18): the recurrent policy's start state appended. Logs recorded before it hold
# ExperienceChunk samples (the type above), and decode as before.
EXPERIENCE_CHUNK_V2 = Struct(
    "navrl::msg::ExperienceChunkV2",
    EXPERIENCE_CHUNK.fields + (("rnn_units", "uint32"), ("rnn_state", Seq("float"))),
    len(EXPERIENCE_CHUNK.fields) + 2,
)
EPISODE_END = Struct(
    "navrl::msg::EpisodeEnd",
    (
        ("run_id", "string"), ("actor_id", "uint32"), ("env_id", "uint32"),
        ("episode_index", "uint64"), ("policy_version", "uint64"),
        ("encoder_version", "uint64"), ("curriculum_level", "uint32"), ("stamp_ns", "uint64"),
        ("outcome", EPISODE_OUTCOME), ("length_steps", "uint32"), ("episode_return", "float"),
        ("final_goal_distance_m", "float"), ("goal_reached", "boolean"),
        ("goal_W", Array("float", 3)), ("trajectory_W", Seq("float")),
    ),
    15,
)
ACTOR_STATUS = Struct(
    "navrl::msg::ActorStatus",
    (
        ("run_id", "string"), ("actor_id", "uint32"), ("hostname", "string"), ("pid", "uint32"),
        ("sequence_number", "uint64"), ("stamp_ns", "uint64"), ("state", ACTOR_STATE),
        ("num_envs", "uint32"), ("env_steps_per_s", "float"), ("env_steps_total", "uint64"),
        ("episodes_total", "uint64"), ("chunks_sent", "uint64"), ("write_failures", "uint64"),
        ("weights_rejected", "uint64"), ("policy_version", "uint64"),
        ("encoder_version", "uint64"), ("policy_lag", "uint64"), ("curriculum_level", "uint32"),
        ("refused_control", "uint64"), ("refused_weights", "uint64"),
    ),
    18,
)
CONTROL = Struct(
    "navrl::msg::Control",
    (
        ("run_id", "string"), ("sequence_number", "uint64"), ("stamp_ns", "uint64"),
        ("command", CONTROL_COMMAND), ("curriculum_level", "uint32"), ("target_actor", "int32"),
        ("sync_chunks", "uint32"), ("policy_version", "uint64"), ("review_fraction", "float"),
        ("learner_guid", "string"), ("learner_epoch", "uint64"),
    ),
    6,
)
WEIGHTS = Struct(
    "navrl::msg::Weights",
    (
        ("run_id", "string"), ("kind", WEIGHTS_KIND), ("version", "uint64"),
        ("architecture", "string"), ("stamp_ns", "uint64"), ("blob_size", "uint64"),
        ("blob", Seq("octet", as_bytes=True)), ("sha256", Array("octet", 32, as_bytes=True)),
        ("learner_guid", "string"), ("learner_epoch", "uint64"),
    ),
    8,
)
DEPTH_FRAME = Struct(
    "navrl::msg::DepthFrame",
    (
        ("run_id", "string"), ("actor_id", "uint32"), ("env_id", "uint32"),
        ("sequence_number", "uint64"), ("policy_version", "uint64"),
        ("encoder_version", "uint64"), ("curriculum_level", "uint32"), ("stamp_ns", "uint64"),
        ("width", "uint32"), ("height", "uint32"), ("max_range_mm", "uint16"),
        ("depth_mm", Seq("uint16")), ("checksum", "uint32"),
    ),
    13,
)

TYPES = {t.name: t for t in (EXPERIENCE_CHUNK, EXPERIENCE_CHUNK_V2, EPISODE_END, ACTOR_STATUS,
                             CONTROL, WEIGHTS, DEPTH_FRAME)}


def struct_of(type_name):
    """The Struct of "navrl::msg::ExperienceChunk" (or of the short name "ExperienceChunk")."""
    t = TYPES.get(type_name) or TYPES.get("navrl::msg::" + str(type_name))
    if t is None:
        known = ", ".join(sorted(n.split("::")[-1] for n in TYPES))
        raise CdrError(f"unknown message type '{type_name}'; navrl types: {known}")
    return t


def _alignment(kind):
    if kind == "string" or isinstance(kind, (Enum, Seq)):
        return 4
    if isinstance(kind, Array):
        return _PRIMITIVES[kind.element][1]
    return _PRIMITIVES[kind][1]


class _Reader:
    def __init__(self, body, endian, type_name):
        self.body, self.endian, self.type_name = body, endian, type_name
        self.pos = 0
        self.field = ""

    def ended(self, alignment):
        """True when no field can start here: the sample ends (only padding may remain)."""
        return self.pos + (-self.pos % alignment) >= len(self.body)

    def _fail(self, need):
        left = len(self.body) - self.pos
        raise CdrError(
            f"{self.type_name}.{self.field}: truncated sample: needs {need} bytes at body "
            f"offset {self.pos}, {left} left (body of {len(self.body)} bytes)"
        )

    def take(self, n, alignment):
        self.pos += -self.pos % alignment
        if self.pos + n > len(self.body):
            self._fail(n)
        start = self.pos
        self.pos += n
        return start

    def primitive(self, name):
        fmt, size, _ = _PRIMITIVES[name]
        at = self.take(size, size)
        if name == "boolean":
            b = self.body[at]
            if b > 1:
                raise CdrError(f"{self.type_name}.{self.field}: boolean byte {b}, expected 0 or 1")
            return bool(b)
        return struct.unpack_from(self.endian + fmt, self.body, at)[0]

    def elements(self, element, count, as_bytes):
        _, size, np_type = _PRIMITIVES[element]
        if count and self.pos + (-self.pos % size) + count * size > len(self.body):
            self.pos += -self.pos % size
            left = len(self.body) - self.pos
            raise CdrError(
                f"{self.type_name}.{self.field}: {count} x {element} need {count * size} bytes "
                f"at body offset {self.pos}, {left} left: truncated or corrupt sample"
            )
        at = self.take(count * size, size) if count else self.pos
        if as_bytes:
            return bytes(self.body[at : at + count])
        dtype = np.dtype(np_type).newbyteorder(self.endian)
        return np.frombuffer(self.body, dtype=dtype, count=count, offset=at).astype(np_type)

    def value(self, kind):
        if kind == "string":
            n = self.primitive("uint32")
            if n == 0:  # Fast CDR accepts a zero length as the empty string
                return ""
            at = self.take(n, 1)
            raw = self.body[at : at + n]
            if raw[-1] != 0:
                raise CdrError(f"{self.type_name}.{self.field}: string not NUL-terminated")
            try:
                return bytes(raw[:-1]).decode("utf-8")
            except UnicodeDecodeError:
                raise CdrError(f"{self.type_name}.{self.field}: string is not UTF-8") from None
        if isinstance(kind, Enum):
            v = self.primitive("uint32")
            if v >= len(kind.names):
                raise CdrError(
                    f"{self.type_name}.{self.field}: enum value {v}, expected 0..."
                    f"{len(kind.names) - 1} ({', '.join(kind.names)})"
                )
            return kind.names[v]
        if isinstance(kind, Seq):
            return self.elements(kind.element, self.primitive("uint32"), kind.as_bytes)
        if isinstance(kind, Array):
            return self.elements(kind.element, kind.length, kind.as_bytes)
        return self.primitive(kind)


def split_encapsulation(data, type_name="sample"):
    """(endian "<" or ">", body bytes) of a sample; CdrError for other encodings."""
    data = bytes(data)
    if len(data) < 4:
        raise CdrError(
            f"{type_name}: {len(data)} bytes, too short for the 4-byte encapsulation header"
        )
    if data[0] != 0 or data[1] not in (0, 1):
        raise CdrError(
            f"{type_name}: encapsulation {data[0]:02x} {data[1]:02x}, expected 00 01 (CDR "
            f"little-endian) or 00 00 (CDR big-endian), as Fast DDS 2.9 writes XCDR1"
        )
    padding = data[3] & 0x3
    return ("<" if data[1] == 1 else ">"), data[4 : len(data) - padding]


def decode(type_name, data):
    """{field: value} of one sample (the bytes as on the wire, with the header).

    Values: int, float, bool, str; enums as their literal names; sequences and arrays of
    numbers as 1-D numpy arrays (flat, as on the wire: navrl.messages reshapes them);
    Weights.blob and Weights.sha256 as bytes; appended fields the sample lacks as None.
    """
    t = struct_of(type_name)
    endian, body = split_encapsulation(data, t.name)
    r = _Reader(body, endian, t.name)
    out = {}
    for i, (name, kind) in enumerate(t.fields):
        r.field = name
        if r.ended(_alignment(kind)):
            if i < t.first_version:
                raise CdrError(
                    f"{t.name}: truncated sample: it ends at body offset {r.pos} before field "
                    f"'{name}' (every {t.name} has the first {t.first_version} fields, "
                    f"'{t.fields[0][0]}' ... '{t.fields[t.first_version - 1][0]}')"
                )
            out.update({n: None for n, _ in t.fields[i:]})
            break
        out[name] = r.value(kind)
    return out


def encode(type_name, message, fields=None):
    """CDR bytes (little-endian, with the header) of `message`, a dict of decode()'s form.

    `fields` limits the sample to the first that many fields (an older writer's sample).
    For tests and tools that write logs; navrl itself writes with Fast DDS.
    """
    t = struct_of(type_name)
    body = bytearray()

    def pad(alignment):
        body.extend(b"\0" * (-len(body) % alignment))

    def put(element, v):
        fmt, size, _ = _PRIMITIVES[element]
        pad(size)
        body.extend(struct.pack("<" + fmt, v))

    def put_elements(element, values):
        _, size, np_type = _PRIMITIVES[element]
        raw = values if isinstance(values, (bytes, bytearray)) else (
            np.asarray(values, dtype=np.dtype(np_type).newbyteorder("<")).tobytes())
        if raw:
            pad(size)
        body.extend(raw)

    for name, kind in t.fields[: len(t.fields) if fields is None else fields]:
        v = message[name]
        if kind == "string":
            raw = v.encode("utf-8") + b"\0"
            put("uint32", len(raw))
            body.extend(raw)
        elif isinstance(kind, Enum):
            put("uint32", kind.names.index(v) if isinstance(v, str) else int(v))
        elif isinstance(kind, Seq):
            n = len(v)
            put("uint32", n)
            put_elements(kind.element, v)
        elif isinstance(kind, Array):
            if len(v) != kind.length:
                raise CdrError(f"{t.name}.{name}: {len(v)} elements, expected {kind.length}")
            put_elements(kind.element, v)
        else:
            put(kind, v)
    return b"\x00\x01\x00\x00" + bytes(body)

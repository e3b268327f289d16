"""navrl's named-sections byte container (common/util/sections.h).

Layout, little-endian: "NAVRLSEC", u32 version (1), u32 section count, then per section
[u32 name length][name][u64 size][u32 CRC-32 (zlib) of the bytes][bytes]. Checkpoints and
policy files nest several blobs (networks, optimisers, counters) in one file this way.
"""

import struct
import zlib

MAGIC = b"NAVRLSEC"
VERSION = 1


class SectionsError(ValueError):
    """A sections container is truncated, corrupt, of another format, or lacks a section."""


def unpack_sections(data, what):
    """{name: bytes} of a sections container; `what` names the input in error messages.

    Mirrors navrl::unpack_sections: refuses a bad magic, another version, truncation
    (naming the part that is cut) and CRC mismatches (naming the section).
    """
    data = bytes(data)
    at = 0

    def need(n, part):
        if len(data) - at < n:
            raise SectionsError(f"{what}: truncated at {part} ({len(data)} bytes)")

    def u32(part):
        nonlocal at
        need(4, part)
        (v,) = struct.unpack_from("<I", data, at)
        at += 4
        return v

    need(16, "the header")
    if data[:8] != MAGIC:
        raise SectionsError(f"{what}: not a navrl sections file (bad magic)")
    at = 8
    version = u32("the version")
    if version != VERSION:
        raise SectionsError(f"{what}: format version {version}, expected {VERSION}")
    count = u32("the section count")
    out = {}
    for _ in range(count):
        name_len = u32("a section name")
        need(name_len, "a section name")
        name = data[at : at + name_len].decode("utf-8", errors="replace")
        at += name_len
        need(12, f"section '{name}'")
        size, crc = struct.unpack_from("<QI", data, at)
        at += 12
        need(size, f"section '{name}'")
        body = data[at : at + size]
        at += size
        if zlib.crc32(body) != crc:
            raise SectionsError(f"{what}: section '{name}' is corrupt (CRC mismatch)")
        out[name] = body
    return out


def section(sections, name, what):
    """The section `name`, or SectionsError naming `what` and the missing section."""
    if name not in sections:
        have = ", ".join(sorted(sections)) or "none"
        raise SectionsError(f"{what}: has no section '{name}' (sections: {have})")
    return sections[name]


def pack_sections(sections):
    """The container bytes of {name: bytes}, sections in name order as navrl writes them."""
    out = bytearray(MAGIC + struct.pack("<II", VERSION, len(sections)))
    for name in sorted(sections):
        raw_name, body = name.encode("utf-8"), bytes(sections[name])
        out += struct.pack("<I", len(raw_name)) + raw_name
        out += struct.pack("<QI", len(body), zlib.crc32(body)) + body
    return bytes(out)

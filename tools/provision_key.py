#!/usr/bin/python3
"""Writes the swarm key into the key slot of a firmware image (docs/MCU.md, "Key slot").

    provision_key.py --key swarm.key IMAGE [--output OUT]

IMAGE is the linked image (.elf, or a raw .bin for flashing); the slot is found by its
16-byte marker SWARM-KEY-SLOT-1, which must occur exactly once in what is loaded (in an ELF
file: its allocated sections; the debug information may hold a copy of the zeros, which is
left alone). The key file is the
scenario's format (32 hexadecimal digits and a newline). The key is never printed.
Exit status 0 on success, 1 when the image has no slot (or several), 2 for a bad key file or
usage error."""

import argparse
import re
import struct
import sys

MAGIC = b"SWARM-KEY-SLOT-1"


def read_key(path):
    try:
        with open(path, "rb") as f:
            text = f.read(40)
    except OSError as e:
        raise SystemExit(f"provision_key: --key: cannot open {path!r} ({e.strerror})") from None
    if not re.fullmatch(rb"[0-9A-Fa-f]{32}\n?", text):
        raise SystemExit(f"provision_key: --key: {path!r} must hold exactly 32 hexadecimal digits and a newline")
    key = bytes.fromhex(text[:32].decode())
    if key == bytes(16):
        raise SystemExit(f"provision_key: --key: {path!r} holds the all-zero key, a placeholder")
    return key


def loaded_ranges(data):
    """File ranges of an ELF file's allocated PROGBITS sections; None when not ELF."""
    if data[:4] != b"\x7fELF":
        return None
    bits64 = data[4] == 2
    end = "<" if data[5] == 1 else ">"
    if bits64:
        shoff, = struct.unpack_from(end + "Q", data, 0x28)
        shentsize, shnum = struct.unpack_from(end + "HH", data, 0x3A)
    else:
        shoff, = struct.unpack_from(end + "I", data, 0x20)
        shentsize, shnum = struct.unpack_from(end + "HH", data, 0x2E)
    ranges = []
    for i in range(shnum):
        at = shoff + i * shentsize
        if bits64:
            _, sh_type, flags, _, offset, size = struct.unpack_from(end + "IIQQQQ", data, at)
        else:
            _, sh_type, flags, _, offset, size = struct.unpack_from(end + "IIIIII", data, at)
        if sh_type == 1 and flags & 0x2:  # SHT_PROGBITS, SHF_ALLOC
            ranges.append((offset, offset + size))
    return ranges


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--key", required=True, help="key file")
    ap.add_argument("--output", help="write here instead of in place")
    ap.add_argument("image")
    try:
        args = ap.parse_args()
    except SystemExit as e:
        return 2 if e.code else 0
    try:
        key = read_key(args.key)
    except SystemExit as e:
        print(e, file=sys.stderr)
        return 2
    with open(args.image, "rb") as f:
        data = bytearray(f.read())
    at = [m.start() for m in re.finditer(re.escape(MAGIC), data)]
    ranges = loaded_ranges(data)
    if ranges is not None:
        at = [a for a in at if any(lo <= a and a + len(MAGIC) + 16 <= hi for lo, hi in ranges)]
    if len(at) != 1:
        print(f"provision_key: {args.image}: {len(at)} key slots (marker {MAGIC.decode()}), expected 1",
              file=sys.stderr)
        return 1
    start = at[0] + len(MAGIC)
    data[start:start + 16] = key
    with open(args.output or args.image, "wb") as f:
        f.write(data)
    print(f"provision_key: key written to the slot at file offset {start:#x} of {args.output or args.image}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

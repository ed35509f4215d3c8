#!/usr/bin/python3
"""The DBC (can_protocol/swarm.dbc) read by canmatrix, independently of our code: Sync is a
classic 8-byte frame, every other message a 12-byte CAN FD frame whose Freshness (bits 64..71)
and Mac (bits 72..95) signals decode from bytes 8..11, and whose first 8 bytes decode exactly
as the classic frame's would (the same signals at the same bits).

Exit status 0 when all holds, 1 otherwise."""

import argparse
import logging
import random
import sys

logging.disable(logging.WARNING)

import canmatrix  # noqa: E402
import canmatrix.formats  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dbc", required=True)
    args = ap.parse_args()
    db = next(iter(canmatrix.formats.loadp(args.dbc).values()))
    errors = []
    rng = random.Random(12)
    seen = 0
    for frame in db.frames:
        seen += 1
        secured = frame.name != "Sync"
        if frame.is_fd != secured:
            errors.append(f"{frame.name}: is_fd {frame.is_fd}, expected {secured}")
        if frame.size != (12 if secured else 8):
            errors.append(f"{frame.name}: {frame.size} bytes")
        if not frame.arbitration_id.extended:
            errors.append(f"{frame.name}: not extended")
        names = [s.name for s in frame.signals]
        if secured:
            fv = frame.signal_by_name("Freshness")
            mac = frame.signal_by_name("Mac")
            if fv is None or mac is None:
                errors.append(f"{frame.name}: no Freshness/Mac signal ({names})")
                continue
            if (fv.start_bit, fv.size, mac.start_bit, mac.size) != (64, 8, 72, 24):
                errors.append(f"{frame.name}: Freshness {fv.start_bit}|{fv.size} Mac {mac.start_bit}|{mac.size}")
            for sig in frame.signals:
                if sig.name not in ("Freshness", "Mac") and sig.start_bit + sig.size > 64:
                    errors.append(f"{frame.name}.{sig.name} beyond the 8-byte block")
            for _ in range(20):
                data = bytes(rng.randrange(256) for _ in range(12))
                d = frame.decode(data)
                if int(d["Freshness"].raw_value) != data[8]:
                    errors.append(f"{frame.name}: Freshness {d['Freshness'].raw_value} from {data.hex()}")
                if int(d["Mac"].raw_value) != int.from_bytes(data[9:12], "little"):
                    errors.append(f"{frame.name}: Mac {d['Mac'].raw_value} from {data.hex()}")
                if int(d["Crc"].raw_value) != data[0]:
                    errors.append(f"{frame.name}: Crc from {data.hex()}")
        elif "Freshness" in names or "Mac" in names:
            errors.append(f"{frame.name}: E2E frame with freshness/MAC signals")
    if seen < 2:
        errors.append(f"only {seen} frames in the DBC")
    for e in errors:
        print("MISMATCH " + e)
    print(f"frames checked: {seen}: " + ("FAIL" if errors else "PASS"))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())

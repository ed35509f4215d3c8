#!/usr/bin/python3
"""Independent check of swarm_decode against python-can + canmatrix.

Reads a candump -L log with python-can, looks every frame up in the DBC with canmatrix
(after masking the sender node ID, the low 7 identifier bits), decodes it there, and
compares with `swarm_decode --json` on the same log:

* frames swarm_decode accepts: every signal's raw value must be equal, and its physical
  value must agree within 1e-9 * max(1, |v|). swarm_decode prints the physical value
  computed in double from raw * scale + offset, rounded to the decimals of the scale
  (exact), canmatrix computes it in decimal.Decimal from the DBC text: in practice the two
  are equal, the tolerance only absorbs the binary-to-decimal step of JSON.
* frames swarm_decode rejects: this script must predict the same status on its own
  (python-can frame kind, identifier layout, the DBC lookup, the DLC, a CRC-8 SAE J1850
  written here from PROTOCOL.md, and the canmatrix physical value against the DBC's
  [min|max]).

Exit status 0 when everything agrees and at least one frame was compared; 1 otherwise.
"""

import argparse
import decimal
import json
import logging
import subprocess
import sys

logging.disable(logging.WARNING)  # canmatrix prints "ldf is not supported" etc.

import can  # noqa: E402
import canmatrix  # noqa: E402
import canmatrix.formats  # noqa: E402

NODE_ID_MASK = 0x7F
RESERVED_MASK = 0x7FF << 7


def crc8_sae_j1850(data):
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def expected_crc(arbitration_id, data):
    return crc8_sae_j1850(list(arbitration_id.to_bytes(4, "little")) + list(data[1:8]))


def load_dbc(path):
    matrices = canmatrix.formats.loadp(path)
    if not matrices:
        raise SystemExit(f"{path}: no database")
    return next(iter(matrices.values()))


SECURED_BYTES = 12  # CAN FD DLC 9: the 8-byte block, freshness (byte 8), MAC (bytes 9..11)
SECURED_FIELDS = ("Freshness", "Mac")


def predict(db, msg):
    """Status a conforming decoder must give, and the canmatrix frame and decoded signals.

    A secured message (a CAN FD frame in the DBC) is accepted as a 12-byte CAN FD frame, and,
    until the nodes send it secured, as its classic 8-byte block (decoded here padded to the
    DBC's 12 bytes, without the freshness and MAC signals it does not carry)."""
    if msg.is_error_frame:
        return "error_frame", None, None
    if msg.is_remote_frame:
        return "remote_frame", None, None
    if not msg.is_extended_id:
        return ("can_fd" if msg.is_fd else "not_extended"), None, None
    frame = None
    if not msg.arbitration_id & RESERVED_MASK:
        frame = db.frame_by_id(canmatrix.ArbitrationId(id=msg.arbitration_id & ~NODE_ID_MASK, extended=True))
    if msg.is_fd:
        if frame is None or not frame.is_fd:
            return "can_fd", None, None
        if len(msg.data) != SECURED_BYTES:
            return "wrong_dlc", frame, None
    if msg.arbitration_id & RESERVED_MASK:
        return "reserved_bits", None, None
    if frame is None:
        return "unknown_id", None, None
    data = bytes(msg.data)
    padded = data + bytes(SECURED_BYTES - 8) if frame.is_fd and not msg.is_fd and len(data) == 8 else data
    try:
        decoded = frame.decode(padded)
    except Exception:  # canmatrix: DecodingFrameLength
        decoded = None
    if not msg.is_fd and (len(data) != 8 or msg.dlc != 8):
        if decoded is not None:
            return "mismatch: canmatrix decoded a frame of wrong length", None, None
        return "wrong_dlc", frame, None
    if decoded is None:
        return "mismatch: canmatrix could not decode the frame", None, None
    if frame.is_fd and not msg.is_fd:
        decoded = {k: v for k, v in decoded.items() if k not in SECURED_FIELDS}
    if data[0] != expected_crc(msg.arbitration_id, data):
        return "bad_crc", frame, decoded
    for sig in frame.signals:
        if sig.name not in decoded:
            continue
        phys = decoded[sig.name].phys_value
        if phys < sig.min or phys > sig.max:
            return "out_of_range", frame, decoded
    return "ok", frame, decoded


def close(a, b):
    a = decimal.Decimal(a)
    b = decimal.Decimal(b)
    return abs(a - b) <= decimal.Decimal("1e-9") * max(decimal.Decimal(1), abs(b))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--log", required=True, help="candump -L log")
    ap.add_argument("--dbc", required=True, help="swarm.dbc")
    ap.add_argument("--decoder", required=True, help="swarm_decode binary")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args()

    db = load_dbc(args.dbc)
    messages = list(can.LogReader(args.log))
    run = subprocess.run([args.decoder, "--json", args.log], capture_output=True, text=True)
    if run.returncode != 0:
        print(f"FAIL: swarm_decode exited with {run.returncode}:\n{run.stderr}")
        return 1
    records = [json.loads(line, parse_float=decimal.Decimal) for line in run.stdout.splitlines() if line]

    errors = []
    if len(records) != len(messages):
        errors.append(f"python-can read {len(messages)} frames, swarm_decode printed {len(records)}")

    frames = signals = 0
    max_dev = decimal.Decimal(0)
    statuses = {}
    for msg, rec in zip(messages, records):
        where = f"log line {rec['line']}"
        status, frame, decoded = predict(db, msg)
        statuses[rec["status"]] = statuses.get(rec["status"], 0) + 1
        if abs(decimal.Decimal(str(msg.timestamp)) - decimal.Decimal(rec["t"])) > decimal.Decimal("1e-6"):
            errors.append(f"{where}: timestamp {msg.timestamp} vs {rec['t']}")
        if not msg.is_error_frame and msg.arbitration_id != rec["id"]:
            errors.append(f"{where}: identifier {msg.arbitration_id:#x} vs {rec['id']:#x}")
        if msg.data is not None and not msg.is_error_frame and bytes(msg.data).hex().upper() != rec["data"]:
            errors.append(f"{where}: data {bytes(msg.data).hex()} vs {rec['data']}")
        if status != rec["status"]:
            errors.append(f"{where}: swarm_decode says {rec['status']}, independent check says {status}")
            continue
        if status != "ok":
            continue
        frames += 1
        if rec["message"] != frame.name:
            errors.append(f"{where}: message {rec['message']} vs DBC {frame.name}")
            continue
        if rec["sender"] != msg.arbitration_id & NODE_ID_MASK:
            errors.append(f"{where}: sender {rec['sender']}")
        if set(rec["signals"]) != set(decoded):
            errors.append(f"{where}: signals {sorted(rec['signals'])} vs DBC {sorted(decoded)}")
            continue
        for name, ours in rec["signals"].items():
            theirs = decoded[name]
            signals += 1
            if int(ours["raw"]) != int(theirs.raw_value):
                errors.append(f"{where}: {frame.name}.{name} raw {ours['raw']} vs {theirs.raw_value}")
            if not close(ours["value"], theirs.phys_value):
                errors.append(f"{where}: {frame.name}.{name} value {ours['value']} vs {theirs.phys_value}")
            max_dev = max(max_dev, abs(decimal.Decimal(ours["value"]) - decimal.Decimal(theirs.phys_value)))
            label = frame.signal_by_name(name).values.get(int(theirs.raw_value))
            if label is not None and ours.get("label") != label:
                errors.append(f"{where}: {frame.name}.{name} label {ours.get('label')} vs {label}")
        if args.verbose:
            print(f"{where}: {frame.name} ok")

    print(f"frames read: {len(messages)}, accepted and compared: {frames}, signals compared: {signals}, "
          f"largest physical difference: {max_dev}")
    print("statuses: " + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())))
    for e in errors[:50]:
        print("MISMATCH " + e)
    if len(errors) > 50:
        print(f"... and {len(errors) - 50} more")
    if errors:
        print("FAIL")
        return 1
    if frames == 0:
        print("FAIL: no frame compared")
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())

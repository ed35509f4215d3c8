#!/usr/bin/python3
"""frames.log of a keyed run (issue 12) is candump -L in CAN FD form, read by python-can and
by swarm_decode with and without --key: scenarios/secured_v_flight_5.toml flown for 6 s.

- python-can (Debian's python3-can, an independent reader) sees every line as a CAN FD frame
  with 12 bytes and BRS, except Sync (none here: the simulator's own frames are all secured);
- swarm_decode without --key decodes every frame's 8-byte block (no REJECTED line);
- swarm_decode --key marks every frame auth=authentic; with a flipped MAC byte in one line that
  line (and no other) is bad_mac.
"""
import argparse
import json
import os
import subprocess
import sys

import can


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sim", required=True)
    ap.add_argument("--decoder", required=True)
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--key", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    out = os.path.join(a.work, "run")
    subprocess.run([a.sim, "-s", a.scenario, "-o", out, "-q", "--duration", "6"], check=True)
    log = os.path.join(out, "frames.log")
    with open(log) as f:
        lines = [l for l in f if l.strip()]
    frames = list(can.CanutilsLogReader(log))
    failures = []
    if len(frames) != len(lines) or len(lines) < 100:
        failures.append(f"python-can read {len(frames)} frames of {len(lines)} lines")
    for m in frames:
        if not (m.is_fd and m.bitrate_switch and m.dlc == 12 and m.is_extended_id):
            failures.append(f"not a 12-byte CAN FD frame with BRS: {m}")
            break

    def decode(args, path):
        r = subprocess.run([a.decoder, "--json"] + args + [path], capture_output=True, text=True)
        if r.returncode != 0:
            failures.append(f"swarm_decode {args} exit {r.returncode}: {r.stderr[:300]}")
        return [json.loads(l) for l in r.stdout.splitlines() if l.strip()]

    plain = decode([], log)
    if len(plain) != len(lines) or any("REJECTED" in json.dumps(d) for d in plain):
        failures.append("swarm_decode without --key rejected or lost frames")
    keyed = decode(["--key", a.key, "--step-ms", "20", "--tick-origin", "0"], log)
    verdicts = {}
    for d in keyed:
        v = str(d.get("auth"))
        verdicts[v] = verdicts.get(v, 0) + 1
    if verdicts != {"authentic": len(lines)}:
        failures.append(f"swarm_decode --key verdicts {verdicts}, expected all authentic")

    # One flipped MAC bit: that frame alone fails.
    tampered = os.path.join(a.work, "tampered.log")
    k = len(lines) // 2
    head, data = lines[k].rstrip("\n").rsplit("##", 1)
    last = "%X" % (int(data[-1], 16) ^ 1)
    lines_t = list(lines)
    lines_t[k] = f"{head}##{data[:-1]}{last}\n"
    with open(tampered, "w") as f:
        f.writelines(lines_t)
    bad = [i for i, d in enumerate(decode(["--key", a.key, "--step-ms", "20", "--tick-origin", "0"],
                                          tampered)) if d.get("auth") != "authentic"]
    if bad != [k]:
        failures.append(f"tampered line {k}: frames not authentic {bad[:5]}")
    print(f"secured_log: {len(lines)} CAN FD frames; python-can and swarm_decode agree; "
          f"--key: {verdicts}")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

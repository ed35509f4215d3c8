#!/usr/bin/python3
"""swarm_decode --key (issue 12) on a log of secured traffic written by write_secured_log:
every frame's verdict (authentic, stale, out_of_window, bad_mac; none for a classic frame of a
secured message) against what the writer says a keyed receiver must see; the same log without
a key (unverified) and with another key (nothing authentic, a warning); bad key files (exit 2,
a message naming --key, never the file's bytes); the key never in any output. And a lockstep
capture (write_secured_log --lockstep: Sync frames, wall-clock timestamps that stall and race):
freshness judged in the Sync frames' ticks, whatever the timestamps and --step-ms say.

Exit status 0 when all holds, 1 otherwise."""

import argparse
import json
import os
import subprocess
import sys

KEY = "8f3a61c0d24e97b5a1c3e5f70819badc"
OTHER = "00112233445566778899aabbccddeeff"


def run(args, **kw):
    return subprocess.run(args, capture_output=True, text=True, **kw)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--decoder", required=True)
    ap.add_argument("--writer", required=True)
    ap.add_argument("--work", required=True)
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    w = lambda name: os.path.join(args.work, name)  # noqa: E731
    errors = []

    def write(name, text):
        with open(w(name), "w") as f:
            f.write(text)
        return w(name)

    key = write("swarm.key", KEY + "\n")
    other = write("other.key", OTHER + "\n")
    log, expected = w("secured.log"), w("secured.expected")
    r = run([args.writer, KEY, log, expected])
    if r.returncode != 0:
        print(f"FAIL: write_secured_log: {r.returncode} {r.stderr}")
        return 1
    want = open(expected).read().split()

    def decode(*extra):
        r = run([args.decoder, "--json", *extra, log])
        recs = [json.loads(x) for x in r.stdout.splitlines() if x]
        return r, recs

    # With the key: every verdict as the writer says.
    r, recs = decode("--key", key)
    if r.returncode != 0 or len(recs) != len(want):
        errors.append(f"--key: exit {r.returncode}, {len(recs)} records for {len(want)} lines: {r.stderr}")
    got = {}
    for rec, verdict in zip(recs, want):
        auth = rec.get("auth", "-")
        got[verdict] = got.get(verdict, 0) + 1
        if rec["status"] != "ok":
            errors.append(f"line {rec['line']}: status {rec['status']}")
        if auth != verdict:
            errors.append(f"line {rec['line']}: auth {auth}, expected {verdict}")
        if rec.get("message") != "Sync" and auth in ("authentic", "stale", "bad_mac", "out_of_window"):
            sig = rec["signals"]
            if "Freshness" not in sig or "Mac" not in sig:
                errors.append(f"line {rec['line']}: no Freshness/Mac in the signals")
    for v in ("authentic", "stale", "out_of_window", "bad_mac", "none", "-"):
        if got.get(v, 0) == 0:
            errors.append(f"the log has no frame whose verdict is {v}")
    if KEY in r.stdout.lower() or KEY in r.stderr.lower():
        errors.append("the key appears in swarm_decode's output")

    # Human output marks the same verdicts.
    r = run([args.decoder, "--key", key, "--summary", log])
    lines = r.stdout.splitlines()
    for line, verdict in zip(lines, want):
        if verdict != "-" and f"auth={verdict}" not in line:
            errors.append(f"text output: {line!r} lacks auth={verdict}")
    if "auth authentic:" not in r.stderr:
        errors.append(f"--summary does not count auth verdicts: {r.stderr}")

    # Without a key: unverified; with another key: nothing authentic, a warning.
    r, recs = decode()
    for rec, verdict in zip(recs, want):
        exp = {"-": "-", "none": "-"}.get(verdict, "unverified")
        if rec.get("auth", "-") != exp:
            errors.append(f"no key: line {rec['line']}: auth {rec.get('auth')}, expected {exp}")
    r, recs = decode("--key", other)
    if any(rec.get("auth") == "authentic" for rec in recs):
        errors.append("another key: a frame verified")
    if "no secured frame verified" not in r.stderr:
        errors.append(f"another key: no warning on stderr: {r.stderr!r}")

    # Bad key files: exit 2, a message naming --key and the file, never the bytes.
    bad = {
        "short.key": KEY[:31] + "\n",
        "long.key": KEY + "0\n",
        "nothex.key": KEY[:20] + "zz" + KEY[22:] + "\n",
        "crlf.key": KEY + "\r\n",
        "zero.key": "0" * 32 + "\n",
        "empty.key": "",
        "two_lines.key": KEY + "\n" + KEY + "\n",
    }
    for name, text in bad.items():
        path = write(name, text)
        r = run([args.decoder, "--key", path, log])
        if r.returncode != 2 or "--key" not in r.stderr or "key" not in r.stderr[14:] or r.stdout:
            errors.append(f"{name}: exit {r.returncode}, stdout {len(r.stdout)} bytes, stderr {r.stderr!r}")
        if KEY[:16] in r.stderr.lower() or KEY[-16:] in r.stderr.lower():
            errors.append(f"{name}: the message quotes the key file: {r.stderr!r}")
    for path in (w("missing.key"), args.work):
        r = run([args.decoder, "--key", path, log])
        if r.returncode != 2 or "--key" not in r.stderr:
            errors.append(f"{path}: exit {r.returncode}, stderr {r.stderr!r}")
    # A lockstep capture: the tick is the latest Sync's, never moved on by the timestamps, so
    # the verdicts are the same for any --step-ms (which only logs without Sync frames use).
    ls_log, ls_expected = w("lockstep.log"), w("lockstep.expected")
    r = run([args.writer, "--lockstep", KEY, ls_log, ls_expected])
    if r.returncode != 0:
        errors.append(f"write_secured_log --lockstep: {r.returncode} {r.stderr}")
    else:
        ls_want = open(ls_expected).read().split()
        for step in ("20", "1", "255"):
            r = run([args.decoder, "--json", "--key", key, "--step-ms", step, ls_log])
            recs = [json.loads(x) for x in r.stdout.splitlines() if x]
            if r.returncode != 0 or len(recs) != len(ls_want):
                errors.append(f"lockstep --step-ms {step}: exit {r.returncode}, {len(recs)} records for {len(ls_want)} lines")
            for rec, verdict in zip(recs, ls_want):
                if rec.get("auth", "-") != verdict:
                    errors.append(f"lockstep --step-ms {step}: line {rec['line']}: auth {rec.get('auth', '-')}, expected {verdict}")
        for v in ("authentic", "stale", "out_of_window", "bad_mac"):
            if v not in ls_want:
                errors.append(f"the lockstep log has no frame whose verdict is {v}")

    r = run([args.decoder, "--help"])
    if "--key" not in r.stdout or KEY in r.stdout:
        errors.append("--help does not document --key")

    for e in errors:
        print("MISMATCH " + e)
    print(f"verdicts: {got}: " + ("FAIL" if errors else "PASS"))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())

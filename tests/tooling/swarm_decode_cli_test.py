#!/usr/bin/python3
"""swarm_decode and swarm_dbc command lines: exit codes, stdin, streaming, --summary, --json."""

import argparse
import json
import os
import subprocess
import sys
import tempfile

failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def run(cmd, stdin=None):
    return subprocess.run(cmd, input=stdin, capture_output=True, text=True, timeout=60)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--decoder", required=True)
    ap.add_argument("--dbc-tool", required=True)
    ap.add_argument("--log", required=True)
    a = ap.parse_args()
    dec = a.decoder
    with open(a.log) as f:
        log = f.read()
    n_lines = len([x for x in log.splitlines() if x.strip()])

    r = run([dec, "--help"])
    check(r.returncode == 0 and "--json" in r.stdout and "--summary" in r.stdout, "swarm_decode --help")
    r = run([dec, "--no-such-option"])
    check(r.returncode == 2, f"unknown option exits 2 (got {r.returncode})")
    r = run([dec, "a.log", "b.log"])
    check(r.returncode == 2, f"two files exit 2 (got {r.returncode})")
    r = run([dec, "/nonexistent/x.log"])
    check(r.returncode == 2 and "cannot open" in r.stderr, f"missing file exits 2 (got {r.returncode})")

    r = run([dec, a.log])
    check(r.returncode == 0, f"sample log decodes, exit 0 (got {r.returncode}: {r.stderr[:200]})")
    out = r.stdout.splitlines()
    check(len(out) == n_lines, f"one output line per frame ({len(out)} vs {n_lines})")
    check(any(" REJECTED bad_crc" in x for x in out), "bad CRC frames reported as REJECTED bad_crc")
    check(any(" REJECTED can_fd" in x for x in out), "CAN FD frame of an E2E message reported as REJECTED can_fd")
    check(any(" REJECTED wrong_dlc" in x and "##" in x for x in out),
          "CAN FD frame of a secured message with 8 bytes reported as REJECTED wrong_dlc")
    check(any("auth=unverified" in x and "Freshness=" in x for x in out),
          "a secured CAN FD frame decoded, auth=unverified without --key")
    check(any("AgentPose node=1 " in x and "PosX=" in x for x in out), "AgentPose decoded with fields")
    check(any("Mode=formation" in x for x in out), "enumerations print their value names")

    r2 = run([dec, "-"], stdin=log)
    check(r2.returncode == 0 and r2.stdout == r.stdout, "'-' reads stdin")
    r3 = run([dec], stdin=log)
    check(r3.returncode == 0 and r3.stdout == r.stdout, "no argument reads stdin")

    r = run([dec, "--json", a.log])
    objs = [json.loads(x) for x in r.stdout.splitlines()]
    check(r.returncode == 0 and len(objs) == n_lines, "--json: one object per frame")
    ok = [o for o in objs if o["status"] == "ok"]
    check(ok and all({"Crc", "Counter"} <= set(o["signals"]) for o in ok), "--json includes Crc and Counter")
    check(all(k in objs[0] for k in ("t", "iface", "id", "data", "status")), "--json keys")

    r = run([dec, "--summary", a.log])
    check(r.returncode == 0 and "status ok:" in r.stderr and "message AgentPose:" in r.stderr
          and "status bad_crc:" in r.stderr, "--summary counts to stderr")

    bad = log.splitlines()[:3] + ["this is not candump", "", "(1.0) vcan0 123#0"] + log.splitlines()[3:5]
    r = run([dec, "--summary", "-"], stdin="\n".join(bad) + "\n")
    check(r.returncode == 1, f"malformed lines exit 1 (got {r.returncode})")
    check("<stdin>:4: malformed line" in r.stderr and "<stdin>:6: malformed line" in r.stderr,
          "malformed lines reported with line numbers")
    check("malformed lines: 2" in r.stderr, "malformed lines counted")
    check(len(r.stdout.splitlines()) == 5, "the good lines around them still decode")

    # Streaming: output appears before stdin is closed (candump -L vcan0 | swarm_decode).
    p = subprocess.Popen([dec], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    p.stdin.write(log.splitlines()[0] + "\n")
    p.stdin.flush()
    first = p.stdout.readline()
    check(first.strip() != "", "output is flushed per line")
    p.stdin.close()
    p.wait(timeout=30)

    # Hostile input (issue 9 section 7).
    with tempfile.TemporaryDirectory() as d:
        r = run([dec, d])
        check(r.returncode == 2 and "is a directory" in r.stderr,
              f"a directory is refused with the reason (exit {r.returncode}: {r.stderr!r})")
    r = run([dec, "/nonexistent/x.log"])
    check("No such file or directory" in r.stderr, f"a missing file's message says why ({r.stderr!r})")
    bad_iface = b"(1.000000) vcan\xff0 0C800001#0011223344556677\n"
    r = subprocess.run([dec, "--json", "-"], input=bad_iface, capture_output=True, timeout=60)
    check(r.returncode == 1 and b"not UTF-8" in r.stderr and b"vcan\\xFF0" in r.stderr,
          f"--json: an interface name that is not UTF-8 is a malformed line, no abort "
          f"(exit {r.returncode}: {r.stderr[:200]!r})")
    nasty = b"(1.0) vcan0 123#\x1b[2J\x1b]0;owned\x07" + b"Z" * 2000 + b"\x00\n"
    r = subprocess.run([dec, "-"], input=nasty, capture_output=True, timeout=60)
    err_lines = r.stderr.split(b"\n")
    check(r.returncode == 1 and all(32 <= c < 127 for c in r.stderr.replace(b"\n", b""))
          and max(len(x) for x in err_lines) < 200 and b"\\x1B[2J" in r.stderr,
          f"a malformed line is echoed escaped and cut ({r.stderr[:200]!r})")
    r = subprocess.run([dec, "-"], input=b"(1.000000) vcan0 20000080#0000000000000000_9\n",
                       capture_output=True, timeout=60)
    check(r.returncode == 0 and b"20000080#0000000000000000_9 REJECTED error_frame" in r.stdout,
          f"an error frame keeps its _X DLC suffix ({r.stdout!r})")
    many = b"junk\n" * 150 + log.splitlines()[0].encode() + b"\n"
    r = subprocess.run([dec, "-"], input=many, capture_output=True, timeout=60)
    check(r.returncode == 1 and r.stderr.count(b": malformed line: ") == 100
          and b"150 malformed lines in all" in r.stderr and len(r.stdout.splitlines()) == 1,
          f"the echo stops after 100 malformed lines, the count is given "
          f"({r.stderr.count(b': malformed line: ')} echoed)")
    # Peak memory of the decoder (the child's maxrss; this process stays small, so the fork
    # before exec does not count): a 50 MB line took 150 MB before lines were cut.
    import resource
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "big.log")
        with open(path, "wb") as f:
            f.write(b"(1.0) vcan0 123#")
            for _ in range(50):
                f.write(b"A" * 1_000_000)
            f.write(b"\n" + log.splitlines()[0].encode() + b"\n")
        r = subprocess.run([dec, path], capture_output=True, timeout=120)
        rss_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    check(r.returncode == 1 and b"line of 50000016 bytes, longer than 4096" in r.stderr
          and len(r.stdout.splitlines()) == 1 and rss_mb < 40,
          f"a 50 MB line is cut and skipped in bounded memory (peak {rss_mb:.0f} MB; exit "
          f"{r.returncode}: {r.stderr[:120]!r})")

    # swarm_dbc
    r = run([a.dbc_tool, "--help"])
    check(r.returncode == 0 and "--markdown" in r.stdout and "--output" in r.stdout, "swarm_dbc --help")
    r = run([a.dbc_tool, "--bogus"])
    check(r.returncode == 2, f"swarm_dbc unknown option exits 2 (got {r.returncode})")
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "x.dbc")
        r = run([a.dbc_tool, "--output", path])
        with open(path) as f:
            text = f.read()
        check(r.returncode == 0 and text == run([a.dbc_tool]).stdout, "--output FILE equals stdout")
        check("0.01" in text and "0.00999" not in text, "scales print exactly")
    r = run([a.dbc_tool, "--markdown"])
    check(r.returncode == 0 and "| AgentPose |" in r.stdout, "--markdown prints the tables")

    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

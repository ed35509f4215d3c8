#!/usr/bin/python3
"""Every flag of every user-facing program refuses a bad value: exit status 2, a message that
names the flag (and, for values that stand for scenario keys, the key and the scenario's
limit), nothing run and nothing written. One good value per program shows the check is not
refusing everything.

    cli_flags_test.py --bin-dir BUILD_DIR --scenario scenarios/v_flight_5.toml
"""

import argparse
import os
import subprocess
import sys
import tempfile

failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def run(cmd, cwd, timeout=120):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=cwd,
                          errors="replace")


class Ran:
    """A refusal is immediate: a program still running after 20 s took the value."""
    returncode = "still running after 20 s"
    stderr = ""


def refused(prog, args, fragments, cwd, what=None):
    """prog args must exit 2, print every fragment on stderr, and leave cwd empty."""
    before = set(os.listdir(cwd))
    try:
        r = run([prog] + args, cwd, timeout=20)
    except subprocess.TimeoutExpired:
        r = Ran()
    after = set(os.listdir(cwd))
    for f in after - before:  # so that the next check starts from an empty folder
        subprocess.run(["rm", "-rf", os.path.join(cwd, f)])
    name = os.path.basename(prog)
    label = what or f"{name} {' '.join(repr(a) if a == '' or ' ' in a else a for a in args)}"
    missing = [f for f in fragments if f not in r.stderr]
    printable = all(32 <= ord(c) < 127 or c == "\n" for c in r.stderr)
    ok = r.returncode == 2 and not missing and after == before and printable
    detail = "" if ok else (f" [exit {r.returncode}, missing {missing}, new files "
                            f"{sorted(after - before)}, stderr {r.stderr.strip()[:300]!r}]")
    check(ok, f"refused: {label}{detail}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--scenario", required=True)
    a = ap.parse_args()
    b = os.path.abspath(a.bin_dir)
    sim = os.path.join(b, "sim_host", "swarm_sim")
    node = os.path.join(b, "sim_host", "swarm_node")
    rec = os.path.join(b, "sim_host", "swarm_pil_record")
    chk = os.path.join(b, "sim_host", "swarm_pil_check")
    dec = os.path.join(b, "tools", "swarm_decode", "swarm_decode")
    dbc = os.path.join(b, "tools", "swarm_dbc", "swarm_dbc")
    S = os.path.abspath(a.scenario)

    with tempfile.TemporaryDirectory() as cwd:
        out = ["-s", S, "-o", "run"]
        limit_d = "run.duration_s must be > 0 and <= 100000"
        limit_s = "run.seed must be between 0 and 9223372036854775807"
        # --- swarm_sim: the scenario's keys, with the file's limits ---
        for v, msg in (("nan", "run.duration_s must be a finite number"),
                       ("inf", "run.duration_s must be a finite number"),
                       ("-inf", "run.duration_s must be a finite number"),
                       ("1e9", limit_d), ("100000.5", limit_d), ("0", limit_d),
                       ("-1", limit_d), ("1e-400", "run.duration_s"), ("", "must be a number"),
                       ("ten", "must be a number"), ("5 s", "must be a number")):
            refused(sim, out + ["--duration", v], ["--duration", msg], cwd)
        for v in ("-1", "9223372036854775808", "18446744073709551615", "18446744073709551616",
                  "340282366920938463463374607431768211456"):
            refused(sim, out + ["--seed", v], ["--seed", limit_s], cwd)
        for v in ("1.5", "1e3", "0x10", "nan", "", "one"):
            refused(sim, out + ["--seed", v], ["--seed", "run.seed must be an integer"], cwd)
        refused(sim, out + ["--algorithm", "dfrpsr2"], ["--algorithm", "run.algorithm"], cwd)
        refused(sim, out + ["--algorithm", ""], ["--algorithm", "run.algorithm"], cwd)
        # --- swarm_sim: its own flags ---
        refused(sim, ["-s", S, "--out", ""], ["--out", "must not be empty"], cwd)
        refused(sim, ["-s", S, "-o", ""], ["--out", "must not be empty"], cwd)
        refused(sim, ["-s", "", "-o", "run"], ["--scenario", "must not be empty"], cwd)
        refused(sim, ["-o", "run"], ["--scenario"], cwd)
        for v in ("0", "65", "-1", "1.5", "nan", "", "4294967297"):
            refused(sim, out + ["--threads", v], ["--threads"], cwd)
        refused(sim, out + ["--order", "random"], ["--order"], cwd)
        for v in ("nan", "inf", "0", "-1", "0.0001", "1e7", "", "fast"):
            refused(sim, out + ["--can", "vcan0", "--realtime", v], ["--realtime"], cwd)
        for v in ("", "a/b", "vcan 0", "sixteen_chars_xx", "vc\x1bn"):
            refused(sim, out + ["--can", v], ["--can"], cwd)
        refused(sim, out + ["--can", "vcan0", "--hosted", "--plant", "x:y"], ["--plant"], cwd)
        refused(sim, out + ["--can", "vcan0", "--hosted", "--spawn", ""], ["--spawn",
                "must not be empty"], cwd)
        for v in ("0", "-5", "3600001", "nan", "1e3", ""):
            refused(sim, out + ["--can", "vcan0", "--hosted", "--node-timeout-ms", v],
                    ["--node-timeout-ms"], cwd)
            refused(sim, out + ["--can", "vcan0", "--hosted", "--start-timeout-ms", v],
                    ["--start-timeout-ms"], cwd)
        refused(sim, out + ["--can", "vcan0", "--can-filter", "some"], ["--can-filter"], cwd)
        refused(sim, out + ["--hosted"], ["--hosted"], cwd)
        refused(sim, out + ["--realtime", "1"], ["--realtime"], cwd)
        refused(sim, out + ["--no-such-flag"], ["--no-such-flag"], cwd)
        # An unexpected argument is named even when it also leaves a required option out or
        # comes with another bad value (CLI11 alone reported only "--scenario is required").
        refused(sim, ["--bogus"], ["--bogus", "not expected"], cwd)
        refused(sim, ["-o", "run", "--bogus"], ["--bogus", "not expected"], cwd)
        refused(sim, out + ["--threads", "0", "--bogus"], ["--bogus", "not expected"], cwd)
        refused(sim, ["-s", S, "run"], ["run", "not expected"], cwd, "swarm_sim -s S run")
        # The escape of a value in a message: control characters never reach the terminal.
        refused(sim, out + ["--duration", "\x1b[2J"], ["--duration", "\\x1B[2J"], cwd)

        # --- swarm_node ---
        nb = ["-s", S]
        for v in ("0", "65", "-1", "", "x"):
            refused(node, nb + ["--id", v], ["--id"], cwd)
        refused(node, nb + ["--id", "1", "--algorithm", "x"], ["--algorithm", "run.algorithm"],
                cwd)
        for flag in ("--can", "--plant"):
            for v in ("", "a/b", "sixteen_chars_xx"):
                refused(node, nb + ["--id", "1", flag, v], [flag], cwd)
        refused(node, nb + ["--id", "1", "--diagnostics", ""], ["--diagnostics"], cwd)
        for flag in ("--timeout-ms", "--start-timeout-ms"):
            for v in ("0", "-1", "3600001", "nan", ""):
                refused(node, nb + ["--id", "1", flag, v], [flag], cwd)
        refused(node, ["-s", "", "--id", "1"], ["--scenario", "must not be empty"], cwd)
        refused(node, ["--bogus"], ["--bogus", "not expected"], cwd)
        refused(node, nb + ["--bogus"], ["--bogus", "not expected"], cwd)

        # --- swarm_pil_record ---
        rb = ["-s", S, "-a", "1", "-o", "t.trace"]
        for v, msg in (("nan", "finite"), ("1e9", limit_d), ("0", limit_d), ("", "number")):
            refused(rec, rb + ["--duration", v], ["--duration", msg], cwd)
        for v, msg in (("0", "swarm.agents must be between 1 and"),
                       ("65", "swarm.agents must be between 1 and"),
                       ("-1", "swarm.agents must be between 1 and"),
                       ("1.5", "swarm.agents must be an integer"), ("", "swarm.agents")):
            refused(rec, rb + ["--agents", v], ["--agents", msg], cwd)
        for v in ("0", "6", "-1", "x", ""):
            refused(rec, ["-s", S, "-a", v, "-o", "t.trace"], ["--agent"], cwd)
        refused(rec, ["-s", S, "-a", "1", "-o", ""], ["--out", "must not be empty"], cwd)
        refused(rec, ["-s", "", "-a", "1", "-o", "t"], ["--scenario", "must not be empty"], cwd)
        refused(rec, ["-s", S, "-a", "1", "-a", "2", "-o", "t.trace"], ["{agent}"], cwd)
        refused(rec, ["--bogus"], ["--bogus", "not expected"], cwd)

        # --- swarm_pil_check ---
        bud = ["budget", "r.result"]
        for flag, vals in (("--core-hz", ("nan", "0", "-1", "1e11", "inf", "")),
                           ("--cpi", ("nan", "0", "-1", "101", "")),
                           ("--fraction", ("nan", "0", "1.5", "-0.1", "")),
                           ("--icount-shift", ("11", "-1", "40", "x", ""))):
            for v in vals:
                refused(chk, bud + [flag, v], [flag], cwd)
        refused(chk, bud + ["--report", ""], ["--report", "must not be empty"], cwd)
        refused(chk, bud + ["--title", ""], ["--title", "must not be empty"], cwd)
        refused(chk, ["compare", "", "r"], ["trace", "must not be empty"], cwd)
        refused(chk, ["replay", ""], ["trace", "must not be empty"], cwd)
        refused(chk, ["budget"], ["results"], cwd)
        refused(chk, [], ["subcommand"], cwd)
        refused(chk, ["budget", "--bogus"], ["--bogus", "not expected"], cwd)

        # --- swarm_decode, swarm_dbc ---
        refused(dec, [""], ["must not be empty"], cwd)
        refused(dec, ["--bogus"], ["--bogus"], cwd)
        refused(dbc, ["--output", ""], ["--output", "must not be empty"], cwd)
        refused(dbc, ["-o", ""], ["--output", "must not be empty"], cwd)
        refused(dbc, ["--bogus"], ["--bogus"], cwd)

        # --- the good values still work (the checks are not refusing everything) ---
        r = run([sim, "-s", S, "-o", "good", "--duration", "0.5", "--seed", "9223372036854775807",
                 "--algorithm", "sense_avoid", "--threads", "2", "-q"], cwd)
        check(r.returncode == 0 and os.path.isfile(os.path.join(cwd, "good", "manifest.json")),
              f"swarm_sim with good values runs (exit {r.returncode}: {r.stderr[-300:]!r})")
        r = run([rec, "-s", S, "-a", "1", "-o", "t.trace", "--duration", "0.2", "--agents", "7",
                 "-q"], cwd)
        check(r.returncode == 0, f"swarm_pil_record with good values runs (exit {r.returncode}: "
              f"{r.stderr[-300:]!r})")
        r = run([dbc, "-o", "x.dbc"], cwd)
        check(r.returncode == 0, "swarm_dbc -o FILE works")

    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""lint.freestanding_catches: proves tools/check_freestanding.py cannot silently pass.

Runs the checker (as a program, exactly as lint.freestanding does) over tests/lint/fixtures/
and compares what it reports with the `// expect: rule[, rule]` markers in the fixtures:
every marked line must be reported with exactly its rules, nothing else may be reported
(clean.cpp holds look-alikes that are fine), every rule the checker knows must be expected
somewhere, the host-only hal/linux/ fixture must be skipped, and the exit codes must be 1
with hits and 0 without.

    check_fixtures.py CHECKER FIXTURE_DIR
"""

import os
import re
import subprocess
import sys

HIT_RE = re.compile(r"^(?P<path>[^\s:][^:]*):(?P<line>\d+): (?P<rule>[a-z][a-z-]*): ")
EXPECT_RE = re.compile(r"//\s*expect:\s*(?P<rules>[a-z][a-z, -]*)")


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    checker, fixtures = sys.argv[1], os.path.abspath(sys.argv[2])
    py = sys.executable
    errors = []

    rc, out, err = run([py, checker, "--list-rules"])
    rules = {line.split(":", 1)[0] for line in out.splitlines() if line.strip()}
    if rc != 0 or not rules:
        print(f"--list-rules failed (exit {rc}):\n{out}{err}")
        return 1

    expected = set()
    for dirpath, _, files in os.walk(fixtures):
        for f in files:
            if f.endswith(".md"):
                continue
            fp = os.path.join(dirpath, f)
            rel = os.path.relpath(fp, fixtures)
            with open(fp, encoding="utf-8") as fh:
                for no, line in enumerate(fh, start=1):
                    m = EXPECT_RE.search(line)
                    if m:
                        for r in m.group("rules").split(","):
                            expected.add((rel, no, r.strip()))

    unknown = {r for _, _, r in expected} - rules
    if unknown:
        errors.append(f"fixtures expect rules the checker does not have: {sorted(unknown)}")
    untested = rules - {r for _, _, r in expected}
    if untested:
        errors.append(f"rules with no fixture line: {sorted(untested)}")

    rc, out, err = run([py, checker, "--root", fixtures, fixtures])
    reported = set()
    for line in out.splitlines():
        m = HIT_RE.match(line)
        if m:
            reported.add((m.group("path"), int(m.group("line")), m.group("rule")))
    if rc != 1:
        errors.append(f"checker exited {rc} over the fixtures, expected 1\n{err}")
    for rel, no, r in sorted(expected - reported):
        errors.append(f"MISSED   {rel}:{no}: {r}")
    for rel, no, r in sorted(reported - expected):
        errors.append(f"SPURIOUS {rel}:{no}: {r}")
    if any(p.startswith("hal" + os.sep + "linux") for p, _, _ in reported):
        errors.append("the host-only folder hal/linux/ was scanned")

    # The same host-only file is scanned when the exclusion is switched off.
    rc, out, _ = run([py, checker, "--root", fixtures, "--no-exclude",
                      os.path.join(fixtures, "hal")])
    if rc != 1 or "host_only.cpp" not in out:
        errors.append(f"hal/linux/host_only.cpp not reported with --no-exclude (exit {rc})")

    rc, out, err = run([py, checker, "--root", fixtures, os.path.join(fixtures, "clean.cpp")])
    if rc != 0:
        errors.append(f"checker exited {rc} on clean.cpp alone, expected 0\n{out}{err}")

    if errors:
        print("\n".join(errors))
        print(f"FAILED: {len(errors)} problem(s)")
        return 1
    print(f"ok: {len(expected)} expected hits over {len(rules)} rules all reported, "
          f"nothing spurious")
    return 0


if __name__ == "__main__":
    sys.exit(main())

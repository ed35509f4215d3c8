#!/usr/bin/env python3
"""The bit-for-bit guard of refactors: SHA-256 of every output the simulator and the
processor-in-the-loop recorder write, against a committed fixture.

    output_digests.py --sim BUILD/sim_host/swarm_sim --pil-record BUILD/sim_host/swarm_pil_record \
        --check                     # every digest equal to tests/data/output_digests.json, exit 0
    output_digests.py ... --update  # rewrite the fixture (commit it with the reason)

What is digested:
- every scenario in scenarios/*.toml flown with both algorithms (run.algorithm overridden by
  --algorithm): the exit status, frames.log, trace.csv and metrics.json;
- the PIL traces of the mcu tests' reference run (scenarios/paper.toml, agents 1 and 4, as
  tests/mcu records them): the trace holds every tick's HAL inputs and the controller's outputs
  (motion commands, setpoints, sent frames); the Cortex-M image's result file must equal those
  outputs bit for bit (mcu.pil_*), so the traces stand for the PIL outputs without QEMU.

metrics.json carries the build in its run identity. Before it is hashed, exactly these values of
its "run" object are replaced, in the file's bytes, by "-": "version" (0.1.0 (git COMMIT)), "id"
(a hash over the version) and "scenario_file" (the path as typed), and so is the top-level
"file" (the same path as typed: absolute here, so without this the fixture held the checkout's
location and no other checkout could pass). Every other byte counts.

A behaviour change (another issue) changes digests on purpose: rerun with --update and say in
the commit why the outputs changed.
"""

import argparse
import concurrent.futures
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

FORMAT = "swarm output digests 1"
ALGORITHMS = ("dfrpsr", "sense_avoid")
RUN_FILES = ("frames.log", "trace.csv", "metrics.json")
VOLATILE_RUN_KEYS = ("version", "id", "scenario_file")
VOLATILE_TOP_KEYS = ("file",)
# The mcu tests' reference PIL run (tests/mcu/CMakeLists.txt: SWARM_MCU_SCENARIO, _LEADER,
# _FOLLOWER defaults).
PIL_SCENARIO = "paper.toml"
PIL_AGENTS = (1, 4)
# swarm_sim exits 0 (bounds kept) or 7 (complete, a bound broken); both are outputs to guard.
RUN_EXITS = (0, 7)


def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def metrics_digest(path):
    raw = open(path, "rb").read()
    run = json.loads(raw).get("run", {})
    for key in VOLATILE_RUN_KEYS:
        if key not in run:
            raise RuntimeError(f"{path}: run.{key} is missing (the fixture's rule expects it)")
        value = json.dumps(run[key]).encode()
        pattern = re.escape(b'"' + key.encode() + b'": ' + value)
        raw, n = re.subn(pattern, b'"' + key.encode() + b'": "-"', raw, count=1)
        if n != 1:
            raise RuntimeError(f"{path}: cannot find run.{key} in the file's bytes")
    top = json.loads(raw)
    for key in VOLATILE_TOP_KEYS:
        if key not in top:
            raise RuntimeError(f"{path}: {key} is missing (the fixture's rule expects it)")
        pattern = re.escape(b'\n  "' + key.encode() + b'": ' + json.dumps(top[key]).encode())
        raw, n = re.subn(pattern, b'\n  "' + key.encode() + b'": "-"', raw, count=1)
        if n != 1:
            raise RuntimeError(f"{path}: cannot find {key} in the file's bytes")
    return hashlib.sha256(raw).hexdigest()


def fly(sim, scenario_path, algorithm, out_dir):
    cmd = [sim, "--scenario", scenario_path, "--algorithm", algorithm, "--out", out_dir, "--quiet"]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode not in RUN_EXITS:
        raise RuntimeError(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr[-2000:]}")
    entry = {"exit": p.returncode}
    for name in RUN_FILES:
        path = os.path.join(out_dir, name)
        entry[name] = metrics_digest(path) if name == "metrics.json" else sha256_file(path)
    shutil.rmtree(out_dir, ignore_errors=True)  # a full trace.csv is large
    return entry


def record_pil(record, scenario_path, out_dir):
    os.makedirs(out_dir, exist_ok=True)
    cmd = [record, "--scenario", scenario_path, "--out", os.path.join(out_dir, "agent{agent}.trace")]
    for a in PIL_AGENTS:
        cmd += ["--agent", str(a)]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr[-2000:]}")
    return {f"agent{a}.trace": sha256_file(os.path.join(out_dir, f"agent{a}.trace")) for a in PIL_AGENTS}


def compute(args):
    scen_dir = args.scenarios
    names = sorted(n for n in os.listdir(scen_dir) if n.endswith(".toml"))
    if not names:
        raise RuntimeError(f"{scen_dir}: no *.toml scenario")
    work = tempfile.mkdtemp(prefix="output_digests.", dir=args.work)
    try:
        jobs = {}
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            # The PIL recording is one of the longest jobs: start it first.
            pil = pool.submit(record_pil, args.pil_record, os.path.join(scen_dir, PIL_SCENARIO),
                              os.path.join(work, "pil"))
            for n in names:
                for alg in ALGORITHMS:
                    key = f"{n[:-5]}.{alg}"
                    jobs[key] = pool.submit(fly, args.sim, os.path.join(scen_dir, n), alg,
                                            os.path.join(work, key))
            runs = {k: jobs[k].result() for k in sorted(jobs)}
            pil_digests = pil.result()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {
        "format": FORMAT,
        "metrics_json": "bytes with run." + ", run.".join(VOLATILE_RUN_KEYS) + ", "
                        + ", ".join(VOLATILE_TOP_KEYS) + " replaced by \"-\"",
        "runs": runs,
        "pil": {"scenario": PIL_SCENARIO, "traces": pil_digests},
    }


def differences(want, got):
    out = []
    wr, gr = want.get("runs", {}), got["runs"]
    for k in sorted(set(wr) | set(gr)):
        if k not in wr:
            out.append(f"{k}: not in the fixture (a new scenario? --update)")
        elif k not in gr:
            out.append(f"{k}: in the fixture, but no such scenario now")
        else:
            for field in ("exit",) + RUN_FILES:
                if wr[k].get(field) != gr[k].get(field):
                    out.append(f"{k}: {field} differs: fixture {wr[k].get(field)}, now {gr[k].get(field)}")
    wp, gp = want.get("pil", {}), got["pil"]
    if wp.get("scenario") != gp["scenario"]:
        out.append(f"pil: scenario {wp.get('scenario')} in the fixture, {gp['scenario']} now")
    for k in sorted(set(wp.get("traces", {})) | set(gp["traces"])):
        if wp.get("traces", {}).get(k) != gp["traces"].get(k):
            out.append(f"pil {k}: differs: fixture {wp.get('traces', {}).get(k)}, now {gp['traces'].get(k)}")
    return out


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="Exit status: 0 equal (or fixture written), 1 digests differ, "
                                        "2 usage error, 3 a run failed.")
    ap.add_argument("--sim", required=True, help="swarm_sim executable")
    ap.add_argument("--pil-record", required=True, help="swarm_pil_record executable")
    ap.add_argument("--scenarios", default=os.path.join(root, "scenarios"), help="folder of *.toml")
    ap.add_argument("--fixture", default=os.path.join(root, "tests", "data", "output_digests.json"))
    ap.add_argument("--work", default=None, help="folder for the temporary runs (default: TMPDIR)")
    ap.add_argument("-j", "--jobs", type=int, default=2, help="runs at a time (default 2)")
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="compare with the fixture")
    mode.add_argument("--update", action="store_true", help="write the fixture")
    args = ap.parse_args()
    if args.jobs < 1:
        ap.error("--jobs must be at least 1")

    start = time.monotonic()
    try:
        got = compute(args)
    except RuntimeError as e:
        print(f"output_digests: {e}", file=sys.stderr)
        return 3
    n = len(got["runs"])
    took = f"{n} runs and {len(got['pil']['traces'])} PIL traces in {time.monotonic() - start:.1f} s"
    if args.update:
        os.makedirs(os.path.dirname(os.path.abspath(args.fixture)), exist_ok=True)
        with open(args.fixture, "w") as f:
            json.dump(got, f, indent=1, sort_keys=True)
            f.write("\n")
        print(f"output_digests: wrote {args.fixture}: {took}")
        return 0
    try:
        want = json.load(open(args.fixture))
    except (OSError, ValueError) as e:
        print(f"output_digests: {args.fixture}: {e}", file=sys.stderr)
        return 2
    if want.get("format") != FORMAT:
        print(f"output_digests: {args.fixture}: not a '{FORMAT}' file", file=sys.stderr)
        return 2
    diff = differences(want, got)
    for line in diff:
        print("DIFFERS " + line)
    if diff:
        print(f"output_digests: {len(diff)} difference(s) against {args.fixture} ({took}); "
              "a deliberate behaviour change: --update and say why in the commit")
        return 1
    print(f"output_digests: every digest equal to {args.fixture}: {took}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

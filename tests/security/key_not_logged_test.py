#!/usr/bin/python3
"""The swarm key of a scenario ([security] key_file, issue 12) is read at start and never
printed or logged: a run with a key leaves no trace of it (hex in either case, or its raw
bytes) in any output file, on stdout or stderr, and `--help` neither; a missing, malformed or
all-zero key file stops the run at start with a non-zero exit and a file:line:key message that
does not quote the file. The same for a hosted node (`swarm_node --key-file FILE`, with --node):
a bad key file is exit 2 with a message naming the file and what is wrong, never its bytes;
a good one passes the key check and the node goes on to its interfaces (exit 5 where there
is no CAN, with nothing of the key on stdout or stderr).

Exit status 0 when all holds, 1 otherwise."""

import argparse
import os
import shutil
import subprocess
import sys

KEY = "c0ffee11d00dfeed5eed1234abcd9876"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim", required=True)
    ap.add_argument("--scenario", required=True, help="a scenario without [security]")
    ap.add_argument("--work", required=True)
    ap.add_argument("--node", help="swarm_node, to check its --key-file too")
    args = ap.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(os.path.join(args.work, "keys"))
    errors = []
    base = open(args.scenario).read()
    secrets = [KEY.encode(), KEY.upper().encode(), bytes.fromhex(KEY)]

    def scenario(name, key_file):
        path = os.path.join(args.work, name)
        with open(path, "w") as f:
            f.write(base + f'\n[security]\nkey_file = "{key_file}"\n')
        return path, base.count("\n") + 3  # the key_file line

    def leaks(blob):
        return [s for s in secrets if s in blob]

    with open(os.path.join(args.work, "keys", "swarm.key"), "w") as f:
        f.write(KEY + "\n")
    path, _ = scenario("keyed.toml", "keys/swarm.key")
    out = os.path.join(args.work, "out")
    r = subprocess.run([args.sim, "--scenario", path, "--out", out, "--duration", "2"], capture_output=True)
    if r.returncode != 0:
        errors.append(f"keyed run: exit {r.returncode}: {r.stderr.decode(errors='replace')}")
    if leaks(r.stdout) or leaks(r.stderr):
        errors.append("the key is on stdout/stderr")
    files = 0
    for root, _, names in os.walk(out):
        for n in names:
            files += 1
            with open(os.path.join(root, n), "rb") as f:
                if leaks(f.read()):
                    errors.append(f"the key is in {os.path.relpath(os.path.join(root, n), out)}")
    if files < 3:
        errors.append(f"the run wrote only {files} files")
    r = subprocess.run([args.sim, "--help"], capture_output=True)
    if leaks(r.stdout) or leaks(r.stderr):
        errors.append("the key is in --help")

    bad = {
        "missing": None,
        "short": KEY[:30] + "\n",
        "nothex": "g" + KEY[1:] + "\n",
        "zero": "0" * 32 + "\n",
        "trailing": KEY + "\nextra\n",
    }
    for name, text in bad.items():
        key_file = f"keys/{name}.key"
        if text is not None:
            with open(os.path.join(args.work, key_file), "w") as f:
                f.write(text)
        path, line = scenario(f"bad_{name}.toml", key_file)
        r = subprocess.run([args.sim, "--scenario", path, "--out", os.path.join(args.work, "bad_out"),
                            "--duration", "1"], capture_output=True, text=True)
        where = f"{path}:{line}: security.key_file:"
        if r.returncode == 0 or where not in r.stderr:
            errors.append(f"{name}: exit {r.returncode}, stderr {r.stderr!r} (expected {where!r})")
        if KEY[:12] in r.stderr.lower() or KEY[-12:] in r.stderr.lower():
            errors.append(f"{name}: the message quotes the key file: {r.stderr!r}")

    if args.node:
        node_checks = 0
        r = subprocess.run([args.node, "--help"], capture_output=True, text=True)
        if r.returncode != 0 or "--key-file" not in r.stdout:
            errors.append(f"swarm_node --help: exit {r.returncode}, no --key-file")
        # The node's key files sit deep (past the 160 bytes a message keeps of a path), so
        # the check does not depend on where the checkout is: the message must keep the end.
        deep = os.path.join(args.work, *(["a_rather_long_directory_name"] * 8), "keys")
        os.makedirs(deep)
        for name, text in bad.items():
            if text is not None:
                with open(os.path.join(deep, f"{name}.key"), "w") as f:
                    f.write(text)
        for name, text in bad.items():
            key_file = os.path.join(deep, f"{name}.key")
            r = subprocess.run([args.node, "--scenario", args.scenario, "--id", "2", "--can", "nosuch9",
                                "--key-file", key_file, "--start-timeout-ms", "100"],
                               capture_output=True, text=True, timeout=60)
            node_checks += 1
            # The file is named (quoted, long paths cut) and what is wrong said.
            reason = {"missing": "cannot open", "zero": "all-zero"}.get(name, "must hold exactly 32")
            if r.returncode != 2 or not r.stderr.startswith("swarm_node: --key-file: ") or f"/keys/{name}.key'" not in r.stderr or reason not in r.stderr:
                errors.append(f"swarm_node {name}: exit {r.returncode}, stderr {r.stderr!r}")
            if KEY[:12] in r.stderr.lower() or KEY[-12:] in r.stderr.lower():
                errors.append(f"swarm_node {name}: the message quotes the key file: {r.stderr!r}")
        for scen, extra in ((args.scenario, ["--key-file", os.path.join(args.work, "keys", "swarm.key")]),
                            (os.path.join(args.work, "keyed.toml"), [])):
            r = subprocess.run([args.node, "--scenario", scen, "--id", "2", "--can", "nosuch9"] + extra,
                               capture_output=True, timeout=60)
            node_checks += 1
            if r.returncode != 5 or b"nosuch9" not in r.stderr:
                errors.append(f"swarm_node with a good key: exit {r.returncode} (expected 5, no interface): {r.stderr!r}")
            if leaks(r.stdout) or leaks(r.stderr):
                errors.append("swarm_node: the key is on stdout/stderr")
        print(f"swarm_node --key-file: {node_checks} runs checked")

    for e in errors:
        print("MISMATCH " + e)
    print(f"output files scanned: {files}: " + ("FAIL" if errors else "PASS"))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())

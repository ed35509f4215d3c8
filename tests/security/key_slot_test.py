#!/usr/bin/python3
"""The image key slot and tools/provision_key.py on a host build of the slot
(key_slot_probe): unprovisioned it is refused, provisioned it holds the key, a second
provisioning replaces it, an image without a slot and bad key files are errors, and the tool
never prints the key.

Exit status 0 when all holds, 1 otherwise."""

import argparse
import os
import shutil
import subprocess
import sys

KEY = "6bc1bee22e409f96e93d7e117393172a"
KEY2 = "ae2d8a571e03ac9c9eb76fac45af8e51"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--probe", required=True)
    ap.add_argument("--tool", required=True)
    ap.add_argument("--work", required=True)
    args = ap.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    errors = []
    img = os.path.join(args.work, "probe")
    shutil.copy2(args.probe, img)

    def key_file(name, text):
        p = os.path.join(args.work, name)
        with open(p, "w") as f:
            f.write(text)
        return p

    def tool(*a):
        return subprocess.run([sys.executable, args.tool, *a], capture_output=True, text=True)

    def probe(path, hexkey):
        return subprocess.run([path, hexkey]).returncode

    if probe(img, KEY) != 3:
        errors.append("the unprovisioned slot was not refused")
    r = tool("--key", key_file("k1", KEY + "\n"), img)
    if r.returncode != 0 or KEY in r.stdout + r.stderr:
        errors.append(f"provisioning: exit {r.returncode} {r.stdout!r} {r.stderr!r}")
    if probe(img, KEY) != 0:
        errors.append("the provisioned slot does not hold the key")
    out = os.path.join(args.work, "probe2")
    r = tool("--key", key_file("k2", KEY2.upper() + "\n"), "--output", out, img)
    shutil.copymode(img, out)
    if r.returncode != 0 or probe(out, KEY2) != 0 or probe(img, KEY) != 0:
        errors.append("re-provisioning into another file")
    for name, text in {"short": KEY[:31] + "\n", "zero": "0" * 32 + "\n", "junk": "x" * 32 + "\n"}.items():
        r = tool("--key", key_file(name, text), img)
        if r.returncode != 2 or KEY[:8] in r.stderr:
            errors.append(f"bad key {name}: exit {r.returncode} {r.stderr!r}")
    r = tool("--key", os.path.join(args.work, "missing"), img)
    if r.returncode != 2:
        errors.append(f"missing key file: exit {r.returncode}")
    noslot = key_file("noslot.bin", "no slot here")
    r = tool("--key", key_file("k3", KEY + "\n"), noslot)
    if r.returncode != 1 or "0 key slots" not in r.stderr:
        errors.append(f"image without a slot: exit {r.returncode} {r.stderr!r}")
    if probe(img, KEY) != 0:
        errors.append("a failed provisioning changed the image")
    for e in errors:
        print("MISMATCH " + e)
    print("FAIL" if errors else "PASS")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())

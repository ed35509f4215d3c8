#!/usr/bin/python3
"""mcu.frame_meter: what a keyed frame costs on the Cortex-M4F, piece by piece (AES-128 block,
one-block CMAC, FrameSecurity seal and open, a rejected open), under qemu-system-arm
-icount shift=0 (one instruction per virtual nanosecond; the image reads SysTick on the
processor clock).

Runs swarm_frame_meter.elf, writes a Markdown report and fails when sealing or opening a frame
takes more instructions than --max-frame-instructions (a regression bound, docs/MCU.md "Keyed
frames"). Exit 0 pass, 1 fail, 2 usage or the image did not run."""
import argparse
import re
import sys

import qemu_image

LINE = re.compile(r"frame_meter: (.*)")
WHAT = {
    "encrypt": "one AES-128 block (`Aes128::encrypt`, bytes in and out)",
    "tag_block": "CMAC of one block (`Cmac::tag_block`)",
    "seal": "`FrameSecurity::seal` of an AgentPose frame",
    "open": "`FrameSecurity::open` of that frame, authentic",
    "open_bad": "`FrameSecurity::open` of the frame with a wrong tag",
}
BOUNDED = ("seal", "open", "open_bad")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    qemu_image.add_arguments(ap, timeout_s=120)
    ap.add_argument("--max-frame-instructions", type=float, required=True)
    a = ap.parse_args()

    out = qemu_image.run(a, "frame_meter")
    if out is None:
        return 2

    head, pieces = None, []
    for m in LINE.finditer(out):
        f = dict(kv.split("=", 1) for kv in m.group(1).split())
        if "core_hz" in f:
            head = f
        elif "piece" in f:
            pieces.append(f)
    if head is None or sorted(f["piece"] for f in pieces) != sorted(WHAT):
        print("frame_meter: not every piece was measured", file=sys.stderr)
        return 2
    per_count = 1e9 / float(head["core_hz"])  # instructions per SysTick count
    empty = float(head["empty_counts_per_1000"]) / 1000.0  # the meter's own counts per reading

    failed, rows = [], []
    for f in pieces:
        n = int(f["n"])
        each = max(0.0, (int(f["counts"]) - n * empty) * per_count) / n
        rows.append((f["piece"], n, each))
        if f["piece"] in BOUNDED and each > a.max_frame_instructions:
            failed.append(f"{f['piece']}: {each:.0f} instructions (> {a.max_frame_instructions:.0f})")

    with open(a.report, "w") as r:
        r.write("# A keyed frame on the Cortex-M4F, piece by piece\n\n")
        r.write("`swarm_frame_meter.elf` under `qemu-system-arm -icount shift=0`. Instructions "
                f"from SysTick counts ({per_count:.0f} instructions a count, the meter's own "
                f"{empty * per_count:.0f} per reading subtracted), the mean of n repetitions.\n\n")
        r.write("| piece | what | n | instructions each |\n|---|---|---:|---:|\n")
        for piece, n, each in rows:
            r.write(f"| {piece} | {WHAT[piece]} | {n} | {each:.0f} |\n")
        r.write(f"\nBound: {a.max_frame_instructions:.0f} instructions for a seal or an open.\n")
        r.write("\n**" + ("FAILED: " + "; ".join(failed) if failed else "within the bounds")
                + "**\n")
    print(f"report: {a.report}")
    for f in failed:
        print(f"frame_meter: FAILED: {f}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

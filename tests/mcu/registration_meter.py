#!/usr/bin/python3
"""mcu.registration_work_meter: what a work unit of the Turn-Back registration costs on the
Cortex-M4F, per piece of work, under qemu-system-arm -icount shift=0 (one instruction per
virtual nanosecond; the image reads SysTick on the processor clock).

Runs swarm_registration_meter.elf, writes a Markdown report and fails when a stage costs more
instructions per work unit than the cost model allows (--max-instructions-per-unit), or when a
control step's share of the registration (run() with the firmware's registration_work_per_step)
takes more instructions than stated (--max-step-instructions). Exit 0 pass, 1 fail, 2 usage or
the image did not run."""
import argparse
import re
import sys

import qemu_image

LINE = re.compile(r"registration_meter: (.*)")


def fields(text):
    return {k: v for k, v in (kv.split("=", 1) for kv in text.split())}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    qemu_image.add_arguments(ap, timeout_s=300)
    ap.add_argument("--max-instructions-per-unit", type=float, required=True)
    ap.add_argument("--max-step-instructions", type=float, required=True)
    ap.add_argument("--max-agents", type=int, required=True, help="SWARM_MAX_AGENTS of the image")
    a = ap.parse_args()

    out = qemu_image.run(a, "registration_meter")
    if out is None:
        return 2

    head, stages, steps = None, [], []
    for m in LINE.finditer(out):
        f = fields(m.group(1))
        if "core_hz" in f:
            head = f
        elif "stage" in f:
            stages.append(f)
        elif "budget" in f:
            steps.append(f)
    if head is None or not stages or not steps:
        print("registration_meter: no measurements in the image's output", file=sys.stderr)
        return 2
    per_count = 1e9 / float(head["core_hz"])  # instructions per SysTick count
    empty = float(head["empty_counts_per_1000"]) / 1000.0  # the meter's own counts per reading

    expected = [k for k in (4, 15, 31, 63) if k <= a.max_agents]
    seen = sorted({int(s["k"]) for s in steps})
    failed = []
    if seen != expected:
        failed.append(f"sizes measured {seen}, expected {expected}")

    rows = []
    for s in stages:
        units = int(s["units"])
        instructions = max(0.0, (int(s["counts"]) - int(s["pieces"]) * empty) * per_count)
        ipu = instructions / units if units else 0.0
        rows.append((int(s["k"]), s["stage"], int(s["pieces"]), units, instructions, ipu))
        if ipu > a.max_instructions_per_unit:
            failed.append(f"k={s['k']} {s['stage']}: {ipu:.1f} instructions per unit "
                          f"(> {a.max_instructions_per_unit})")
    step_rows = []
    for s in steps:
        worst = int(s["max_step_counts"]) * per_count
        step_rows.append((int(s["k"]), int(s["steps"]), int(s["units"]), worst,
                          int(s["max_step_units"])))
        if worst > a.max_step_instructions:
            failed.append(f"k={s['k']}: a step's registration share took {worst:.0f} "
                          f"instructions (> {a.max_step_instructions:.0f})")

    with open(a.report, "w") as r:
        r.write("# Turn-Back registration on the Cortex-M4F, per work unit\n\n")
        r.write("`swarm_registration_meter.elf` under `qemu-system-arm -icount shift=0`: "
                "queue-to-V problems of k points, `turn_back_params()`. Instructions from "
                f"SysTick counts ({per_count:.0f} instructions a count, the meter's own "
                f"{empty * per_count:.0f} per reading subtracted).\n\n")
        r.write("| k | stage | pieces | units | instructions | per unit |\n")
        r.write("|---:|---|---:|---:|---:|---:|\n")
        for k, st, n, u, ins, ipu in rows:
            r.write(f"| {k} | {st} | {n} | {u} | {ins:.0f} | {ipu:.1f} |\n")
        r.write("\nIn control-step shares (`registration_work_per_step` = "
                f"{steps[0]['budget']} units):\n\n")
        r.write("| k | steps | units in all | worst step, instructions | its units |\n")
        r.write("|---:|---:|---:|---:|---:|\n")
        for k, n, u, w, wu in step_rows:
            r.write(f"| {k} | {n} | {u} | {w:.0f} | {wu} |\n")
        r.write(f"\nBounds: {a.max_instructions_per_unit} instructions per unit for every stage, "
                f"{a.max_step_instructions:.0f} instructions for a step's share.\n")
        r.write("\n**" + ("FAILED: " + "; ".join(failed) if failed else "within the bounds")
                + "**\n")
    print(f"report: {a.report}")
    for f in failed:
        print(f"registration_meter: FAILED: {f}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

"""Runs a bare-metal meter image under qemu-system-arm with -icount shift=0 (one instruction
per virtual nanosecond), the one way the mcu meters (frame_meter.py, registration_meter.py)
start QEMU: the common flags, the image's console text, and exit 2 when it did not run."""
import subprocess
import sys


def add_arguments(ap, timeout_s):
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--machine", default="mps2-an386")
    ap.add_argument("--elf", required=True)
    ap.add_argument("--report", required=True)
    ap.add_argument("--timeout", type=float, default=timeout_s)


def run(a, name):
    """The image's stdout and stderr (echoed), or None after saying why it did not run."""
    cmd = [a.qemu, "-M", a.machine, "-display", "none", "-monitor", "none", "-serial", "none",
           "-semihosting-config", "enable=on,target=native", "-icount", "shift=0",
           "-kernel", a.elf]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout)
    except (OSError, subprocess.TimeoutExpired) as e:
        print(f"{name}: QEMU did not run: {e}", file=sys.stderr)
        return None
    out = p.stdout + p.stderr
    print(out, end="")
    if p.returncode != 0:
        print(f"{name}: the image exited {p.returncode}", file=sys.stderr)
        return None
    return out

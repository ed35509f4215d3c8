#!/usr/bin/python3
"""Regenerates the replay's figures and numbers in the docs: docs/replay_frame.png (the README's
frame of the animation) and the sizes and times table of docs/REPLAY.md.

    tools/replay_docs.py [--sim build/default/sim_host/swarm_sim] [--work out/replay_docs]
                         [--no-big] [--no-write]

Flies the reference scenario (scenarios/paper.toml) and the same geometry at 64 agents for
400 s, then times, for each run, the page (written, and opened to ready in headless Chromium),
one seek-and-draw in the page, and the whole run as a video at 10x (MP4 1280x720 at 25 fps and
the GIF). The numbers replace the part of docs/REPLAY.md between its "replay-numbers" markers,
with the commit and the machine they were measured on. Wall-clock times depend on what else the
machine runs: the load average before each run is printed beside it.
"""

import argparse
import json
import os
import platform
import re
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools" / "replay"))
TOOL = [sys.executable, str(ROOT / "tools" / "swarm_replay.py")]
DOC = ROOT / "docs" / "REPLAY.md"
FRAME = ROOT / "docs" / "replay_frame.png"
BEGIN, END = "<!-- replay-numbers:begin -->", "<!-- replay-numbers:end -->"


def sh(cmd, **kw):
    """Runs cmd; returns its wall-clock seconds and the CPU seconds (user + system) of it and
    its children (Chromium and ffmpeg among them), which move much less with the load."""
    print("+ " + " ".join(str(c) for c in cmd), file=sys.stderr, flush=True)
    r0, t = resource.getrusage(resource.RUSAGE_CHILDREN), time.monotonic()
    subprocess.run(cmd, check=True, **kw)
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.monotonic() - t, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def load():
    return os.getloadavg()[0]


def mb(path):
    return Path(path).stat().st_size / 1e6


def page_in_browser(page):
    """Seconds from navigation to ready (median of 3), and ms per seek + draw (median of 3
    rounds of 100 seeks spread over the run) at 1280x720."""
    from browser import Browser
    ready, draw = [], []
    with Browser(width=1320, height=840) as b:
        for _ in range(3):
            b.driver.get("about:blank")   # a real load each time, not a change of fragment
            t = time.monotonic()
            b.open_page(page, "render=1280x720")
            ready.append(time.monotonic() - t)
            draw.append(b.js("""const T = window.replay.state().T, t0 = performance.now();
                for (let i = 0; i < 100; i++) window.replay.seek(Math.floor(i * (T - 1) / 99));
                return (performance.now() - t0) / 100;"""))
    return statistics.median(ready), statistics.median(draw)


def measure(name, key, run_dir, scenario, work):
    m = json.loads((run_dir / "metrics.json").read_text())
    row = {"name": name, "agents": m["agents"], "sim_s": m["simulated_s"],
           "ticks": m["ticks"], "trace_mb": mb(run_dir / "trace.csv"),
           "frames_mb": mb(run_dir / "frames.log"), "frames": m["bus"]["frames"]}
    page = work / f"{key}.html"
    row["load_page"] = load()
    row["page_s"], row["page_cpu"] = sh(TOOL + ["page", str(run_dir), "--scenario", str(scenario), "-o",
                               str(page), "-q"])
    row["page_mb"] = mb(page)
    row["ready_s"], row["draw_ms"] = page_in_browser(page)
    mp4, gif = work / f"{key}.mp4", work / f"{key}.gif"
    row["load_video"] = load()
    row["video_s"], row["video_cpu"] = sh(TOOL + ["video", str(run_dir), "--scenario", str(scenario), "--speed",
                                "10", "-o", str(mp4), "--gif", str(gif), "-q"])
    row["mp4_mb"], row["gif_mb"] = mb(mp4), mb(gif)
    p = subprocess.run(["ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries",
                        "stream=nb_frames,duration", "-of", "json", str(mp4)],
                       capture_output=True, text=True, check=True)
    s = json.loads(p.stdout)["streams"][0]
    row["video_frames"], row["video_len_s"] = int(s["nb_frames"]), float(s["duration"])
    return row


def commit():
    def git(*a):
        return subprocess.run(["git", "-C", str(ROOT), *a], capture_output=True,
                              text=True).stdout.strip()
    c = git("rev-parse", "--short", "HEAD") or "unknown"
    dirty = git("status", "--porcelain", "--", "tools/swarm_replay.py", "tools/replay")
    return c + (" + uncommitted changes to the replay tool" if dirty else "")


def cpu():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def table(rows):
    L = ["| run | agents, simulated | trace.csv / frames.log | page: size, written in (CPU), "
         "ready in Chromium | one seek + draw | video at 10x: MP4, GIF | video written in (CPU; "
         "frames) |",
         "|---|---|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['name']} | {r['agents']}, {r['sim_s']:.0f} s ({r['ticks']} ticks) | "
                 f"{r['trace_mb']:.1f} MB / {r['frames_mb']:.1f} MB ({r['frames']} frames) | "
                 f"**{r['page_mb']:.2f} MB**, {r['page_s']:.1f} s ({r['page_cpu']:.1f} s), "
                 f"{r['ready_s']:.1f} s | "
                 f"{r['draw_ms']:.1f} ms | {r['mp4_mb']:.2f} MB, {r['gif_mb']:.2f} MB | "
                 f"**{r['video_s']:.0f} s** ({r['video_cpu']:.0f} s; {r['video_frames']} "
                 f"frames, {r['video_len_s']:.0f} s of video) |")
    loads = ", ".join(f"{r['name']}: {r['load_page']:.1f} before the page, "
                      f"{r['load_video']:.1f} before the video" for r in rows)
    return L, loads


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sim", default=str(ROOT / "build/default/sim_host/swarm_sim"))
    ap.add_argument("--work", default=str(ROOT / "out/replay_docs"))
    ap.add_argument("--no-big", action="store_true", help="only the reference run")
    ap.add_argument("--no-write", action="store_true", help="print, do not change docs/")
    a = ap.parse_args()
    work = Path(a.work)
    work.mkdir(parents=True, exist_ok=True)
    paper = ROOT / "scenarios" / "paper.toml"
    runs = [("reference (paper.toml)", "paper", paper)]
    if not a.no_big:
        text = paper.read_text()
        big, n1 = re.subn(r"(?m)^agents = \d+", "agents = 64", text)
        big, n2 = re.subn(r"(?m)^duration_s = [0-9.]+", "duration_s = 400.0", big)
        big, n3 = re.subn(r'(?m)^name = "paper"', 'name = "paper_64"', big)
        if (n1, n2, n3) != (1, 1, 1):
            raise SystemExit("scenarios/paper.toml no longer has one 'agents =', "
                             "'duration_s =' and 'name = \"paper\"' line")
        (work / "paper_64.toml").write_text(big)
        runs.append(("64 agents, 400 s (paper.toml grown)", "paper_64", work / "paper_64.toml"))
    rows = []
    for name, key, scenario in runs:
        out = work / key
        sh([a.sim, "--scenario", str(scenario), "--out", str(out), "--quiet"])
        rows.append(measure(name, key, out, scenario, work))

    # The README's frame: the reference run as it leaves the gap (all three link styles).
    m = json.loads((work / "paper" / "metrics.json").read_text())["mission"]
    t_mid = round(m["gap_exit_t_s"] - 1.0, 1)   # the queue's tail in the gap, the head turning back
    target = FRAME if not a.no_write else work / "replay_frame.png"
    sh(TOOL + ["frame", str(work / "paper"), "--scenario", str(paper), "--at", str(t_mid),
               "--size", "1280x720", "-o", str(target), "-q"])

    L, loads = table(rows)
    text = "\n".join([
        BEGIN,
        f"Measured by `tools/replay_docs.py` at commit {commit()}, on {os.cpu_count()} cores "
        f"({cpu()}), Chromium and ffmpeg from Debian; load average (1 min) {loads}. Times are "
        "wall-clock seconds on a shared machine: they move with its load; the CPU seconds "
        "(user + system, the tool and its children) much less.",
        "",
        *L,
        "",
        f"`docs/replay_frame.png`: the reference run at t = {t_mid:g} s, 1 s before the queue "
        f"leaves the gap (`swarm_replay.py frame RUN --at {t_mid:g}`).",
        END])
    print(text)
    if a.no_write:
        return 0
    doc = DOC.read_text()
    if BEGIN not in doc or END not in doc:
        raise SystemExit(f"{DOC} lacks the {BEGIN} / {END} markers")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    DOC.write_text(head + text + tail)
    print(f"replay_docs: wrote {DOC} and {target}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

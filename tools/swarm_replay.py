#!/usr/bin/python3
"""swarm_replay: see a swarm_sim run move. A self-contained replay page, a video, a still frame.

    swarm_replay.py page  RUN_DIR [-o RUN_DIR/replay.html]
    swarm_replay.py video RUN_DIR [-o RUN_DIR/replay.mp4] [--gif RUN_DIR/replay.gif | --no-gif]
                          [--speed 10] [--fps 25] [--from T0] [--to T1] [--size 1280x720]
    swarm_replay.py frame RUN_DIR (--at T | --tick N) -o FRAME.png [--size 1280x720]
    common: [--scenario FILE.toml] [--events FILE.json]... [--dbc swarm.dbc] [--title TEXT]
            [--view follow|fit] [--no-labels] [--no-trails] [--no-frames] [--quiet]

RUN_DIR is a swarm_sim --out directory: trace.csv (required), metrics.json, frames.log. The page
is one HTML file that opens from the file system with no server and no network; the video and
the frame are that same page drawn by headless Chromium, encoded by ffmpeg (MP4, H.264) and
turned into an animated GIF. docs/REPLAY.md describes the drawing, the page and the events.

Exit status: 0 written; 2 usage error or missing/unusable input; 3 Chromium, chromedriver or
ffmpeg missing or failed, or an output that cannot be written; 1 unexpected error; 130
interrupted. Run it with Debian's /usr/bin/python3 (numpy, canmatrix, selenium).
"""

import argparse
import base64
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "replay"))

PROG = "swarm_replay"
DEFAULT_DBC = HERE.parent / "can_protocol" / "swarm.dbc"
FFMPEG = os.environ.get("SWARM_FFMPEG", "ffmpeg")
BATCH = 12  # frames per round trip to the browser, encoded in parallel there

run_data = None   # tools/replay/run_data.py, imported in main() so that --help needs no numpy


class ToolError(Exception):
    """An external program missing or failed, or an output that cannot be written: exit 3."""


def log(args, text):
    if not args.quiet:
        print(f"{PROG}: {text}", file=sys.stderr, flush=True)


def size_arg(text):
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not WIDTHxHEIGHT") from None
    if not (160 <= w <= 3840 and 120 <= h <= 2160) or w % 2 or h % 2:
        raise argparse.ArgumentTypeError("size must be even, 160x120 to 3840x2160")
    return w, h


def positive(text):
    v = float(text)
    if not v > 0:
        raise argparse.ArgumentTypeError("must be > 0")
    return v


def parse_args(argv):
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("run", metavar="RUN_DIR", help="swarm_sim output directory")
    common.add_argument("--scenario", metavar="FILE.toml",
                        help="scenario for obstacles and route (default: the file named in "
                             "metrics.json, if it exists)")
    common.add_argument("--events", metavar="FILE.json", action="append", default=[],
                        help="more events to mark (docs/REPLAY.md); RUN_DIR/events.json and "
                             "metrics.json \"events\" are read anyway")
    common.add_argument("--dbc", default=str(DEFAULT_DBC), metavar="FILE.dbc",
                        help="message table for decoding frames (default: %(default)s)")
    common.add_argument("--title", help="caption title (default: scenario, algorithm, agents)")
    common.add_argument("--view", choices=("follow", "fit"), default="follow",
                        help="follow the swarm (default) or show the whole run")
    common.add_argument("--no-labels", action="store_true", help="do not draw agent IDs")
    common.add_argument("--no-trails", action="store_true", help="do not draw trails")
    common.add_argument("--no-frames", action="store_true",
                        help="leave frames.log out (no phase, gap or last frames)")
    common.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")

    ap = argparse.ArgumentParser(
        prog="swarm_replay.py",
        description="A replay page, a video (MP4 + GIF) or one frame of a swarm_sim run.",
        epilog="Exit status: 0 written, 2 usage or input error, 3 Chromium/ffmpeg/output error, "
               "1 unexpected error. See docs/REPLAY.md.")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="{page,video,frame}")
    p = sub.add_parser("page", parents=[common], help="one self-contained HTML file")
    p.add_argument("-o", "--out", metavar="FILE.html", help="default: RUN_DIR/replay.html")

    v = sub.add_parser("video", parents=[common], help="MP4 (and an animated GIF)")
    v.add_argument("-o", "--out", metavar="FILE.mp4", help="default: RUN_DIR/replay.mp4")
    g = v.add_mutually_exclusive_group()
    g.add_argument("--gif", metavar="FILE.gif", help="default: the MP4's name with .gif")
    g.add_argument("--no-gif", action="store_true", help="MP4 only")
    v.add_argument("--speed", type=positive, default=10.0,
                   help="simulated seconds per video second (default 10)")
    v.add_argument("--fps", type=int, default=25, help="MP4 frame rate (default 25)")
    v.add_argument("--from", dest="t0", type=float, metavar="T0",
                   help="start, simulated seconds (default: the trace's first tick)")
    v.add_argument("--to", dest="t1", type=float, metavar="T1",
                   help="end, simulated seconds (default: the trace's last tick)")
    v.add_argument("--size", type=size_arg, default=(1280, 720), metavar="WxH",
                   help="MP4 frame size (default 1280x720)")
    v.add_argument("--gif-fps", type=int, default=10, help="GIF frame rate (default 10)")
    v.add_argument("--gif-width", type=int, default=640, help="GIF width (default 640)")
    v.add_argument("--crf", type=int, default=23, help="H.264 quality, lower is better (23)")

    f = sub.add_parser("frame", parents=[common], help="one PNG")
    w = f.add_mutually_exclusive_group(required=True)
    w.add_argument("--at", type=float, metavar="T", help="simulated time, seconds")
    w.add_argument("--tick", type=int, metavar="N", help="tick number")
    f.add_argument("-o", "--out", required=True, metavar="FILE.png")
    f.add_argument("--size", type=size_arg, default=(1280, 720), metavar="WxH")

    a = ap.parse_args(argv)
    if a.cmd == "video":
        if not 1 <= a.fps <= 120:
            ap.error("--fps must be 1..120")
        if not 1 <= a.gif_fps <= 50:
            ap.error("--gif-fps must be 1..50")
        if not 64 <= a.gif_width <= 3840:
            ap.error("--gif-width must be 64..3840")
        if not 0 <= a.crf <= 51:
            ap.error("--crf must be 0..51")
        if a.t0 is not None and a.t1 is not None and a.t1 <= a.t0:
            ap.error("--to must be after --from")
    return a


def title_of(run, args):
    if args.title:
        return args.title
    m = run.metrics
    parts = [str(m.get("scenario") or run.dir.name)]
    if m.get("algorithm"):
        parts.append({"dfrpsr": "DFRPSR", "sense_avoid": "sense & avoid"}.get(
            m["algorithm"], str(m["algorithm"])))
    parts.append(f"{len(run.agents)} agents")
    return " · ".join(parts)


def write_atomic(path, data):
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise ToolError(f"cannot write {path}: {e.strerror}") from e


def build_page(args):
    t = time.monotonic()
    run = run_data.load_run(args.run, scenario=args.scenario, events=args.events,
                            dbc=args.dbc, frames=not args.no_frames)
    header = run_data.pack(run, title_of(run, args))
    html = run_data.page_html(header, HERE / "replay")
    log(args, f"{len(run.agents)} agents, {len(run.ticks)} ticks, "
              f"{header['frames']} frames packed in {time.monotonic() - t:.1f} s "
              f"({header['raw_bytes'] / 1e6:.1f} MB of columns -> {len(html) / 1e6:.2f} MB page)")
    for n in run.notes:
        log(args, f"note: {n}")
    return run, html.encode("utf-8")


def fragment(args, size=None, speed=None):
    parts = [f"view={args.view}"]
    if size:
        parts.append(f"render={size[0]}x{size[1]}")
    if speed:
        parts.append(f"speed={speed:g}")
    if args.no_labels:
        parts.append("labels=0")
    if args.no_trails:
        parts.append("trails=0")
    return "&".join(parts)


def cmd_page(args):
    _, html = build_page(args)
    out = Path(args.out) if args.out else Path(args.run) / "replay.html"
    write_atomic(out, html)
    print(f"{PROG}: wrote {out} ({len(html) / 1e6:.2f} MB)")
    return 0


def frame_plan(run, t0, t1, speed, fps):
    """Tick indices of the video's frames: frame i shows the last tick at or before
    t0 + i * speed / fps."""
    import numpy as np
    t = run.t
    t0 = t[0] if t0 is None else max(t0, t[0])
    t1 = t[-1] if t1 is None else min(t1, t[-1])
    if t1 < t0:
        raise run_data.InputError(f"the range {t0:g}..{t1:g} s has no tick (the trace spans "
                        f"{t[0]:g}..{t[-1]:g} s)")
    n = max(1, int(round((t1 - t0) * fps / speed)))
    times = t0 + np.arange(n) * speed / fps
    return [int(max(0, np.searchsorted(t, x + 1e-9, side="right") - 1)) for x in times], t0, t1


def render_pngs(args, html, size, speed, indices, sink):
    """Draws the page headless at the given tick indices and passes each PNG to sink."""
    from browser import Browser, BrowserError
    with tempfile.TemporaryDirectory(prefix="swarm_replay_") as tmp:
        page = Path(tmp) / "replay.html"
        page.write_bytes(html)
        try:
            with Browser(width=size[0] + 40, height=size[1] + 120) as b:
                b.open_page(page, fragment(args, size, speed))
                done, last_tenth, t = 0, -1, time.monotonic()
                for i in range(0, len(indices), BATCH):
                    urls = b.js("return window.replay.renderFrames(arguments[0], 'image/png')",
                                indices[i:i + BATCH])
                    for u in urls:
                        sink(base64.b64decode(u.split(",", 1)[1]))
                    done += len(urls)
                    tenth = done * 10 // len(indices)
                    if tenth != last_tenth and len(indices) > 1:
                        last_tenth = tenth
                        log(args, f"rendered {done}/{len(indices)} frames "
                                  f"({time.monotonic() - t:.1f} s)")
        except BrowserError as e:
            raise ToolError(str(e)) from e


def run_ffmpeg(cmd):
    try:
        return subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
    except FileNotFoundError as e:
        raise ToolError(f"{cmd[0]} not found (Debian package ffmpeg; bash tools/setup.sh)") from e


def cmd_video(args):
    t_start = time.monotonic()
    run, html = build_page(args)
    out = Path(args.out) if args.out else Path(args.run) / "replay.mp4"
    gif = None if args.no_gif else (Path(args.gif) if args.gif else out.with_suffix(".gif"))
    indices, t0, t1 = frame_plan(run, args.t0, args.t1, args.speed, args.fps)
    log(args, f"{len(indices)} frames at {args.fps} fps ({len(indices) / args.fps:.2f} s of "
              f"video) for {t0:.2f}..{t1:.2f} s at {args.speed:g}x")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ToolError(f"cannot create {out.parent}: {e.strerror}") from e
    tmp_mp4 = out.with_name(f".{out.name}.tmp-{os.getpid()}")
    enc = run_ffmpeg([FFMPEG, "-hide_banner", "-loglevel", "error", "-y", "-f", "image2pipe",
                      "-framerate", str(args.fps), "-c:v", "png", "-i", "-",
                      "-c:v", "libx264", "-preset", "medium", "-crf", str(args.crf),
                      "-pix_fmt", "yuv420p", "-movflags", "+faststart", "-f", "mp4",
                      str(tmp_mp4)])
    t_render = time.monotonic()
    try:
        def sink(png):
            try:
                enc.stdin.write(png)
            except BrokenPipeError:
                raise ToolError("ffmpeg stopped reading: " +
                                enc.stderr.read().decode(errors="replace").strip()) from None
        render_pngs(args, html, args.size, args.speed, indices, sink)
        enc.stdin.close()
        err = enc.stderr.read().decode(errors="replace").strip()
        if enc.wait() != 0:
            raise ToolError(f"ffmpeg failed: {err}")
        render_s = time.monotonic() - t_render
        os.replace(tmp_mp4, out)
    finally:
        if enc.poll() is None:
            enc.kill()
            enc.wait()
        tmp_mp4.unlink(missing_ok=True)
    print(f"{PROG}: wrote {out} ({out.stat().st_size / 1e6:.2f} MB, {len(indices)} frames, "
          f"{len(indices) / args.fps:.2f} s; rendered and encoded in {render_s:.1f} s)")
    if gif is not None:
        t_gif = time.monotonic()
        tmp_gif = gif.with_name(f".{gif.name}.tmp-{os.getpid()}")
        graph = (f"fps={args.gif_fps},scale={args.gif_width}:-2:flags=lanczos,split[a][b];"
                 "[a]palettegen=max_colors=64[p];[b][p]paletteuse=dither=none:diff_mode=rectangle")
        try:
            r = subprocess.run([FFMPEG, "-hide_banner", "-loglevel", "error", "-y", "-i", str(out),
                                "-vf", graph, "-loop", "0", "-f", "gif", str(tmp_gif)],
                               stdin=subprocess.DEVNULL, capture_output=True)
        except FileNotFoundError as e:
            raise ToolError(f"{FFMPEG} not found") from e
        if r.returncode != 0:
            tmp_gif.unlink(missing_ok=True)
            raise ToolError(f"ffmpeg (GIF) failed: {r.stderr.decode(errors='replace').strip()}")
        os.replace(tmp_gif, gif)
        print(f"{PROG}: wrote {gif} ({gif.stat().st_size / 1e6:.2f} MB, {args.gif_fps} fps, "
              f"{args.gif_width} px wide; {time.monotonic() - t_gif:.1f} s)")
    log(args, f"done in {time.monotonic() - t_start:.1f} s")
    return 0


def cmd_frame(args):
    import numpy as np
    run, html = build_page(args)
    if args.tick is not None:
        k = int(np.searchsorted(run.ticks, args.tick))
        if k >= len(run.ticks) or run.ticks[k] != args.tick:
            raise run_data.InputError(f"tick {args.tick} is not in the trace "
                                      f"({run.ticks[0]}..{run.ticks[-1]})")
    else:
        k = int(max(0, np.searchsorted(run.t, args.at + 1e-9, side="right") - 1))
    pngs = []
    render_pngs(args, html, args.size, None, [k], pngs.append)
    write_atomic(args.out, pngs[0])
    print(f"{PROG}: wrote {args.out} (tick {run.ticks[k]}, t = {run.t[k]:.2f} s)")
    return 0


def main(argv=None):
    args = parse_args(argv)
    global run_data
    try:
        import run_data as module
        run_data = module
    except ImportError as e:
        print(f"{PROG}: error: {e}; run with Debian's /usr/bin/python3 (python3-numpy, "
              "python3-canmatrix, python3-selenium)", file=sys.stderr)
        return 1
    try:
        return {"page": cmd_page, "video": cmd_video, "frame": cmd_frame}[args.cmd](args)
    except run_data.InputError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except ToolError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 3


if __name__ == "__main__":
    from scenario_view import run_main
    run_main(main, PROG)

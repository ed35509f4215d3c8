#!/usr/bin/python3
"""tools/swarm_replay.py used as a person would: the page in headless Chromium, the video
through ffprobe.

    replay_test.py --tool tools/swarm_replay.py --run RUN_DIR --scenario scenarios/paper.toml
                   --decoder swarm_decode --dbc can_protocol/swarm.dbc --work DIR

RUN_DIR is the reference run (swarm_sim on scenarios/paper.toml). The test builds the page,
opens it from the file system, types the tick of the middle of the gap passage into the tick
field and checks what the page drew against the run's own files, read here independently:
- every agent's disc is where trace.csv puts it at that tick (the drawing's record and the
  canvas pixel under the trace position, which must be the disc's colour);
- the links are trace.csv's "leader" column, solid for the V leader (the holder of the slot
  ahead in the V), dashed for a temporary leader; at least one is dashed (the queue);
- the gap is the leader's last GapReport as swarm_decode decodes it; the caption has the
  tick, the time and the phase of the leader's last ReshapeCommand;
- a click on an agent shows its mode, followed agent, slot error and last frames, which must
  be frames.log's last lines from that sender (signals as swarm_decode decodes them);
- play, pause, speed, the keyboard, the slider and the event list move the replay;
- an events.json beside the run is shown; a broken one is refused with exit status 2.
Then the same checks run on deliberately broken copies of the page (positions one tick late,
the y axis flipped, every link solid), each of which must fail them. The video of a 4 s
window is checked with ffprobe (frame count, duration, size) and its middle frame against the
page's still frame of the same tick. A screenshot of the page in the gap is kept in DIR.
"""

import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)
    return cond


def run(cmd, timeout=600):
    t = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    print(f"     ({' '.join(str(c) for c in cmd[:4])} ... exit {r.returncode}, "
          f"{time.monotonic() - t:.1f} s)", flush=True)
    return r


# ------------------------------------------------------------------------------------------
# The run's files, read here without the tool's code


def read_trace(path):
    rows = {}
    times = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            k = int(r["tick"])
            rows.setdefault(k, {})[int(r["agent"])] = r
            times[k] = float(r["t_s"])
    return rows, times


def read_frames(path):
    """[(t_us, sender, candump "(ts) ID#DATA" without the interface, line number)]"""
    out = []
    with open(path) as f:
        for n, line in enumerate(f, start=1):
            ts, _iface, frame = line.split()
            ident = frame.split("#")[0]
            sec, usec = ts[1:-1].split(".")
            out.append((int(sec) * 1_000_000 + int(usec), int(ident, 16) & 0x7F,
                        f"{ts} {frame}", n))
    return out


def decoded(decoder, log):
    r = subprocess.run([decoder, "--json", log], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise SystemExit(f"swarm_decode failed: {r.stderr}")
    return {j["line"]: j for j in map(json.loads, r.stdout.splitlines())}


def mode_names(dbc):
    import contextlib
    import io
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        import canmatrix.formats
        db = canmatrix.formats.loadp_flat(dbc)
    for fr in db.frames:
        if fr.name == "AgentMotion":
            for s in fr.signals:
                if s.name == "Mode":
                    return {int(k): v for k, v in s.values.items()}
    raise SystemExit("the DBC has no AgentMotion.Mode values")


def v_leader_slot(slot):
    if slot <= 1:
        return 0
    return 1 if slot <= 3 else slot - 2


def expected_links(at):
    holder = {int(r["slot"]): a for a, r in at.items() if int(r["slot"]) > 0}
    out = set()
    for a, r in at.items():
        b = int(r["leader"])
        if b == 0 or b not in at:
            continue
        if holder.get(v_leader_slot(int(r["slot"]))) == b:
            style = "v"
        elif int(at[b]["role"]) == 1:      # the swarm leader: Turn-Back to its new slot
            style = "turnback"
        else:
            style = "temporary"
        out.add((a, b, style))
    return out


# ------------------------------------------------------------------------------------------
# Checks of one page state; they return what is wrong, so that broken pages can be shown to
# fail them.


def hex_rgb(c):
    return tuple(int(c[i:i + 2], 16) for i in (1, 3, 5))


def check_drawing(b, at, modes, links_expected):
    bad = []
    st = b.js("return window.replay.state()")
    d = st["drawn"]
    v = d["view"]
    s, ox, oy = v["s"], v["ox"], v["oy"]
    tol = 0.002 * s + 1e-6          # 2 mm: the page stores positions to the millimetre
    drawn = {a["id"]: a for a in d["agents"]}
    if set(drawn) != set(at):
        bad.append(f"agents drawn {sorted(drawn)} != agents in trace.csv {sorted(at)}")
    probes = []
    for a, r in sorted(at.items()):
        px, py = ox + float(r["x_m"]) * s, oy - float(r["y_m"]) * s
        g = drawn.get(a)
        if g is None:
            continue
        if abs(g["px"] - px) > tol or abs(g["py"] - py) > tol:
            bad.append(f"UAV {a} drawn at ({g['px']:.3f}, {g['py']:.3f}) px, trace.csv puts it "
                       f"at ({px:.3f}, {py:.3f}) px")
        if not (0 <= px < v["width"] and 0 <= py < v["height"]):
            bad.append(f"UAV {a} is outside the canvas ({px:.0f}, {py:.0f})")
        if g["mode"] != modes.get(int(r["mode"])):
            bad.append(f"UAV {a} drawn in mode {g['mode']}, trace.csv says "
                       f"{modes.get(int(r['mode']))}")
        probes.append((a, int(px), int(py), g["fill"]))
    # The canvas itself: the pixel at each trace position has the colour of a disc.
    pix = b.js("""const c = document.getElementById('view').getContext('2d');
                  return arguments[0].map(([x, y]) =>
                    Array.from(c.getImageData(x, y, 1, 1).data));""",
               [[x, y] for _, x, y, _ in probes])
    for (a, x, y, fill), p in zip(probes, pix):
        if tuple(p[:3]) != hex_rgb(fill):
            bad.append(f"canvas pixel at UAV {a}'s trace position ({x}, {y}) is rgb{tuple(p[:3])}, "
                       f"not its disc's colour {fill}")
    got = {(l["from"], l["to"], l["style"]) for l in d["links"]}
    if got != links_expected:
        bad.append(f"links drawn {sorted(got)} != trace.csv's {sorted(links_expected)}")
    for l in d["links"]:
        dashed = len(l["dash"]) > 0
        if dashed != (l["style"] != "v"):
            bad.append(f"link {l['from']}->{l['to']} ({l['style']}) stroked with dash {l['dash']}")
    return bad, st


def expected_gap_and_phase(dec, frames, cutoff_us):
    gap = phase = None
    for t, sender, _, line in frames:
        if t >= cutoff_us:
            break
        j = dec[line]
        if j.get("message") == "GapReport":
            gap = (t, j["signals"])
        elif j.get("message") == "ReshapeCommand":
            phase = (t, j["signals"])
    return gap, phase


def last_frame_of(frames, sender, cutoff_us):
    best = None
    for f in frames:
        if f[0] >= cutoff_us:
            break
        if f[1] == sender:
            best = f
    return best


# ------------------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tool", required=True)
    ap.add_argument("--run", required=True)
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--decoder", required=True)
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    sys.path.insert(0, str(Path(a.tool).resolve().parent / "replay"))
    from browser import Browser
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.actions.action_builder import ActionBuilder
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import Select

    work = Path(a.work)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    tool = [sys.executable, a.tool]
    run_dir = Path(a.run)
    metrics = json.loads((run_dir / "metrics.json").read_text())
    step_us = int(metrics["step_ms"]) * 1000
    rows, times = read_trace(run_dir / "trace.csv")
    frames = read_frames(run_dir / "frames.log")
    dec = decoded(a.decoder, str(run_dir / "frames.log"))
    modes = mode_names(a.dbc)
    ticks = sorted(rows)

    # --- the command line ---
    r = run(tool + ["--help"])
    check(r.returncode == 0 and "page" in r.stdout and "video" in r.stdout, "--help")
    r = run(tool + ["page", str(work / "no_such_run")])
    check(r.returncode == 2 and "does not exist" in r.stderr, f"missing run directory: exit 2 "
          f"({r.returncode}: {r.stderr.strip()})")
    empty = work / "empty_run"
    empty.mkdir()
    r = run(tool + ["page", str(empty)])
    check(r.returncode == 2 and "trace.csv is missing" in r.stderr,
          f"run without trace.csv: exit 2 ({r.stderr.strip()})")
    r = run(tool + ["video", str(run_dir), "--size", "100x7"])
    check(r.returncode == 2, f"bad --size: exit 2 ({r.returncode})")

    # --- the page ---
    page = work / "replay.html"
    r = run(tool + ["page", str(run_dir), "--scenario", a.scenario, "-o", str(page), "-q"])
    if not check(r.returncode == 0 and page.is_file(), f"page written ({r.stderr.strip()})"):
        return 1
    html = page.read_text()
    size = page.stat().st_size
    print(f"     page: {size / 1e6:.2f} MB for {len(rows[ticks[0]])} agents, {len(ticks)} ticks, "
          f"{len(frames)} frames")
    check("http://" not in html and "https://" not in html and "//cdn" not in html,
          "the page names no network address")
    check(size < 1_000_000, f"the reference run's page is compact ({size} bytes < 1 MB)")

    entry = metrics["mission"]["gap_entry_t_s"]
    exit_ = metrics["mission"]["gap_exit_t_s"]
    t_mid = (entry + exit_) / 2
    tick = max(k for k in ticks if times[k] <= t_mid)
    at = rows[tick]
    links_expected = expected_links(at)
    print(f"     in the gap: {entry:.2f}..{exit_:.2f} s; seeking tick {tick} "
          f"(t = {times[tick]:.2f} s); links {sorted(links_expected)}")
    check(any(s == "temporary" for _, _, s in links_expected),
          "trace.csv has a temporary leader at that tick (the swarm is in the queue)")

    shot = work / "replay_in_gap.png"
    with Browser(width=1500, height=950) as b:
        t = time.monotonic()
        b.open_page(page)
        print(f"     page ready in {time.monotonic() - t:.1f} s")
        check(b.js("return performance.getEntriesByType('resource').length") == 0,
              "the page loads no resource (no network, no other file)")
        check(b.driver.current_url.startswith("file://"), "opened from the file system")
        drv = b.driver

        # seek as a person would: type the tick into the tick field
        field = drv.find_element(By.ID, "tick")
        field.clear()
        field.send_keys(str(tick), Keys.ENTER)
        st = b.js("return window.replay.state()")
        check(st["tick"] == tick and abs(st["t_s"] - times[tick]) < 1e-6,
              f"typing tick {tick} shows tick {st['tick']} (t = {st['t_s']:.2f} s)")
        bad, st = check_drawing(b, at, modes, links_expected)
        for x in bad:
            print("     " + x)
        check(not bad, f"agents and links drawn as trace.csv says at tick {tick} "
                       f"({len(at)} agents, {len(links_expected)} links)")

        # Turn-Back: a follower flying to its new slot relative to the leader (dotted); typed
        # as a time this time
        tb = next((k for k in ticks if exit_ <= times[k] and
                   any(s == "turnback" for _, _, s in expected_links(rows[k]))), None)
        if check(tb is not None, "trace.csv has a Turn-Back link after the gap"):
            field = drv.find_element(By.ID, "time")
            field.clear()
            field.send_keys(f"{times[tb]:.2f}", Keys.ENTER)
            bad, st2 = check_drawing(b, rows[tb], modes, expected_links(rows[tb]))
            for x in bad:
                print("     " + x)
            check(st2["tick"] == tb and not bad,
                  f"typing t = {times[tb]:.2f} s: tick {st2['tick']} drawn as trace.csv says "
                  f"(links {sorted(expected_links(rows[tb]))})")
            field = drv.find_element(By.ID, "tick")
            field.clear()
            field.send_keys(str(tick), Keys.ENTER)

        cutoff_us = int(round(times[tick] * 1e6)) + step_us
        check(abs(st["frame_cutoff_s"] * 1e6 - cutoff_us) < 1,
              "frames shown are those sent up to the end of the tick")
        gap, phase = expected_gap_and_phase(dec, frames, cutoff_us)
        g = st["drawn"]["gap"]
        if check(gap is not None and g is not None and cutoff_us - gap[0] <= 500_000,
                 "the leader's gap is drawn (a GapReport of the last 0.5 s)"):
            sig = gap[1]
            check(abs(g["cx"] - sig["CentreX"]["value"]) < 1e-6 and
                  abs(g["cy"] - sig["CentreY"]["value"]) < 1e-6 and
                  abs(g["w"] - sig["Width"]["value"]) < 1e-6,
                  f"gap = swarm_decode's last GapReport (centre {sig['CentreX']['value']}, "
                  f"{sig['CentreY']['value']}, width {sig['Width']['value']} m)")
            s = st["drawn"]["view"]["s"]
            seg = math.hypot(g["px2"] - g["px1"], g["py2"] - g["py1"])
            check(abs(seg - sig["Width"]["value"] * s) < 0.01,
                  "the gap's segment is its width long")
        cap = st["drawn"]["caption"][1]
        want_phase = phase[1]["Phase"]["label"] if phase and cutoff_us - phase[0] <= 500_000 \
            else "formation"
        check(f"tick {tick}" in cap and f"t = {times[tick]:.2f} s" in cap and
              f"phase {want_phase}" in cap, f"caption '{cap}' has tick, time, phase {want_phase}")

        # click the last agent of the queue: its details and last frames
        rect = b.js("const r = document.getElementById('view').getBoundingClientRect();"
                    "return [r.left, r.top, r.width / document.getElementById('view').width];")
        temp = sorted(x for x in links_expected if x[2] == "temporary")
        who = temp[-1][0]
        ag = {x["id"]: x for x in st["drawn"]["agents"]}[who]
        ab = ActionBuilder(drv)
        ab.pointer_action.move_to_location(int(rect[0] + ag["px"] * rect[2]),
                                           int(rect[1] + ag["py"] * rect[2]))
        ab.pointer_action.click()
        ab.perform()
        check(b.js("return window.replay.state().selected") == who, f"a click selects UAV {who}")
        tip = drv.find_element(By.ID, "tip")
        check(tip.is_displayed() and f"UAV {who}" in tip.text, f"hovering shows UAV {who}'s tip")
        r5 = at[who]
        cells = {c.get_attribute("data-field"): c.text
                 for c in drv.find_elements(By.CSS_SELECTOR, "#agent-table td[data-field]")}
        check(cells.get("mode") == modes[int(r5["mode"])], f"details: mode {cells.get('mode')}")
        check(cells.get("follows", "").startswith(f"UAV {r5['leader']} (temporary leader"),
              f"details: follows '{cells.get('follows')}'")
        check(cells.get("slot") == r5["slot"], f"details: slot {cells.get('slot')}")
        err = float(cells.get("slot error", "nan m").split()[0])
        check(abs(err - float(r5["slot_error_m"])) <= 0.0051,
              f"details: slot error {err} m (trace.csv {r5['slot_error_m']})")
        shown = drv.find_element(By.ID, "agent-frames").text.splitlines()
        last = last_frame_of(frames, who, cutoff_us)
        check(bool(shown) and last is not None and shown[0].strip() ==
              f"{last[2].split()[0]} {last[2].split()[1]}",
              f"details: last frame '{shown[0] if shown else None}' is frames.log line {last[3]}")
        if last is not None and len(shown) > 1:
            j = dec[last[3]]
            words = dict(w.split("=", 1) for w in shown[1].split() if "=" in w)
            ok = shown[1].split()[0] == j["message"]
            for name, sv in j["signals"].items():
                if name == "Crc":
                    continue
                want = sv.get("label", sv["value"])
                have = words.get(name)
                if have is None:
                    ok = False
                elif isinstance(want, str):
                    ok &= have == want
                else:
                    ok &= abs(float(have) - want) < 1e-6
            check(ok, f"details: its signals decode as swarm_decode says ({shown[1].strip()})")
        drv.save_screenshot(str(shot))
        check(shot.is_file() and shot.stat().st_size > 20_000, f"screenshot kept: {shot}")

        # hover another agent: the tip follows
        other = next(x for x in st["drawn"]["agents"] if x["id"] != who)
        ab = ActionBuilder(drv)
        ab.pointer_action.move_to_location(int(rect[0] + other["px"] * rect[2]),
                                           int(rect[1] + other["py"] * rect[2]))
        ab.perform()
        check(f"UAV {other['id']}" in drv.find_element(By.ID, "tip").text,
              f"hovering UAV {other['id']} shows its tip")

        # play at 2x, pause; keyboard; slider
        Select(drv.find_element(By.ID, "speed")).select_by_value("2")
        check(b.js("return window.replay.state().speed") == 2, "speed 2x selected")
        play = drv.find_element(By.ID, "play")
        k0 = b.js("return window.replay.state().index")
        t0 = time.monotonic()       # the page plays within [before the first click,
        play.click()                #                        after the second]
        time.sleep(1.0)
        play.click()
        wall = time.monotonic() - t0
        st = b.js("return window.replay.state()")
        moved = st["index"] - k0
        per_s = 1e6 / step_us
        check(not st["playing"] and 0 < moved <= 2 * wall * per_s + 5,
              f"play 2x for {wall:.2f} s, pause: {moved} ticks on (at most "
              f"{2 * wall * per_s:.0f})")
        k1 = st["index"]
        ActionChains(drv).send_keys(Keys.ARROW_RIGHT).perform()
        check(b.js("return window.replay.state().index") == k1 + 1, "right arrow: one tick on")
        slider = drv.find_element(By.ID, "scrub")
        slider.send_keys(Keys.END)
        check(b.js("return window.replay.state().index") == len(ticks) - 1, "slider End: last tick")
        slider.send_keys(Keys.HOME)
        check(b.js("return window.replay.state().index") == 0, "slider Home: first tick")

        # the event list: phases, the gap, the formation regained; a click seeks
        items = drv.find_elements(By.CSS_SELECTOR, "#events li")
        texts = [li.text for li in items]
        for want in ("phase reshape", "phase turn_back", "phase formation",
                     "queue enters the gap", "formation regained"):
            check(any(want in x for x in texts), f"event list has '{want}'")
        li = next(li for li in items if "queue enters the gap" in li.text)
        li.click()
        st = b.js("return window.replay.state()")
        check(abs(st["t_s"] - entry) <= step_us / 1e6 + 1e-9,
              f"clicking 'queue enters the gap' seeks to {st['t_s']:.2f} s ({entry})")
        errors = b.console_errors()
        check(not errors, f"no errors in the console ({errors[:3]})")

        # broken pages must fail the same checks
        mutants = {
            "positions one tick late": ("const pos = (j) => [X(col.x[idx(j, k)] / 1000), "
                                        "Y(col.y[idx(j, k)] / 1000)];",
                                        "const pos = (j) => [X(col.x[idx(j, k + 1)] / 1000), "
                                        "Y(col.y[idx(j, k + 1)] / 1000)];"),
            "y axis flipped": ("const X = (x) => v.ox + x * v.s, Y = (y) => v.oy - y * v.s;",
                               "const X = (x) => v.ox + x * v.s, Y = (y) => v.oy + y * v.s;"),
            "every link solid": ("if (vl > 0 && holder[vl] === b) style = 'v';",
                                 "if (vl >= 0) style = 'v';"),
            "discs drawn beside where the record says": (
                "ctx.beginPath(); ctx.arc(px, py, r, 0, 2 * Math.PI); ctx.fill();",
                "ctx.beginPath(); ctx.arc(px + 3 * r, py, r, 0, 2 * Math.PI); ctx.fill();"),
            "links to the agent ahead of the followed one": (
                "links.push({ from: R.agents[j], to: b, style });",
                "links.push({ from: R.agents[j], to: col.leader[idx(R.colOf[b], k)] || b, "
                "style });"),
        }
        for name, (old, new) in mutants.items():
            if not check(old in html, f"mutant '{name}': the code it breaks is in the page"):
                continue
            bad_page = work / f"broken_{name.replace(' ', '_')}.html"
            bad_page.write_text(html.replace(old, new, 1))
            b.open_page(bad_page)
            b.js("window.replay.seekTick(arguments[0])", tick)
            bad, _ = check_drawing(b, at, modes, links_expected)
            check(bool(bad), f"mutant '{name}' fails the drawing checks ({bad[:1]})")

        # events.json beside a run: shown, marked; a broken one refused
        ev_run = work / "run_with_events"
        ev_run.mkdir()
        for n in ("trace.csv", "metrics.json", "frames.log"):
            os.symlink((run_dir / n).resolve(), ev_run / n)
        fault_t = times[tick] - 1.0
        (ev_run / "events.json").write_text(json.dumps({"events": [
            {"t_s": fault_t, "kind": "fault", "severity": "fault", "agent": who,
             "text": f"UAV {who} silent (test)", "duration_s": 3.0}]}))
        ev_page = work / "replay_events.html"
        r = run(tool + ["page", str(ev_run), "--scenario", a.scenario, "-o", str(ev_page), "-q"])
        check(r.returncode == 0, f"page with events.json ({r.stderr.strip()})")
        b.open_page(ev_page, f"tick={tick}")
        st = b.js("return window.replay.state()")
        check(st["tick"] == tick, f"#tick={tick} in the address opens at that tick")
        active = [e for e in st["drawn"]["events"] if e["text"] == f"UAV {who} silent (test)"]
        check(bool(active) and active[0]["agents"] == [who],
              "the events.json fault is marked at its time (active for its duration)")
        check(any(e["kind"] == "fault" and abs(e["t"] - fault_t) < 1e-9 for e in st["events"]),
              "the events.json fault is in the page's event list")
        (ev_run / "events.json").write_text(json.dumps([{"kind": "fault"}]))
        r = run(tool + ["page", str(ev_run), "--scenario", a.scenario, "-o", str(ev_page), "-q"])
        check(r.returncode == 2 and "t_s" in r.stderr,
              f"events.json without a time: exit 2 ({r.returncode}: {r.stderr.strip()})")

        # --- events the page derives from the trace: failsafe, a leader change, rejected frames.
        # The reference run has none, so a copy of its trace gets them.
        fault_run = work / "run_with_faults"
        fault_run.mkdir()
        for n in ("metrics.json", "frames.log"):
            os.symlink((run_dir / n).resolve(), fault_run / n)
        fs0, fs1, lead_k, rej_k = ticks[1000], ticks[1100], ticks[4000], ticks[3000]
        with open(run_dir / "trace.csv", newline="") as f, \
                open(fault_run / "trace.csv", "w", newline="") as g:
            rd = csv.DictReader(f)
            wr = csv.DictWriter(g, fieldnames=rd.fieldnames, lineterminator="\n")
            wr.writeheader()
            failsafe = next(v for v, name in modes.items() if name == "failsafe")
            for r in rd:
                k, ag = int(r["tick"]), int(r["agent"])
                if ag == 3 and fs0 <= k < fs1:
                    r["mode"] = str(failsafe)
                if k >= lead_k and ag in (1, 2):
                    r["role"] = "1" if ag == 2 else "0"
                if ag == 4 and k >= rej_k:
                    r["rx_rejected"] = str(int(r["rx_rejected"]) + 5)
                wr.writerow(r)
        fpage = work / "replay_faults.html"
        r = run(tool + ["page", str(fault_run), "--scenario", a.scenario, "-o", str(fpage), "-q"])
        check(r.returncode == 0, f"page of the run with faults ({r.stderr.strip()})")
        b.open_page(fpage, f"tick={(fs0 + fs1) // 2}")
        st = b.js("return window.replay.state()")
        got = {(e["kind"], e["text"], e["k"]) for e in st["events"]}
        for want in (("failsafe", "UAV 3 in failsafe", 1000),
                     ("failsafe", "UAV 3 out of failsafe", 1100),
                     ("leader", "UAV 2 is the leader (was UAV 1)", 4000),
                     ("rejected", "UAV 4 rejected 5 frames", 3000)):
            check(want in got, f"derived event {want}")
        ag3 = {x["id"]: x for x in st["drawn"]["agents"]}[3]
        check(ag3["mode"] == "failsafe" and
              any(e["text"] == "UAV 3 in failsafe" and e["agents"] == [3]
                  for e in st["drawn"]["events"]),
              "UAV 3 is drawn in failsafe, with its event marked, during the failsafe")
        b.js("window.replay.seekTick(arguments[0])", lead_k + 10)
        st = b.js("return window.replay.state()")
        roles = {x["id"]: x["role"] for x in st["drawn"]["agents"]}
        check(roles[2] == 1 and roles[1] == 0 and
              any(e["kind"] == "leader" for e in st["drawn"]["events"]),
              "after the leader change UAV 2 is drawn as the leader and the change is marked")
        check(not b.console_errors(), "no console errors on the run with faults")

    # --- the video: a 4 s window around the middle of the gap at 2x, 25 fps: 50 frames ---
    mp4, gif = work / "gap.mp4", work / "gap.gif"
    t0v = round(times[tick] - 2.0, 2)
    r = run(tool + ["video", str(run_dir), "--scenario", a.scenario, "--from", str(t0v), "--to",
                    str(t0v + 4.0), "--speed", "2", "--fps", "25", "--size", "640x360",
                    "--gif-fps", "10", "--gif-width", "320", "-o", str(mp4), "--gif", str(gif),
                    "-q"])
    check(r.returncode == 0, f"video written ({r.stdout.strip()} {r.stderr.strip()})")
    for path, frames_want, fps in ((mp4, 50, 25), (gif, 20, 10)):
        p = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
                            "-show_entries", "stream=codec_name,width,height,nb_read_frames,"
                            "duration,r_frame_rate", "-of", "json", str(path)],
                           capture_output=True, text=True)
        info = json.loads(p.stdout)["streams"][0] if p.returncode == 0 else {}
        print(f"     {path.name}: {info}")
        check(int(info.get("nb_read_frames", -1)) == frames_want,
              f"{path.name}: {info.get('nb_read_frames')} frames (want {frames_want})")
        check(abs(float(info.get("duration", -1)) - 2.0) < 1e-6,
              f"{path.name}: {info.get('duration')} s (want 2.0)")
    p = subprocess.run(["ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries",
                        "stream=codec_name,width,height", "-of", "json", str(mp4)],
                       capture_output=True, text=True)
    s0 = json.loads(p.stdout)["streams"][0]
    check(s0 == {"codec_name": "h264", "width": 640, "height": 360}, f"MP4 is H.264 640x360 ({s0})")

    # the video's frame 25 shows t0 + 2 s: the same drawing as the page's still of that tick
    still = work / "still.png"
    k_mid = max(k for k in ticks if times[k] <= t0v + 25 * 2 / 25 + 1e-9)
    r = run(tool + ["frame", str(run_dir), "--scenario", a.scenario, "--tick", str(k_mid),
                    "--size", "640x360", "-o", str(still), "-q"])
    grabs = [work / f"video_frame{n}.png" for n in (25, 0)]
    for n, g in zip((25, 0), grabs):
        subprocess.run(["ffmpeg", "-v", "error", "-y", "-i", str(mp4), "-vf",
                        f"select=eq(n\\,{n})", "-frames:v", "1", str(g)], check=False)
    if check(r.returncode == 0 and all(g.is_file() for g in grabs),
             f"still frame of tick {k_mid} and video frames 25, 0 written"):
        from PIL import Image, ImageChops, ImageStat

        def diff(x, y):
            d = ImageChops.difference(Image.open(x).convert("RGB"), Image.open(y).convert("RGB"))
            return sum(ImageStat.Stat(d).mean) / 3

        same, other = diff(grabs[0], still), diff(grabs[1], still)
        check(same < 1.5 and other > 2 * same,
              f"video frame 25 is the page's still of tick {k_mid} (mean difference {same:.2f}; "
              f"frame 0, 2 s earlier: {other:.2f})")

    print(f"{len(failures)} failed" if failures else "all passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

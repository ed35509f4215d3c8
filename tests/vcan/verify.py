#!/usr/bin/python3
"""Checks the JSON outputs of one vcan-suite run (tests/vcan/suite.sh), in one interpreter
start (process start-up is slow inside user-mode Linux).

    verify.py hosted_equal RUN_DIR
    verify.py bad_input RUN_DIR SENT_FRAMES
    verify.py node_killed RUN_DIR KILLED_NODE
    verify.py node_loss RUN_DIR LOST_NODE
    verify.py leader_loss RUN_DIR
    verify.py mirror_inject RUN_DIR FRAME
    verify.py mirror_echo RUN_DIR
    verify.py interrupted RUN_DIR mirror|hosted
    verify.py secured_hosted RUN_DIR
    verify.py secured_attacks KEYED_DIR KEYED_BASELINE CLASSIC_DIR CLASSIC_BASELINE

Prints what it found; exits 1 with the reason on the first failed expectation.
"""

import json
import os
import sys


def load(run, name):
    with open(os.path.join(run, name)) as f:
        return json.load(f)


def expect(cond, message):
    if not cond:
        print("FAIL: " + message)
        sys.exit(1)


def nodes(run, count):
    return {i: load(run, "node_%d.json" % i) for i in range(1, count + 1)}


def hosted_equal(run):
    h = load(run, "hosted.json")
    m = load(run, "metrics.json")
    agents = m["agents"]
    for i, d in nodes(run, agents).items():
        expect(d["exit"] == "end_complete", "node %d ended with %s: %s" % (i, d["exit"], d["message"]))
        expect(d["steps"] == m["ticks"], "node %d stepped %d of %d ticks" % (i, d["steps"], m["ticks"]))
    ok = [s for s in h["node_processes"] if s.endswith("exited with status 0")]
    expect(len(ok) == agents, "node processes: %s" % h["node_processes"])
    expect(h["completed"] and h["error"] == "", "hosted.json: %s" % h["error"])
    print("%d node processes stepped all %d ticks and exited 0; mean wait per tick %.2f ms, max %.1f ms"
          % (agents, m["ticks"], h["mean_tick_wait_ms"], h["max_tick_wait_ms"]))


def bad_input(run, sent):
    h = load(run, "hosted.json")
    bus = h["swarm_bus"]
    taken = bus["external_frames"] + bus["external_refused"] + bus["kernel_drops"]
    sent -= 1  # the error frame is counted apart
    expect(taken >= sent, "the simulator took in %d of the %d frames sent" % (taken, sent))
    expect(bus["error_frames"] == 1, "%d error frames seen, 1 sent" % bus["error_frames"])
    expect(h["completed"], "run not completed: %s" % h["error"])
    ns = nodes(run, 5)
    for i, d in ns.items():
        fw = d["firmware"]
        expect(d["exit"] == "end_complete", "node %d ended with %s" % (i, d["exit"]))
        for status in ("unknown_id", "not_extended", "reserved_bits", "wrong_dlc", "bad_crc"):
            expect(fw["rx_rejected"][status] >= 1, "node %d counted no %s" % (i, status))
        expect(d["port"]["bus_errors"] == 1, "node %d's port counted %d bus errors" % (i, d["port"]["bus_errors"]))
        if i == 2:  # the replayed frames claim node 2: it sees its own ID
            expect(fw["rx_own_id"] >= 3, "node 2 counted %d frames claiming its ID" % fw["rx_own_id"])
        else:
            expect(fw["rx_repeated"] >= 1, "node %d counted no repeated counter" % i)
            expect(fw["rx_resync"] >= 1, "node %d counted no stale counter" % i)
    expect(ns[3]["firmware"]["rx_own_id"] >= 1, "node 3 did not count the frame claiming its ID")
    m = load(run, "metrics.json")
    sep, bound = m["safety"]["min_separation_m"], m["safety"]["separation_bound_m"]
    expect(sep >= bound, "separation %.3f m below the bound %.3f m" % (sep, bound))
    print("every node counted unknown_id, not_extended, reserved_bits, wrong_dlc and bad_crc; "
          "nodes 1, 3, 4, 5 a repeated and a stale counter, node 2 the frames claiming its ID; "
          "node 3 the Heartbeat claiming its ID")
    print("the error frame: one bus error on every node's port")
    print("the run completed; min separation %.3f m (bound %.1f m)" % (sep, bound))
    for i, d in ns.items():
        fw = d["firmware"]
        rejected = {k: v for k, v in fw["rx_rejected"].items() if v}
        print("node %d: rejected %s, own_id %d, repeated %d, resync %d, rx_dropped %d, backlog %d"
              % (i, rejected, fw["rx_own_id"], fw["rx_repeated"], fw["rx_resync"],
                 d["port"]["rx_dropped"], fw["rx_backlog"]))
    print("swarm bus: %s" % bus)


def node_killed(run, killed):
    h = load(run, "hosted.json")
    m = load(run, "metrics.json")
    expect(not h["completed"], "hosted.json says the run completed")
    expect(("node %d " % killed) in h["error"], "the error does not name node %d: %s" % (killed, h["error"]))
    expect(0 < m["ticks"] < 1500, "metrics cover %d ticks" % m["ticks"])
    for i, d in nodes_except(run, 5, killed).items():
        expect(d["exit"] == "end_aborted", "node %d ended with %s" % (i, d["exit"]))
    with open(os.path.join(run, "trace.csv"), "rb") as f:
        trace = f.read()
    expect(trace.endswith(b"\n"), "trace.csv ends mid-line")
    last_tick = int(trace.rstrip(b"\n").rsplit(b"\n", 1)[-1].split(b",")[0])
    expect(last_tick == m["ticks"] - 1, "trace.csv ends at tick %d, the metrics at %d" % (last_tick, m["ticks"]))
    with open(os.path.join(run, "frames.log"), "rb") as f:
        log = f.read()
    expect(log.endswith(b"\n"), "frames.log ends mid-line")
    print("error: %s" % h["error"])
    print("frames.log (%d frames), trace.csv (to tick %d) and metrics.json (%d ticks) written; "
          "the other nodes were told to stop" % (log.count(b"\n"), last_tick, m["ticks"]))


def nodes_except(run, count, skip):
    return {i: load(run, "node_%d.json" % i) for i in range(1, count + 1) if i != skip}


def node_loss(run, lost):
    h = load(run, "hosted.json")
    m = load(run, "metrics.json")
    expect(h["completed"], "run not completed: %s" % h["error"])
    info = h["nodes"][lost - 1]
    expect(info["lost"], "node %d not marked lost" % lost)
    cfg_offline = 150  # 3 s heartbeat timeout at 20 ms
    expect(info["lost_at_tick"] + cfg_offline < m["ticks"],
           "node %d lost at tick %d: too late to see it go offline" % (lost, info["lost_at_tick"]))
    for i, d in nodes_except(run, 5, lost).items():
        expect(d["exit"] == "end_complete", "node %d ended with %s" % (i, d["exit"]))
        expect(d["neighbours_offline"] == [lost], "node %d sees offline %s" % (i, d["neighbours_offline"]))
        expect(d["steps"] == m["ticks"], "node %d stepped %d of %d ticks" % (i, d["steps"], m["ticks"]))
    print("node %d %s; the run completed (%d ticks); the other nodes list node %d offline and "
          "every other node online" % (lost, info["why"], m["ticks"], lost))


def leader_loss(run):
    """Node 1 (the leader) killed: agent 2 leads within offline_after (150 ticks) plus 10, no
    other agent leads after that, and at the end agents 3..5 are within the slot tolerance of
    their slots around agent 2 (trace.csv's slot_error_m is measured around the acting leader)
    and every bound was kept."""
    import csv
    h = load(run, "hosted.json")
    m = load(run, "metrics.json")
    expect(h["completed"], "run not completed: %s" % h["error"])
    info = h["nodes"][0]
    expect(info["lost"], "node 1 not marked lost")
    lost = info["lost_at_tick"]
    elected = None
    leaders_after = set()
    last = {}
    bad_tick = lost  # the last tick some survivor was out of its slot around the acting leader
    with open(os.path.join(run, "trace.csv"), newline="") as f:
        for r in csv.DictReader(f):
            tick, agent = int(r["tick"]), int(r["agent"])
            if agent == 1 or tick < lost:
                continue
            if r["role"] == "1":
                if elected is None:
                    elected = (tick, agent)
                if tick > elected[0] + 10:
                    leaders_after.add(agent)
            last[agent] = r
            if agent != 2 and float(r["slot_error_m"]) > 1.0:
                bad_tick = max(bad_tick, tick)
    expect(elected is not None, "no successor leader after node 1 was lost at tick %d" % lost)
    expect(elected[1] == 2, "agent %d took the lead, expected 2" % elected[1])
    expect(elected[0] - lost <= 150 + 10, "successor after %d ticks" % (elected[0] - lost))
    expect(leaders_after <= {2}, "other leaders after the election: %s" % sorted(leaders_after))
    errors = {a: float(last[a]["slot_error_m"]) for a in (3, 4, 5)}
    tolerance = 1.0
    expect(all(e <= tolerance for e in errors.values()),
           "not re-formed around agent 2 at the end: slot errors %s" % errors)
    expect(m["safety"]["bounds_kept"], "bounds not kept: %s" % m["safety"])
    dt = m["step_ms"] / 1000.0
    print("node 1 %s; agent 2 leads from tick %d (+%.2f s); survivors within 1 m of their slots "
          "around it from tick %d (+%.2f s after the loss) to the end (slot errors at the end %s "
          "m); min separation %.3f m" % (
              info["why"], elected[0], (elected[0] - lost) * dt, bad_tick + 1,
              (bad_tick + 1 - lost) * dt, {a: round(e, 3) for a, e in errors.items()},
              m["safety"]["min_separation_m"]))


def mirror_inject(run, frame):
    """A frame sent from outside during a mirror-mode run joined the simulated bus: it is in
    the log once, and every agent's firmware rejected it."""
    with open(os.path.join(run, "frames.log")) as f:
        lines = [l.split()[2] for l in f if l.strip()]
    expect(lines.count(frame) == 1, "%s is %d times in frames.log" % (frame, lines.count(frame)))
    m = load(run, "metrics.json")
    for a in m["agent_diagnostics"]:
        expect(a["rx_rejected"].get("bad_crc", 0) == 1,
               "agent %d rejected %s" % (a["id"], a["rx_rejected"]))
    live = load(run, "live.json")
    expect(live["swarm_bus"]["external_frames"] == 1, "live.json: %s" % live["swarm_bus"])
    print("the frame sent from outside is in frames.log once, every agent counted it as bad_crc")


def mirror_echo(run):
    """Every frame the simulator wrote came back to it from the kernel: the interface delivered
    them all (a reader's losses are its own receive buffer's)."""
    bus = load(run, "live.json")["swarm_bus"]
    expect(bus["echoed_frames"] == bus["mirrored_frames"] > 0,
           "%d frames written, %d looped back" % (bus["mirrored_frames"], bus["echoed_frames"]))
    print("the kernel looped back all %d frames written (%d waits for buffer space)"
          % (bus["echoed_frames"], bus["write_retries"]))


def manifest_matches(run):
    import hashlib
    man = load(run, "manifest.json")
    for name, want in man["files"].items():
        with open(os.path.join(run, name), "rb") as f:
            b = f.read()
        expect(len(b) == want["bytes"] and hashlib.sha256(b).hexdigest() == want["sha256"],
               "%s does not match manifest.json" % name)
    return man


def interrupted(run, mode):
    m = load(run, "metrics.json")
    r = m["run"]
    expect(r["end"] == "interrupted" and 0 < r["ticks"] < r["planned_ticks"],
           "%s: metrics.json run: %s" % (mode, r))
    with open(os.path.join(run, "trace.csv"), "rb") as f:
        trace = f.read()
    expect(trace.endswith(b"\n"), "%s: trace.csv ends mid-line" % mode)
    rows = trace.rstrip(b"\n").split(b"\n")[1:]
    expect(len(rows) == r["ticks"] * m["agents"] and int(rows[-1].split(b",")[0]) == r["ticks"] - 1,
           "%s: trace.csv has %d rows for %d ticks" % (mode, len(rows), r["ticks"]))
    side = load(run, "live.json" if mode == "mirror" else "hosted.json")
    expect(side["completed"] is False and side["run_id"] == r["id"],
           "%s: %s" % (mode, {k: side.get(k) for k in ("completed", "run_id")}))
    man = manifest_matches(run)
    expect(man["run"] == r, "%s: manifest run differs from metrics.json run" % mode)
    listed = set(man["files"])
    expect({"frames.log", "trace.csv", "metrics.json"} <= listed, "%s: manifest lists %s" % (mode, listed))
    if mode == "hosted":
        for i, d in nodes(run, m["agents"]).items():
            expect(d["exit"] == "end_aborted", "node %d ended with %s" % (i, d["exit"]))
        expect("node_1.json" in listed and "hosted.json" in listed, "manifest lists %s" % listed)
    leftovers = [f for f in os.listdir(run) if f.endswith((".partial", ".tmp"))]
    expect(not leftovers, "%s: temporary files left: %s" % (mode, leftovers))
    print("%s: SIGINT after %d of %d ticks: exit 130, whole outputs, manifest matches every file%s"
          % (mode, r["ticks"], r["planned_ticks"], ", every node told to stop" if mode == "hosted" else ""))


def secured_hosted(run):
    h = load(run, "hosted.json")
    expect(h["completed"], "run not completed: %s" % h["error"])
    ns = nodes(run, 5)
    for i, d in ns.items():
        expect(d["exit"] == "end_complete", "node %d ended with %s" % (i, d["exit"]))
        sec = d.get("security")
        expect(sec is not None, "node %d wrote no security counters (not keyed?)" % i)
        expect(sec["opened"]["authentic"] > 1000, "node %d opened only %d authentic frames"
               % (i, sec["opened"]["authentic"]))
        expect(sec["rejected"] == 0, "node %d rejected %d frames of a clean run" % (i, sec["rejected"]))
        expect(sec["sealed"]["secured"] > 0, "node %d sealed nothing" % i)
    print("every node keyed: " + ", ".join(
        "node %d sealed %d, opened %d authentic" % (i, d["security"]["sealed"]["secured"],
                                                     d["security"]["opened"]["authentic"])
        for i, d in ns.items()))


# trace.csv rows keyed by (tick, agent) without the rx_rejected column (it counts the attack's
# frames: the column that must move) -- everything the swarm did.
def trajectory(path):
    rows = {}
    with open(path) as f:
        header = f.readline().strip().split(",")
        skip = header.index("rx_rejected")
        for line in f:
            c = line.strip().split(",")
            rows[(int(c[0]), int(c[2]))] = [v for k, v in enumerate(c) if k != skip]
    return header, rows


def divergence_m(a_path, b_path):
    header, a = trajectory(a_path)
    _, b = trajectory(b_path)
    x, y = header.index("x_m"), header.index("y_m")
    worst = 0.0
    for key, ra in a.items():
        rb = b.get(key)
        if rb is None:
            continue
        worst = max(worst, ((float(ra[x]) - float(rb[x])) ** 2 + (float(ra[y]) - float(rb[y])) ** 2) ** 0.5)
    return worst, a == b


def bus_evidence(decoded_path, frames_log, sent_total):
    """What the bus itself shows of a keyed attacked run: swarm_decode --key's verdicts on the
    candump capture (every attack frame unauthentic, every other frame authentic: the decoder's
    freshness follows the SYNC ticks, so load does not push genuine frames out of the window)
    and each node's last authentic Heartbeat (Rejected, health)."""
    with open(decoded_path) as f:
        recs = [json.loads(line) for line in f if line.strip()]
    with open(frames_log) as f:
        log = [line.split()[2] for line in f if line.strip()]
    verdicts = {}
    unauthentic = 0
    last_hb = {}
    for r in recs:
        if r.get("message") == "Sync":
            continue
        auth = r.get("auth", "-")
        verdicts[auth] = verdicts.get(auth, 0) + 1
        if auth != "authentic":
            unauthentic += 1
        elif r.get("message") == "Heartbeat":
            last_hb[r["sender"]] = r["signals"]
    expect(unauthentic == sent_total,
           "swarm_decode --key: %d frames of the capture not authentic, %d attack frames sent (%s)"
           % (unauthentic, sent_total, verdicts))
    expect(verdicts.get("authentic", 0) == len(log) - sent_total,
           "swarm_decode --key: %d authentic frames, frames.log holds %d genuine ones"
           % (verdicts.get("authentic", 0), len(log) - sent_total))
    return verdicts, last_hb


def per_kind_verdicts(kdir, decoded_path):
    """swarm_decode --key's verdicts on the capture, per attack kind: each attack frame is found
    by its bytes (the blind forgeries in blind.txt, the pre-emptions in preempt.log; a replay
    is the recorded genuine frame again, so its first copy is the genuine one)."""
    def norm(tok):  # ID#DATA, without CAN FD flags
        i, _, d = tok.partition("##")
        return "%s#%s" % (i, d[1:]) if d else tok
    kind_of = {}
    with open(os.path.join(kdir, "blind.txt")) as f:
        for line in f:
            name, tok = line.split()
            kind_of[norm(tok)] = name.split("_")[0]
    with open(os.path.join(kdir, "preempt.log")) as f:
        for line in f:
            if line.strip():
                kind_of[norm(line.split()[2])] = "preempt"
    with open(os.path.join(kdir, "replay.txt")) as f:
        replay = norm(f.read().strip())
    kinds = {}
    replay_seen = 0
    with open(decoded_path) as f:
        for line in f:
            r = json.loads(line)
            tok = "%08X#%s" % (r["id"], r["data"])
            kind = kind_of.get(tok)
            if tok == replay:
                replay_seen += 1
                kind = "replay" if replay_seen > 1 else None
            if kind is not None:
                v = kinds.setdefault(kind, {})
                v[r.get("auth", "-")] = v.get(r.get("auth", "-"), 0) + 1
    return kinds


def preempted_in_time(capture_path, preempt_path):
    """How many pre-emptions were on the bus before the genuine frame they pre-empt: the
    leader's next genuine AgentPose carries the forgery's counter (the low nibble of byte 1)."""
    with open(preempt_path) as f:
        forged = [line.split()[2] for line in f if line.strip()]
    data = lambda tok: tok.split("#")[-1][1:] if "##" in tok else tok.split("#")[-1]  # noqa: E731
    forged_data = {data(t) for t in forged}
    first_seen = {}
    in_time = 0
    pending = {}
    with open(capture_path) as f:
        for line in f:
            parts = line.split()
            if len(parts) < 3 or not parts[2].startswith("0C800001#"):
                continue
            d = data(parts[2])
            counter = int(d[3], 16)
            if d in forged_data:
                if d not in first_seen:
                    first_seen[d] = True
                    pending[counter] = True
            else:
                in_time += 1 if counter in pending else 0
                pending.clear()
    return in_time, len(forged)


def secured_attacks(keyed, keyed_base, classic, classic_base):
    with open(os.path.join(keyed, "sent.json")) as f:
        sent = json.load(f)
    run = os.path.join(keyed, "run")
    h = load(run, "hosted.json")
    expect(h["completed"], "keyed run not completed: %s" % h["error"])
    taken = h["swarm_bus"]["external_frames"]
    total = sum(sent.values())
    expect(sent["preempt"] > 0, "no pre-emption was sent (preempt_filter heard no leader pose)")
    expect(taken == total, "the simulator took in %d of the %d attack frames (kernel drops %d)"
           % (taken, total, h["swarm_bus"]["kernel_drops"]))
    forged = sent["reshape"] + sent["slots"] + sent["claim"] + sent["preempt"]
    blind = sent["reshape"] + sent["slots"] + sent["claim"]
    verdicts, last_hb = bus_evidence(os.path.join(keyed, "decoded.jsonl"), os.path.join(run, "frames.log"), total)
    kinds = per_kind_verdicts(keyed, os.path.join(keyed, "decoded.jsonl"))
    for kind, n in sent.items():
        v = kinds.get(kind, {})
        expect(sum(v.values()) == n and "authentic" not in v,
               "swarm_decode --key on the capture: %s frames %s, %d sent" % (kind, v, n))
    ns = nodes(run, 5)
    for i, d in ns.items():
        expect(d["exit"] == "end_complete", "node %d ended with %s" % (i, d["exit"]))
        o = d["security"]["opened"]
        if i == 1:
            # Every forgery and the replay claim node 1: its own ID from someone else (a replay
            # outside the freshness window does not verify either, so it counts as forged).
            conflicts = d["security"]["id_conflict_forged"] + d["security"]["id_conflict_keyed"]
            expect(conflicts >= forged + sent["replay"],
                   "node 1 counted %d frames in its name, %d sent" % (conflicts, forged + sent["replay"]))
            expect(d["security"]["id_conflict"], "node 1 raised no ID conflict")
        else:
            # The forgeries with a freshness value the receiver has not seen fail their MAC;
            # a pre-emption that arrives after the genuine frame it tried to beat is stale, and
            # so is (or out of the window) the replay.
            expect(o["bad_mac"] >= blind, "node %d counted %d bad MACs, %d blind forgeries sent"
                   % (i, o["bad_mac"], blind))
            late = o["bad_mac"] + o["stale"] + o["out_of_window"]
            expect(late >= forged + sent["replay"],
                   "node %d rejected %d frames as bad MAC/stale/out of window, %d sent"
                   % (i, late, forged + sent["replay"]))
        expect(o["authentic"] > 500, "node %d opened only %d authentic frames" % (i, o["authentic"]))
        # On the bus: the node's own (authentic) Heartbeat reports what it rejected.
        hb = last_hb.get(i)
        expect(hb is not None, "no authentic Heartbeat of node %d in the capture" % i)
        want = min(255, total)
        expect(hb["Rejected"]["raw"] >= want, "node %d's last Heartbeat says Rejected %d, expected >= %d"
               % (i, hb["Rejected"]["raw"], want))
        if i == 1:
            expect(hb["Health"]["raw"] & 0x20, "node 1's Heartbeat lacks the ID-conflict health bit: %d"
                   % hb["Health"]["raw"])
    d_keyed, same = divergence_m(os.path.join(run, "trace.csv"), os.path.join(keyed_base, "trace.csv"))
    expect(same, "the keyed swarm moved under the attack: %.3f m from the unattacked run" % d_keyed)
    crun = os.path.join(classic, "run")
    hc = load(crun, "hosted.json")
    expect(hc["completed"], "classic run not completed: %s" % hc["error"])
    with open(os.path.join(classic, "sent.json")) as f:
        csent = json.load(f)
    ctaken = hc["swarm_bus"]["external_frames"]
    expect(ctaken == sum(csent.values()), "classic: the simulator took in %d of the %d attack frames"
           % (ctaken, sum(csent.values())))
    d_classic, _ = divergence_m(os.path.join(crun, "trace.csv"), os.path.join(classic_base, "trace.csv"))
    expect(d_classic > 1.0, "the same attack on classic frames moved the unkeyed swarm only %.3f m: "
           "the check could not fail" % d_classic)
    k_in_time, k_pre = preempted_in_time(os.path.join(keyed, "capture.log"), os.path.join(keyed, "preempt.log"))
    c_in_time, c_pre = preempted_in_time(os.path.join(classic, "capture.log"), os.path.join(classic, "preempt.log"))
    # A pre-emption test in which no forgery beat the frame it pre-empts tested nothing.
    expect(k_in_time >= 1, "keyed: no pre-emption reached the bus before the genuine frame (%d sent): "
           "the machine is too loaded for the attack" % k_pre)
    print("keyed: attack frames sent by canplayer/cansend: %s, %d in all; the simulator took in %d"
          % (sent, total, taken))
    print("pre-emptions on the bus before the genuine frame they pre-empt: keyed %d of %d, classic %d of %d"
          % (k_in_time, k_pre, c_in_time, c_pre))
    for i, d in ns.items():
        sec = d["security"]
        rejected = {k: v for k, v in sec["opened"].items() if v and k not in ("authentic", "unsecured")}
        print("node %d: rejected %s; id_conflict forged %d keyed %d; last Heartbeat Rejected %d, health 0x%02X" % (
            i, rejected, sec["id_conflict_forged"], sec["id_conflict_keyed"],
            last_hb[i]["Rejected"]["raw"], last_hb[i]["Health"]["raw"]))
    print("swarm_decode --key on the capture: %s (the %d attack frames are the unauthentic ones); "
          "per attack: %s" % ({k: v for k, v in verdicts.items()}, total, kinds))
    print("keyed: trace.csv (every column but rx_rejected) identical to the unattacked keyed run")
    print("classic (v_flight_5, the same attacks as classic frames, %s): the swarm moved %.2f m "
          "from the unattacked run" % (csent, d_classic))


def main():
    what, run = sys.argv[1], sys.argv[2]
    if what == "hosted_equal":
        hosted_equal(run)
    elif what == "bad_input":
        bad_input(run, int(sys.argv[3]))
    elif what == "node_killed":
        node_killed(run, int(sys.argv[3]))
    elif what == "node_loss":
        node_loss(run, int(sys.argv[3]))
    elif what == "leader_loss":
        leader_loss(run)
    elif what == "mirror_inject":
        mirror_inject(run, sys.argv[3])
    elif what == "mirror_echo":
        mirror_echo(run)
    elif what == "interrupted":
        interrupted(run, sys.argv[3])
    elif what == "secured_hosted":
        secured_hosted(run)
    elif what == "secured_attacks":
        secured_attacks(run, *sys.argv[3:6])
    else:
        print("verify.py: unknown check " + what)
        sys.exit(2)


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Unit tests of tools/campaign without the simulator: distributions, the campaign file's
errors, the TOML writer, the gap generator (against scenarios/paper.toml and a brute-force
measurement of the generated scenes), statistics (against scipy and published values), and
the report's analysis of fabricated results.

    campaign_unit_test.py --root REPO
"""

import argparse
import copy
import json
import math
import os
import sys
import tempfile
import tomllib
import unittest

ROOT = None


def setUpModule():
    sys.path.insert(0, os.path.join(ROOT, "tools"))


def write(d, name, text):
    p = os.path.join(d, name)
    with open(p, "w", encoding="utf-8") as f:
        f.write(text)
    return p


PAPER = None


def paper_path():
    return os.path.join(ROOT, "scenarios", "paper.toml")


def campaign_text(body: str, scenes: int = 4, extra: str = "") -> str:
    return (f'[campaign]\nname = "t"\nseed = 7\nscenes = {scenes}\n{extra}'
            f'base = "{paper_path()}"\n\n{body}')


class Distributions(unittest.TestCase):
    def test_streams_are_stable_and_independent(self):
        from campaign import distributions as d
        # A fixed value: SHA-256("7/3/x/0")[:8] >> 11 / 2**53, the documented construction.
        import hashlib
        h = hashlib.sha256(b"7/3/x/0").digest()
        self.assertEqual(d.uniform01(7, 3, "x", 0), (int.from_bytes(h[:8], "big") >> 11) / 2**53)
        a = [d.uniform01(7, s, "x", 0) for s in range(2000)]
        self.assertTrue(all(0.0 <= u < 1.0 for u in a))
        self.assertNotEqual(d.uniform01(7, 3, "x", 0), d.uniform01(7, 3, "y", 0))
        self.assertNotEqual(d.uniform01(7, 3, "x", 0), d.uniform01(8, 3, "x", 0))
        # Roughly uniform: Kolmogorov-Smirnov against U(0, 1), scipy as the oracle.
        from scipy import stats
        self.assertGreater(stats.kstest(a, "uniform").pvalue, 1e-3)

    def test_adding_a_parameter_moves_no_other(self):
        from campaign import distributions as d
        p1 = {"a.x": d.parse({"uniform": [0, 1]})}
        p2 = dict(p1, **{"a.y": d.parse({"int_uniform": [1, 9]})})
        for s in range(50):
            v1 = d.sample_all(p1, 1, s, lambda n: None)
            v2 = d.sample_all(p2, 1, s, lambda n: None)
            self.assertEqual(v1["a.x"], v2["a.x"])

    def test_kinds_and_modifiers(self):
        from campaign import distributions as d
        n = 4000

        def draw(spec, fixed=lambda name: 2.0):
            p = {"t.k": d.parse(spec)}
            return [d.sample_all(p, 3, s, fixed)["t.k"] for s in range(n)]

        v = draw({"int_uniform": [2, 16]})
        self.assertEqual(set(v), set(range(2, 17)))
        self.assertTrue(all(isinstance(x, int) for x in v))
        v = draw({"uniform": [3.0, 10.0], "step": 0.1})
        self.assertTrue(all(3.0 <= x <= 10.0 and abs(x * 10 - round(x * 10)) < 1e-9 for x in v))
        self.assertTrue(all(len(repr(x)) <= 5 for x in v), "step leaves readable values")
        v = draw({"choice": ["left", "right"], "weights": [3, 1]})
        self.assertAlmostEqual(v.count("left") / n, 0.75, delta=0.03)
        v = draw({"bernoulli": 0.2})
        self.assertAlmostEqual(sum(v) / n, 0.2, delta=0.02)
        v = draw({"mixture": [{"weight": 7, "int_uniform": [2, 16]},
                              {"weight": 1, "int_uniform": [17, 64]}]})
        self.assertAlmostEqual(sum(x > 16 for x in v) / n, 1 / 8, delta=0.02)
        self.assertEqual(min(v), 2)
        self.assertEqual(max(v), 64)
        v = draw({"normal": [1.0, 2.0], "clip": [0.0, 3.0]})
        self.assertTrue(all(0.0 <= x <= 3.0 for x in v))
        v = draw({"log_uniform": [1.0, 100.0]})
        self.assertAlmostEqual(sum(x < 10 for x in v) / n, 0.5, delta=0.03)
        v = draw({"uniform": [1.5, 2.5], "times": "mission.cruise_speed_mps"})
        self.assertTrue(all(3.0 <= x <= 5.0 for x in v))
        v = draw(5)
        self.assertEqual(set(v), {5})

    def test_bad_distributions(self):
        from campaign import distributions as d
        for bad, what in [({"unifrom": [1, 2]}, "unknown distribution key"),
                          ({"uniform": [2, 1]}, "above the upper"),
                          ({"uniform": [1]}, "two numbers"),
                          ({"int_uniform": [1.0, 2]}, "two integers"),
                          ({"choice": []}, "non-empty"),
                          ({"choice": [1, 2], "weights": [1]}, "2 numbers"),
                          ({"bernoulli": 1.5}, "probability"),
                          ({"uniform": [0, 1], "choice": [1]}, "exactly one"),
                          ({"uniform": [0, 1], "step": 0}, "positive"),
                          ({"int_uniform": [0, 1], "step": 1}, "does not apply"),
                          ({"mixture": [{"uniform": [0, 1]}]}, "no 'weight'"),
                          ({"log_uniform": [0, 1]}, "0 < lo"),
                          ({"bernoulli": 0.5, "times": "a.b"}, "numeric")]:
            with self.assertRaises(d.DistributionError, msg=str(bad)) as cm:
                d.parse(bad)
            self.assertIn(what, str(cm.exception), bad)


class CampaignFile(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="campaign-unit-")

    def error(self, text):
        from campaign import spec
        p = write(self.tmp, "c.toml", text)
        with self.assertRaises(spec.CampaignError) as cm:
            spec.load(p)
        return str(cm.exception)

    def test_errors_name_file_line_and_key(self):
        e = self.error(campaign_text('[geometry]\ngap_widht_m = 5.0\n'))
        self.assertRegex(e, r"c\.toml:8: geometry\.gap_widht_m: unknown key \(did you mean "
                            r"'gap_width_m'\?\)")
        e = self.error(campaign_text('[geometry]\ngap_width_m = { uniform = [-2.0, 5.0] }\n'))
        self.assertRegex(e, r"c\.toml:8: geometry\.gap_width_m: must be a number above 0")
        e = self.error(campaign_text('[vary.swarm]\nagents = { int_uniform = [2, 16], step = 1 }\n'))
        self.assertRegex(e, r"c\.toml:8: vary\.swarm\.agents: 'step' does not apply")
        e = self.error(campaign_text('[vary.mission]\nroute = [[1.0, 2.0]]\n'))
        self.assertRegex(e, r"c\.toml:8: vary\.mission\.route: cannot be varied")
        e = self.error(campaign_text('[vary.run]\nalgorithm = "dfrpsr"\n'))
        self.assertIn("vary.run.algorithm: cannot be varied", e)
        e = self.error(campaign_text('', extra='algorithms = ["dfrpsr", "sense_and_avoid"]\n'))
        self.assertRegex(e, r"c\.toml:5: campaign\.algorithms: unknown algorithm .*did you mean "
                            r"'sense_avoid'")
        e = self.error(campaign_text('[vary.vehicle]\nmax_speed_mps = { uniform = [1, 2], '
                                     'times = "vehicle.max_speed_mps" }\n'))
        self.assertIn("cycle", e)
        e = self.error(campaign_text('[vary.vehicle]\nmax_speed_mps = { uniform = [1, 2], '
                                     'times = "mission.nothing" }\n'))
        self.assertIn("neither varied nor in the base scenario", e)
        e = self.error('[campaign]\nname = "t"\nseed = 1\nscenes = 1\n')
        self.assertRegex(e, r"c\.toml:1: campaign\.base: required key is missing")
        e = self.error('[campaign]\nname = "t"\nseed = 1\nscenes = 1\nbase = "nope.toml"\n')
        self.assertRegex(e, r"c\.toml:5: campaign\.base: cannot open")
        e = self.error('[campaign]\nname = "t"\nseed = 1\nscenes = 0\nbase = "x"\n')
        self.assertRegex(e, r"c\.toml:4: campaign\.scenes: must be between 1")
        e = self.error('[campaign\nname = "t"\n')
        self.assertRegex(e, r"c\.toml:1:\d+: ")
        e = self.error(campaign_text('[vary]\n[vary.faults]\nloss = { uniform = [0.0, 0.2] }\n'
                                     '[geometry]\ngap_side = { choice = ["left", "up"] }\n'))
        self.assertRegex(e, r"c\.toml:11: geometry\.gap_side: must be \"left\" or \"right\"")
        e = self.error(campaign_text('[vary.swarm]\nagents = 5\n[[vary.fault]]\n'
                                     'present = { uniform = [0, 1] }\n'))
        self.assertRegex(e, r"c\.toml:10: vary\.fault\.present: must be true, false or")

    def test_report_bins(self):
        from campaign import spec
        p = write(self.tmp, "c.toml", campaign_text(
            '[vary.swarm]\nagents = { int_uniform = [2, 64] }\n'
            '[report]\nbins = { "swarm.agents" = [2, 5, 9, 17, 33, 64] }\n'))
        self.assertEqual(spec.load(p).bins, {"swarm.agents": [2, 5, 9, 17, 33, 64]})
        e = self.error(campaign_text('[report]\nbins = { "swarm.agnets" = [2, 5] }\n'))
        self.assertRegex(e, r"c\.toml:8: report\.bins: 'swarm\.agnets' is neither varied")
        e = self.error(campaign_text('[vary.swarm]\nagents = { int_uniform = [2, 64] }\n'
                                     '[report]\nbins = { "swarm.agents" = [5, 2] }\n'))
        self.assertIn("increasing", e)

    def test_generic_tables_and_blocks_pass_through(self):
        """Tables the tool does not know (the fault mix, later) are varied the same way and
        left to the simulator to validate."""
        from campaign import spec, plan
        p = write(self.tmp, "c.toml", campaign_text(
            '[vary.faults]\nloss = { uniform = [0.0, 0.2], step = 0.01 }\n'
            '[[vary.fault]]\nkind = "silent"\nnode = { int_uniform = [1, 5] }\n'
            'present = { bernoulli = 0.5 }\n', scenes=40))
        c = spec.load(p)
        self.assertIn("faults.loss", c.varied())
        self.assertIn("fault[0].node", c.varied())
        seen_present = set()
        for i in range(40):
            sc = plan.build_scene(c, i)
            doc = tomllib.loads(sc.texts[sc.runs[0].id])
            self.assertTrue(0.0 <= doc["faults"]["loss"] <= 0.2)
            present = "fault" in doc
            seen_present.add(present)
            if present:
                self.assertEqual(doc["fault"][0]["kind"], "silent")
                self.assertIn(doc["fault"][0]["node"], range(1, 6))
        self.assertEqual(seen_present, {True, False})


class FaultCampaign(unittest.TestCase):
    def test_the_shipped_fault_campaign_draws_the_fault_mix(self):
        """tools/campaigns/faults.toml: random loss up to 20 % in every scene, a follower lost
        in about 30 % and the leader in about 20 % of the scenes (binomial bounds), as
        [[fault]] entries of the scenario format (scenarios/README.md, "Faults")."""
        from campaign import spec, plan
        c = spec.load(os.path.join(ROOT, "tools", "campaigns", "faults.toml"))
        n, follower, leader, losses = 200, 0, 0, []
        for i in range(n):
            sc = plan.build_scene(c, i)
            doc = tomllib.loads(sc.texts[sc.runs[0].id])
            faults = doc["fault"]
            self.assertEqual(faults[0]["kind"], "frame_loss")
            self.assertEqual(faults[0]["nodes"], "all")
            losses.append(faults[0]["loss"])
            crashes = [f for f in faults[1:] if f["kind"] == "crash"]
            self.assertEqual(len(crashes), len(faults) - 1)
            for f in crashes:
                self.assertTrue(10.0 <= f["from_s"] <= 60.0)
                self.assertLess(f["from_s"], doc["run"]["duration_s"])
                if f["nodes"] == 1:
                    leader += 1
                else:
                    self.assertIn(f["nodes"], range(2, 6))
                    follower += 1
            # Both algorithms of a scene fly the same faults.
            self.assertEqual(tomllib.loads(sc.texts[sc.runs[1].id])["fault"], faults)
        self.assertTrue(all(0.0 <= x <= 0.2 for x in losses))
        self.assertGreater(max(losses), 0.15)
        # 4 standard deviations of Binomial(200, p).
        self.assertLess(abs(follower - 0.3 * n), 4 * math.sqrt(n * 0.3 * 0.7))
        self.assertLess(abs(leader - 0.2 * n), 4 * math.sqrt(n * 0.2 * 0.8))


class Writer(unittest.TestCase):
    def test_round_trip(self):
        from campaign import scenario_toml
        doc = {"scenario": {"name": 'a "quoted" name\n', "description": "ü"},
               "run": {"duration_s": 120.0, "seed": 2**62, "algorithm": "dfrpsr"},
               "swarm": {"agents": 5, "start": [59.5, -0.0], "heading_deg": 1e-07},
               "x": {"flag": True, "t": {"a": 1}},
               "obstacle": [{"name": "b", "vertices": [[1.0, 2.0], [3.5, 2.0], [3.5, 9.0]]}]}
        text = scenario_toml.write(doc, ["header"], {("swarm", "agents"): "note"})
        self.assertEqual(tomllib.loads(text), doc)
        self.assertIn("agents = 5  # note", text)
        self.assertIsInstance(tomllib.loads(text)["run"]["duration_s"], float)


def polygon_min_distance_bruteforce(p, q, samples=100):
    """Independent of the generator: dense points on every edge, closest pair."""
    def pts(poly):
        out = []
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            for k in range(samples):
                t = k / samples
                out.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
        return out
    pp, qq = pts(p), pts(q)
    import numpy as np
    a, b = np.array(pp), np.array(qq)
    d = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(-1))
    return float(d.min())


class Generator(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="campaign-unit-")

    def test_defaults_rebuild_the_paper(self):
        """The generator's defaults are the paper's scene: the same blocks and destination as
        scenarios/paper.toml (block reach and run-out given, as paper.toml rounds them)."""
        from campaign import spec, plan
        p = write(self.tmp, "c.toml", campaign_text(
            '[geometry]\nblock_reach_m = 35.0\nrun_out_m = 164.0\n', scenes=1))
        sc = plan.build_scene(spec.load(p), 0)
        got = tomllib.loads(sc.texts[sc.runs[0].id])
        with open(paper_path(), "rb") as f:
            want = tomllib.load(f)
        self.assertEqual(got["mission"]["route"], want["mission"]["route"])
        self.assertEqual([o["vertices"] for o in got["obstacle"]],
                         [o["vertices"] for o in want["obstacle"]])
        self.assertEqual([o["name"] for o in got["obstacle"]],
                         [o["name"] for o in want["obstacle"]])
        for t in ("swarm", "vehicle", "sensor", "dfrpsr", "safety", "bus", "localization"):
            self.assertEqual(got[t], want[t], t)
        # And the two-gap variant: scenarios/two_gaps.toml.
        p = write(self.tmp, "c2.toml", campaign_text(
            '[geometry]\nblock_reach_m = 35.0\nrun_out_m = 150.0\nsecond_gap = true\n', scenes=1))
        sc = plan.build_scene(spec.load(p), 0)
        got = tomllib.loads(sc.texts[sc.runs[0].id])
        with open(os.path.join(ROOT, "scenarios", "two_gaps.toml"), "rb") as f:
            want = tomllib.load(f)
        self.assertEqual([o["vertices"] for o in got["obstacle"]],
                         [o["vertices"] for o in want["obstacle"]])
        self.assertEqual(got["mission"]["route"], want["mission"]["route"])

    def test_generated_scenes_have_the_sampled_geometry(self):
        """Measured on the written files, by brute force: the gap's width, the gap centre's
        side and offset, blocks reaching beyond the V, destination beyond the blocks, the
        starting V clear of them and the leader out of sensor range."""
        from campaign import spec, plan, geometry
        p = write(self.tmp, "c.toml", campaign_text(
            '[geometry]\ngap_width_m = { uniform = [2.0, 12.0], step = 0.1 }\n'
            'gap_offset_m = { uniform = [0.0, 12.0], step = 0.1 }\n'
            'gap_side = { choice = ["left", "right"] }\n'
            'approach_deg = { uniform = [-30.0, 30.0] }\n'
            'depth_m = { uniform = [3.0, 30.0] }\n'
            'gap_distance_m = { uniform = [30.0, 80.0] }\n'
            'second_gap = { bernoulli = 0.5 }\n'
            'second_gap_distance_m = { uniform = [30.0, 90.0] }\n'
            'heading_deg = { uniform = [-180.0, 180.0] }\n'
            '[vary.swarm]\nagents = { int_uniform = [2, 64] }\n'
            'spacing_m = { uniform = [8.0, 20.0] }\nv_angle_deg = { uniform = [20.0, 60.0] }\n',
            scenes=60))
        c = spec.load(p)
        built = 0
        for i in range(60):
            try:
                sc = plan.build_scene(c, i)
            except geometry.GeometryError:
                continue
            built += 1
            prm = sc.params
            doc = tomllib.loads(sc.texts[sc.runs[0].id])
            sw = doc["swarm"]
            h = math.radians(sw["heading_deg"])
            x0, y0 = sw["start"]

            def local(pt):  # world -> route frame (x along the route, y left)
                dx, dy = pt[0] - x0, pt[1] - y0
                return (math.cos(h) * dx + math.sin(h) * dy, -math.sin(h) * dx + math.cos(h) * dy)

            obs = [[local(v) for v in o["vertices"]] for o in doc["obstacle"]]
            self.assertEqual(len(obs), 4 if prm["geometry.second_gap"] else 2)
            w = polygon_min_distance_bruteforce(obs[0], obs[1])
            self.assertAlmostEqual(w, prm["geometry.gap_width_m"], delta=0.02, msg=f"scene {i}")
            # The gap's centre: midway between the midpoints of the facing edges.
            mids = []
            for me, other in ((obs[0], obs[1]), (obs[1], obs[0])):
                edges = [(me[j], me[(j + 1) % 4]) for j in range(4)]
                # The facing edge is the one whose midpoint is nearest the other block (the
                # end edges share a corner with it, so their nearest points tie).
                a, b = min(edges, key=lambda e: geometry_free_distance(
                    [((e[0][0] + e[1][0]) / 2, (e[0][1] + e[1][1]) / 2)], other)[0])
                mids.append(((a[0] + b[0]) / 2, (a[1] + b[1]) / 2))
            cx, cy = (mids[0][0] + mids[1][0]) / 2, (mids[0][1] + mids[1][1]) / 2
            sign = 1 if prm["geometry.gap_side"] == "left" else -1
            self.assertAlmostEqual(cy, sign * prm["geometry.gap_offset_m"], delta=1e-6)
            self.assertAlmostEqual(cx, prm["geometry.gap_distance_m"] + prm["geometry.depth_m"] / 2,
                                   delta=1e-6)
            self.assertGreater(sum(v[1] for v in obs[0]), sum(v[1] for v in obs[1]),
                               "the first block is the left one")
            dest = local(doc["mission"]["route"][0])
            self.assertAlmostEqual(dest[1], 0.0, delta=1e-5)
            for o in obs:
                for v in o:
                    self.assertLessEqual(v[0], dest[0] - 164.0 + 1e-5, "destination beyond")
            # Blocks reach beyond the V's half-width on both sides (head-on component).
            n, s, a = sw["agents"], sw["spacing_m"], math.radians(sw["v_angle_deg"])
            half = (n // 2) * s * math.sin(a)
            reach_l = max(v[1] for v in obs[0])
            reach_r = -min(v[1] for v in obs[1])
            ca = math.cos(math.radians(prm["geometry.approach_deg"]))
            self.assertGreater(reach_l, (half + 10.0) * ca - 1e-6)
            self.assertGreater(reach_r, (half + 10.0) * ca - 1e-6)
            # The starting V: clear of the blocks; the leader out of sensor range.
            pts = []
            for k in range(1, n + 1):
                rank = k // 2
                side = 1 if k % 2 == 0 else -1
                pts.append((-rank * s * math.cos(a), side * rank * s * math.sin(a)))
            for o in obs:
                d = geometry_free_distance(pts, o)
                self.assertGreater(min(d), doc["safety"]["clearance_m"], f"scene {i}")
                self.assertGreater(d[0], doc["sensor"]["range_m"], f"scene {i}: the leader")
        self.assertGreaterEqual(built, 50, "the generator builds nearly every scene of these ranges")

    def test_reproducible(self):
        from campaign import spec, plan
        p = write(self.tmp, "c.toml", campaign_text(
            '[geometry]\ngap_width_m = { uniform = [3.0, 12.0] }\n'
            '[vary.swarm]\nagents = { int_uniform = [2, 16] }\n', scenes=5))
        a = [plan.build_scene(spec.load(p), i).texts for i in range(5)]
        b = [plan.build_scene(spec.load(p), i).texts for i in reversed(range(5))][::-1]
        self.assertEqual(a, b)


def geometry_free_distance(pts, poly, samples=2000):
    """Distances of points PTS to a polygon without the generator's code: its edges sampled
    densely (every point here lies outside the polygons, which the simulator checks itself)."""
    import numpy as np
    t = np.linspace(0.0, 1.0, samples + 1)
    edge = np.concatenate([np.stack([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])], 1)
                           for a, b in zip(poly, poly[1:] + poly[:1])])
    p = np.asarray(pts, dtype=float).reshape(-1, 2)
    d = np.sqrt(((p[:, None, :] - edge[None, :, :]) ** 2).sum(-1)).min(1)
    return [float(x) for x in d]


class Statistics(unittest.TestCase):
    def test_wilson_against_published_values(self):
        """Newcombe (1998), Statistics in Medicine 17:857-872, Table II, method 3 (Wilson
        score without continuity correction)."""
        from campaign.stats import wilson
        for k, n, lo, hi in [(81, 263, 0.2553, 0.3662), (15, 148, 0.0624, 0.1605),
                             (0, 20, 0.0, 0.1611), (1, 29, 0.0061, 0.1718)]:
            a, b = wilson(k, n)
            self.assertAlmostEqual(a, lo, places=4, msg=f"{k}/{n}")
            self.assertAlmostEqual(b, hi, places=4, msg=f"{k}/{n}")

    def test_wilson_against_scipy(self):
        from campaign.stats import wilson
        from scipy.stats import binomtest
        for n in (1, 2, 5, 10, 37, 100, 1000, 5000):
            for k in sorted({0, 1, n // 3, n // 2, n - 1, n}):
                if not 0 <= k <= n:
                    continue
                ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
                a, b = wilson(k, n)
                self.assertAlmostEqual(a, ci.low, places=12, msg=f"{k}/{n}")
                self.assertAlmostEqual(b, ci.high, places=12, msg=f"{k}/{n}")

    def test_mcnemar_against_scipy(self):
        from campaign.stats import mcnemar_exact
        from scipy.stats import binomtest
        for b, c in [(0, 0), (0, 5), (3, 9), (10, 10), (1, 30), (25, 12), (100, 71)]:
            want = 1.0 if b + c == 0 else binomtest(b, b + c, 0.5).pvalue
            self.assertAlmostEqual(mcnemar_exact(b, c), want, places=12, msg=f"{b},{c}")

    def test_quantiles_against_numpy(self):
        import numpy as np
        from campaign.stats import quantile
        rng = np.random.default_rng(1)
        for n in (1, 2, 7, 100):
            v = list(rng.normal(size=n))
            for q in (0.0, 0.1, 0.5, 0.9, 1.0):
                self.assertAlmostEqual(quantile(v, q), float(np.percentile(v, 100 * q)), places=12)

    def test_edge_bins(self):
        from campaign.stats import edge_bins
        g = edge_bins([2, 5, 9, 17, 33, 64], ints=True)
        self.assertEqual([label for label, _ in g], ["2..4", "5..8", "9..16", "17..32", "33..64"])
        for v in range(2, 65):
            self.assertEqual(sum(1 for _, t in g if t(v)), 1, v)
        g = edge_bins([3.0, 6.0, 12.0], ints=False)
        self.assertEqual([label for label, _ in g], ["[3, 6)", "[6, 12]"])
        self.assertEqual([t(6.0) for _, t in g], [False, True])

    def test_bins_cover_every_value_once(self):
        from campaign.stats import bins
        import random
        r = random.Random(4)
        for values in ([r.randint(2, 64) for _ in range(300)], [r.uniform(3, 12) for _ in range(300)],
                       ["left", "right", "left"], [True, False, True], [5] * 10):
            groups = bins(values)
            for v in values:
                self.assertEqual(sum(1 for _, t in groups if t(v)), 1, f"{v} in {groups}")


class Analysis(unittest.TestCase):
    """report.analyse() on fabricated records with known outcomes."""

    def fabricate(self):
        import random
        from campaign import simulator
        r = random.Random(9)
        runs, recs = [], {}
        truth = []
        for scene in range(60):
            width = round(r.uniform(3, 12), 1)
            agents = r.randint(2, 16)
            for alg in ("dfrpsr", "sense_avoid"):
                rid = f"s{scene:05d}-r0-{alg}"
                runs.append({"id": rid, "scene": scene, "replicate": 0, "algorithm": alg,
                             "scenario": f"scenarios/{rid}.toml", "digest": "d", "duration_s": 200.0,
                             "params": {"geometry.gap_width_m": width, "swarm.agents": agents}})
                regained = width > (5 if alg == "dfrpsr" else 7)
                sep_ok = agents < 14 or alg == "dfrpsr"
                status = simulator.COMPLETED
                if scene == 13 and alg == "dfrpsr":
                    status = simulator.CRASHED
                m = {k: None for k in simulator.FIELDS}
                m.update({"regained": regained, "destination": True, "passed": True,
                          "bounds_ok": sep_ok, "separation_violation_ticks": 0 if sep_ok else 4,
                          "clearance_violation_ticks": 0, "min_separation_m": 4.0 if sep_ok else 2.5,
                          "min_clearance_m": 2.0, "reformation_after_exit_s": 10.0 + width,
                          "min_separation_phase": "obstacles" if scene % 2 else "after"})
                recs[rid] = {"run": rid, "status": status, "exit_code": 0 if status == "completed"
                             else 4, "message": "" if status == "completed" else "boom",
                             "metrics": m if status == simulator.COMPLETED else None,
                             "scenario_digest": "d", "sim_digest": "x", "frames_digest": "f",
                             "execution": {"cpu_s": 1.0, "wall_s": 1.0}}
                truth.append((scene, alg, width, agents, status == simulator.COMPLETED and
                              regained and sep_ok, regained, sep_ok, status))
        plan = {"runs": runs, "varied": ["geometry.gap_width_m", "swarm.agents"],
                "parameters": {"geometry.gap_width_m": "u", "swarm.agents": "i"},
                "campaign": {"name": "fab", "file": "tests/x.toml", "digest": "0" * 64,
                             "seed": 1, "scenes": 60, "scenes_planned": 60, "replicates": 1,
                             "base": "scenarios/paper.toml", "generator": "gap"},
                "software": {"commit": "abc", "dirty": False, "simulator": "sim",
                             "simulator_digest": "x"}, "skipped": []}
        return plan, recs, truth

    def test_rates_pairs_classes_and_failure_list(self):
        from campaign import report
        from scipy.stats import binomtest
        plan, recs, truth = self.fabricate()
        s = report.analyse(plan, recs)
        for alg in ("dfrpsr", "sense_avoid"):
            rows = [t for t in truth if t[1] == alg]
            k = sum(t[4] for t in rows)
            r = s["rates"][alg]["success"]
            self.assertEqual((r["k"], r["n"]), (k, len(rows)))
            ci = binomtest(k, len(rows)).proportion_ci(method="wilson")
            self.assertAlmostEqual(r["lo"], ci.low, places=12)
            self.assertAlmostEqual(r["hi"], ci.high, places=12)
            kr = sum(t[5] and t[7] == "completed" for t in rows)
            self.assertEqual(s["rates"][alg]["regained"]["k"], kr)
        # Paired: discordant counts by hand, p by scipy.
        by = {}
        for t in truth:
            by.setdefault(t[0], {})[t[1]] = t[4]
        b = sum(v["dfrpsr"] and not v["sense_avoid"] for v in by.values())
        c = sum(v["sense_avoid"] and not v["dfrpsr"] for v in by.values())
        pc = s["paired"]["criteria"]["success"]
        self.assertEqual((pc["only_dfrpsr"], pc["only_sense_avoid"]), (b, c))
        self.assertAlmostEqual(pc["mcnemar_p"], binomtest(b, b + c, 0.5).pvalue, places=12)
        # Classes: the crash, separation for big sense & avoid swarms, not_regained.
        self.assertEqual(s["classes"]["dfrpsr"]["primary"]["crashed"]["k"], 1)
        sep = sum(1 for t in truth if t[1] == "sense_avoid" and not t[6])
        self.assertEqual(s["classes"]["sense_avoid"]["primary"]["separation"]["k"], sep)
        odd = sum(1 for t in truth if t[1] == "sense_avoid" and not t[6] and t[0] % 2)
        self.assertEqual(s["classes"]["sense_avoid"]["phases"]["separation"],
                         {k: v for k, v in (("after", sep - odd), ("obstacles", odd)) if v})
        # Every failure is listed, with its reproduce command in the report.
        failed = {f"s{t[0]:05d}-r0-{t[1]}" for t in truth if not t[4]}
        self.assertEqual({f["run"] for f in s["failures"]}, failed)
        md = report.document(s, plan, []).markdown()
        for rid in failed:
            self.assertIn(f"`tools/swarm_campaign.py rerun tests/x.toml {rid}`", md)
        # Breakdown: the gap-width bins' counts add up, and narrow gaps fail.
        rows = s["breakdown"]["geometry.gap_width_m"]
        self.assertEqual(sum(r["sense_avoid"]["n"] for r in rows), 60)
        self.assertLess(rows[0]["sense_avoid"]["rate"], rows[-1]["sense_avoid"]["rate"])

    def test_runs_where_every_agent_crashes_are_counted_apart(self):
        """no_survivor() against a by-hand walk over every agent, and the survivable rate."""
        import itertools
        from campaign import report
        kinds = [("crash", 1), ("crash", 2), ("crash", [1, 3]), ("crash", "all"),
                 ("frame_loss", "all"), ("crash", [2, 3])]
        combos = [c for k in range(3) for c in itertools.product(range(len(kinds)), repeat=k)]
        for n in (1, 2, 3):
            for combo in combos:
                params, crashed = {"swarm.agents": n}, set()
                for i, c in enumerate(combo):
                    kind, nodes = kinds[c]
                    present = (c + i) % 3 != 0
                    params.update({f"fault[{i}].kind": kind, f"fault[{i}].nodes": nodes,
                                   f"fault[{i}].present": present})
                    if kind == "crash" and present:
                        crashed |= set(range(1, n + 1)) if nodes == "all" else \
                            set(nodes if isinstance(nodes, list) else [nodes])
                want = all(a in crashed for a in range(1, n + 1))
                self.assertEqual(report.no_survivor(params), want, (n, combo, params))
        self.assertFalse(report.no_survivor({"fault[0].kind": "crash", "fault[0].nodes": 1}))
        plan, recs, truth = self.fabricate()
        for r in plan["runs"]:
            if r["scene"] < 3:
                r["params"].update({"swarm.agents": 1, "fault[0].kind": "crash",
                                    "fault[0].nodes": 1, "fault[0].present": True})
        s = report.analyse(plan, recs)
        for alg in ("dfrpsr", "sense_avoid"):
            rows = [t for t in truth if t[1] == alg and t[0] >= 3]
            sv = s["survivable"][alg]
            self.assertEqual(sv["no_survivor"], 3)
            self.assertEqual((sv["success"]["k"], sv["success"]["n"]),
                             (sum(t[4] for t in rows), len(rows)))
        md = report.document(s, plan, []).markdown()
        self.assertIn("every agent crashes", md)

    def test_a_simulator_that_cannot_start_is_a_crashed_run(self):
        """A binary that is gone or being relinked (a build during a campaign) fails its run,
        recorded with the reason, instead of ending the tool with a traceback."""
        from campaign import simulator
        with tempfile.TemporaryDirectory() as d:
            not_executable = write(d, "swarm_sim", "not a program\n")
            os.chmod(not_executable, 0o644)
            for sim in (not_executable, os.path.join(d, "missing")):
                r = simulator.run(sim, d, "s.toml", "out", 10.0, 0.0)
                self.assertEqual(r["status"], simulator.CRASHED)
                self.assertIn("cannot start", r["message"])

    def test_flags_and_extract_from_metrics(self):
        """simulator.extract on a metrics.json as swarm_sim writes it, and the flags."""
        from campaign import simulator, results
        m = {"simulated_s": 170.0, "step_ms": 20,
             "mission": {"formation_regained": False, "destination_t_s": None,
                         "gap_exit_t_s": 54.0, "gap_entry_t_s": 32.0, "time_through_gap_s": 22.0,
                         "reformation_t_s": None, "reformation_after_exit_s": None,
                         "agents": [{"id": 1, "extra_path_m": 0.0}, {"id": 2, "extra_path_m": 4.0},
                                    {"id": 3, "extra_path_m": 8.0}]},
             "safety": {"min_separation_m": 2.9, "separation_bound_m": 3.0,
                        "separation_violation_ticks": 3, "min_clearance_m": -0.5,
                        "clearance_bound_m": 1.0, "clearance_violation_ticks": 9},
             "formation": {"final_slot_error_max_m": 12.5},
             "bus": {"frames": 10, "load": 0.1, "tx_dropped": 0, "rx_dropped": 2},
             "agent_diagnostics": [{"rx_rejected": {"crc": 2}, "tx_refused": 1, "overruns": 0,
                                    "leader_lost_steps": 5}, {"rx_rejected": {}, "tx_refused": 0,
                                                              "overruns": 0, "leader_lost_steps": 0}]}
        m["safety"].update({"min_separation_pair": [2, 3], "min_separation_t_s": 40.0,
                            "min_clearance_t_s": 60.0, "min_clearance_agent": 3})
        x = simulator.extract(m)
        self.assertEqual((x["min_separation_pair"], x["min_separation_phase"],
                          x["min_clearance_phase"]), ("2-3", "obstacles", "after"))
        self.assertEqual(x["extra_path_mean_m"], 6.0)
        self.assertEqual(x["extra_path_max_m"], 8.0)
        self.assertEqual((x["rx_rejected"], x["tx_refused"], x["leader_lost_steps"]), (2, 1, 5))
        self.assertEqual(x["bus_dropped"], 2)
        self.assertFalse(x["bounds_ok"])
        rec = {"status": simulator.COMPLETED, "metrics": x}
        self.assertEqual(results.flags(rec), ["collision", "separation", "no_destination",
                                              "not_regained"])
        # Complete only when simulated to the end and not marked otherwise.
        self.assertTrue(simulator._complete(m, 170.0))
        self.assertFalse(simulator._complete(m, 171.0))
        self.assertFalse(simulator._complete(dict(m, run={"end": "interrupted"}), 170.0))
        self.assertTrue(simulator._complete(dict(m, run={"end": "complete"}), 170.0))
        # Missing keys read as None, never raise (swarm_sim's outputs are changing).
        y = simulator.extract({})
        self.assertIsNone(y["min_separation_m"])
        self.assertFalse(y["regained"])

    def test_resume_rules(self):
        from campaign import results, simulator
        run = {"id": "s1", "digest": "d1"}
        done = {"status": simulator.COMPLETED, "scenario_digest": "d1", "sim_digest": "S"}
        self.assertTrue(results.is_done(done, run, "S"))
        self.assertFalse(results.is_done(done, run, "T"), "another simulator: stale")
        self.assertTrue(results.is_done(done, run, "T", keep_stale=True))
        self.assertFalse(results.is_done(dict(done, scenario_digest="d2"), run, "S"))
        for st in (simulator.TIMEOUT, simulator.INTERRUPTED, simulator.OUTPUT_ERROR,
                   simulator.INCOMPLETE):
            self.assertFalse(results.is_done(dict(done, status=st), run, "S"), st)
        self.assertTrue(results.is_done(dict(done, status=simulator.CRASHED), run, "S"))


class Docs(unittest.TestCase):
    def test_reference_tables_match_the_code(self):
        """docs/CAMPAIGN.md's generated tables (geometry keys, flags, result columns) are the
        code's: `tools/swarm_campaign.py docs` rewrites them."""
        from campaign import report
        with open(os.path.join(ROOT, "docs", "CAMPAIGN.md"), encoding="utf-8") as f:
            text = f.read()
        self.assertEqual(report.replace_tables(text), text,
                         "docs/CAMPAIGN.md is stale: run tools/swarm_campaign.py docs")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    a, rest = ap.parse_known_args()
    ROOT = os.path.abspath(a.root)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)

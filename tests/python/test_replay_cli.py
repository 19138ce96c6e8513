"""`swingspin replay`'s exports, plot, checks and browser view, end to end.

Run by ctest with Debian's python3 (tests/python/CMakeLists.txt):
SWINGSPIN_BIN names the program, SWINGSPIN_TEST_DATA this folder's data/.
The references in data/ were written by hand: hand.csv holds four poses
whose angles are known without the program (hanging; abduction 90;
elevation 45 in the plane 0 with 30 of internal rotation; forward flexion
90, which ISB's sequence reads as plane 90, axial -90), hand.sto and
hand.mot what OpenSense and OpenSim should be given for them.
"""

import json
import os
import re
import select
import signal
import subprocess
import tempfile
import unittest
import urllib.request
import xml.etree.ElementTree as ET

BIN = os.environ["SWINGSPIN_BIN"]
DATA = os.environ["SWINGSPIN_TEST_DATA"]
SVG = "{http://www.w3.org/2000/svg}"


def data(name):
    return os.path.join(DATA, name)


def run(*args, check=True):
    p = subprocess.run([BIN, *args], capture_output=True, text=True, timeout=120)
    if check and p.returncode != 0:
        raise AssertionError(f"{args} exited {p.returncode}: {p.stderr}")
    return p


def replay_json(path):
    out = run("replay", path, "--speed", "0", "--json").stdout
    return [json.loads(line) for line in out.splitlines() if line.strip()]


def split_header(text):
    lines = text.splitlines()
    end = lines.index("endheader")
    return lines[:end], lines[end + 1], [l.split("\t") for l in lines[end + 2:] if l]


class Exports(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.tmp.cleanup()

    def out(self, name):
        return os.path.join(self.tmp.name, name)

    def test_sto_is_the_hand_made_opensense_file(self):
        run("replay", data("hand.csv"), "--export-sto", self.out("o.sto"))
        with open(self.out("o.sto")) as f:
            header, columns, rows = split_header(f.read())
        with open(data("hand.sto")) as f:
            ref_header, ref_columns, ref_rows = split_header(f.read())
        self.assertEqual(header, ref_header)
        self.assertEqual(columns, ref_columns)
        self.assertEqual(len(rows), len(ref_rows))
        for row, ref in zip(rows, ref_rows):
            self.assertAlmostEqual(float(row[0]), float(ref[0]), places=12)
            q = [float(v) for v in row[1].split(",")]
            q_ref = [float(v) for v in ref[1].split(",")]
            self.assertEqual(len(q), 4)
            for a, b in zip(q, q_ref):
                self.assertAlmostEqual(a, b, places=12)

    def test_mot_holds_the_hand_computed_angles(self):
        run("replay", data("hand.csv"), "--export-mot", self.out("a.mot"))
        with open(self.out("a.mot")) as f:
            header, columns, rows = split_header(f.read())
        with open(data("hand.mot")) as f:
            ref_header, ref_columns, ref_rows = split_header(f.read())
        # Every line of the reference's header, in its order (a description
        # line may come between them, as the format allows).
        it = iter(header)
        for line in ref_header:
            self.assertIn(line, it, f"header line {line!r} missing or out of order")
        self.assertEqual(header[0], ref_header[0])  # the name comes first
        self.assertEqual(columns, ref_columns)
        self.assertEqual(len(rows), len(ref_rows))
        for row, ref in zip(rows, ref_rows):
            for a, b in zip(row, ref):
                self.assertAlmostEqual(float(a), float(b), delta=1e-3)

    def test_an_export_into_a_missing_folder_fails_naming_it(self):
        p = run("replay", data("hand.csv"), "--export-sto", self.out("no/such.sto"), check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("no/such.sto", p.stderr)


class Plot(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.samples = replay_json(data("hand.csv"))
        self.svg = os.path.join(self.tmp.name, "p.svg")
        run("replay", data("hand.csv"), "--plot", self.svg)
        self.root = ET.parse(self.svg).getroot()  # raises unless well-formed

    def tearDown(self):
        self.tmp.cleanup()

    def panel(self, id_):
        for g in self.root.iter(SVG + "g"):
            if g.get("id") == id_:
                return g
        self.fail(f"no panel {id_}")

    @staticmethod
    def points(path):
        tokens = path.get("d").replace("M", " ").replace("L", " ").split()
        return [(float(tokens[i]), float(tokens[i + 1])) for i in range(0, len(tokens), 2)]

    def check_time_panel(self, id_, series):
        g = self.panel(id_)
        area = g.find(SVG + "rect")
        left, top = float(area.get("x")), float(area.get("y"))
        right, bottom = left + float(area.get("width")), top + float(area.get("height"))
        yt = [(float(l.get("data-value")), float(l.get("y1")))
              for l in g.iter(SVG + "line") if l.get("class") == "ytick"]
        xt = [(float(l.get("data-value")), float(l.get("x1")))
              for l in g.iter(SVG + "line") if l.get("class") == "xtick"]
        self.assertGreaterEqual(len(yt), 2)
        self.assertGreaterEqual(len(xt), 2)
        # Labels: the axes are named.
        texts = [t.text for t in g.iter(SVG + "text")]
        self.assertIn("time (s)", texts)
        self.assertIn("angle (deg)", texts)
        (v0, y0), (v1, y1) = yt[0], yt[-1]
        (t0, x0), (t1, x1) = xt[0], xt[-1]
        paths = {p.get("data-name"): p for p in g.iter(SVG + "path")}
        for name, pick in series.items():
            values = [pick(s) for s in self.samples]
            times = [s["t_s"] for s in self.samples]
            # The axes cover the data.
            self.assertLessEqual(v0, min(values))
            self.assertGreaterEqual(v1, max(values))
            self.assertLessEqual(t0, min(times))
            self.assertGreaterEqual(t1, max(times))
            pts = self.points(paths[name])
            self.assertEqual(len(pts), len(values), name)
            for (x, y), v, t in zip(pts, values, times):
                self.assertTrue(left - 1e-6 <= x <= right + 1e-6 and top - 1e-6 <= y <= bottom + 1e-6)
                # Read back through the tick marks: the point is at the value.
                self.assertAlmostEqual(v0 + (y - y0) / (y1 - y0) * (v1 - v0), v, delta=0.05)
                self.assertAlmostEqual(t0 + (x - x0) / (x1 - x0) * (t1 - t0), t, delta=0.01)

    def test_isb_angles_against_time(self):
        self.check_time_panel("isb-angles", {
            "plane_deg": lambda s: s["isb"]["plane_deg"],
            "elevation_deg": lambda s: s["isb"]["elevation_deg"],
            "axial_deg": lambda s: s["isb"]["axial_deg"],
        })

    def test_swing_and_spin_against_time(self):
        self.check_time_panel("swing-spin", {
            "swing_deg": lambda s: s["swing_spin"]["swing_deg"],
            "spin_deg": lambda s: s["swing_spin"]["spin_deg"],
        })

    def test_the_elbow_on_the_globe(self):
        import math
        g = self.panel("globe")
        cx, cy, radius = (float(g.get(k)) for k in ("data-cx", "data-cy", "data-radius"))
        rings = sorted(float(c.get("data-value")) for c in g.iter(SVG + "circle"))
        self.assertEqual(rings[-1], 180.0)
        pts = self.points(next(p for p in g.iter(SVG + "path") if p.get("data-name") == "elbow"))
        self.assertEqual(len(pts), len(self.samples))
        for (x, y), s in zip(pts, self.samples):
            elevation = math.hypot(x - cx, y - cy) / radius * 180.0
            self.assertAlmostEqual(elevation, s["isb"]["elevation_deg"], delta=0.05)
            if elevation > 1.0:
                plane = math.degrees(math.atan2(cy - y, x - cx))
                self.assertAlmostEqual(plane, s["isb"]["plane_deg"], delta=0.05)


class Checks(unittest.TestCase):
    def test_a_clean_recording_has_no_warning(self):
        p = run("replay", data("hand.csv"), "--speed", "0", "--json", "--strict")
        self.assertNotIn("warning", p.stderr)
        self.assertEqual(len(p.stdout.splitlines()), 4)

    def test_time_going_backwards_and_edited_angles_are_named_by_line(self):
        p = run("replay", data("defects.csv"), "--speed", "0", "--json")
        self.assertIn("defects.csv:13: the time goes backwards: t_s 0.25 after 0.5", p.stderr)
        self.assertIn("defects.csv:14: the recorded angles disagree", p.stderr)
        self.assertIn("elevation_deg 80.000 where the recomputed readout gives 90.000", p.stderr)
        self.assertEqual(p.stderr.count("warning:"), 2, p.stderr)
        self.assertEqual(len(p.stdout.splitlines()), 4)  # it still plays

    def test_strict_refuses_them(self):
        p = run("replay", data("defects.csv"), "--speed", "0", "--json", "--strict", check=False)
        self.assertEqual(p.returncode, 3, p.stderr)
        self.assertEqual(p.stdout, "")
        self.assertIn("--strict", p.stderr)


class WebView(unittest.TestCase):
    """--web waits for a page, and serves the last pose after the end."""

    def readline(self, stream, want):
        seen = []
        for line in iter(stream.readline, ""):
            seen.append(line)
            if want in line:
                return line
        self.fail(f"the replay ended without saying {want!r}: {''.join(seen)}")

    @staticmethod
    def first_event(url):
        with urllib.request.urlopen(url + "events", timeout=30) as r:
            for raw in r:
                line = raw.decode()
                if line.startswith("data:"):
                    return json.loads(line[5:])
        raise AssertionError("the event stream ended without a sample")

    def test_waits_for_a_page_then_keeps_the_last_pose(self):
        p = subprocess.Popen([BIN, "replay", data("hand.csv"), "--speed", "0", "--json", "--web",
                              "--web-port", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
        try:
            line = self.readline(p.stderr, "waiting for a page at ")
            url = re.search(r"at (http://[0-9.]+:[0-9]+)", line).group(1) + "/"
            with urllib.request.urlopen(url + "status", timeout=30) as r:
                status = json.loads(r.read())
            # Waiting: nothing published, nothing played.
            self.assertEqual(status["published"], 0)
            ready, _, _ = select.select([p.stdout], [], [], 0)
            self.assertEqual(ready, [])
            first = self.first_event(url)  # a page: the replay starts
            self.assertIn("t_s", first)
            self.readline(p.stderr, "keeps showing its last pose")
            self.assertIsNone(p.poll())  # still serving after the end
            last = self.first_event(url)  # a page opened now sees the last pose
            self.assertEqual(last["t_s"], 1.5)
            self.assertAlmostEqual(last["isb"]["elevation_deg"], 90.0, places=6)
            p.send_signal(signal.SIGINT)
            out, _ = p.communicate(timeout=60)
            self.assertEqual(p.returncode, 0)
            self.assertEqual(json.loads(out.splitlines()[-1])["t_s"], 1.5)
        finally:
            if p.poll() is None:
                p.kill()
                p.communicate()

    def test_web_start_now_does_not_wait(self):
        p = subprocess.Popen([BIN, "replay", data("hand.csv"), "--speed", "0", "--json", "--web",
                              "--web-port", "0", "--web-start-now"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
        try:
            self.readline(p.stderr, "keeps showing its last pose")
            p.send_signal(signal.SIGINT)
            out, err = p.communicate(timeout=60)
            self.assertEqual(p.returncode, 0)
            self.assertNotIn("waiting for a page", err)
            self.assertEqual(len(out.splitlines()), 4)
        finally:
            if p.poll() is None:
                p.kill()
                p.communicate()


if __name__ == "__main__":
    unittest.main()

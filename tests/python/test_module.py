"""The Python module `swingspin` (apps/python).

Checked against the command line on the same inputs (`swingspin frames`
on the essay's examples, `swingspin replay --json` on recordings), and
against rotations worked by hand with plain 3 x 3 matrices (no SciPy, no
numpy linear algebra: lists and math).
Run by ctest with Debian's python3 and PYTHONPATH=build/python.
"""

import json
import math
import os
import subprocess
import tempfile
import unittest

import numpy as np

import swingspin

BIN = os.environ["SWINGSPIN_BIN"]
DATA = os.environ["SWINGSPIN_TEST_DATA"]
SOURCE = os.environ["SWINGSPIN_SOURCE_DIR"]


def cli(*args, stdin=None):
    p = subprocess.run([BIN, *args], input=stdin, capture_output=True, text=True, timeout=300)
    return p


# --- hand-made rotation matrices (the reference) -----------------------------

def rx(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [[1, 0, 0], [0, c, -s], [0, s, c]]


def ry(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]]


def rz(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def apply(m, v):
    return [sum(m[i][k] * v[k] for k in range(3)) for i in range(3)]


class HandRotations(unittest.TestCase):
    def assertMatrix(self, got, want, places=12):
        for i in range(3):
            for j in range(3):
                self.assertAlmostEqual(float(got[i][j]), want[i][j], places=places)

    def test_axis_angle_is_the_right_handed_matrix(self):
        for axis, hand in (((1, 0, 0), rx), ((0, 1, 0), ry), ((0, 0, 1), rz)):
            for deg in (30.0, 90.0, -120.0, 180.0):
                r = swingspin.Rotation.from_axis_angle(axis, deg)
                self.assertMatrix(r.matrix(), hand(deg))

    def test_composition_is_matrix_product(self):
        a = swingspin.Rotation.from_axis_angle([0, 0, 1], 90)
        b = swingspin.Rotation.from_axis_angle([1, 0, 0], 90)
        self.assertMatrix((a * b).matrix(), mul(rz(90), rx(90)))
        v = [1.0, 2.0, 3.0]
        got = (a * b) * np.array(v)
        want = apply(mul(rz(90), rx(90)), v)
        for g, w in zip(got, want):
            self.assertAlmostEqual(g, w, places=12)
        # i, j, k: Z by 90 carries x onto y.
        self.assertTrue(np.allclose(a.apply([1, 0, 0]), [0, 1, 0], atol=1e-15))

    def test_isb_angles_of_hand_built_poses(self):
        # q_thorax_humerus = Ry(plane) Rx(-elevation) Ry(axial)  (ISB Y-X'-Y'')
        cases = [(30.0, 60.0, 20.0), (-45.0, 100.0, -70.0), (120.0, 30.0, 10.0)]
        for plane, elev, axial in cases:
            m = mul(mul(ry(plane), rx(-elev)), ry(axial))
            r = swingspin.Rotation.from_matrix(m)
            got = r.isb()
            for g, w in zip(got, (plane, elev, axial)):
                self.assertAlmostEqual(g, w, places=9)
            self.assertMatrix(swingspin.Rotation.from_isb(plane, elev, axial).matrix(), m)
        # The arrays give the same, row by row.
        qs = np.array([swingspin.Rotation.from_matrix(mul(mul(ry(p), rx(-e)), ry(a))).wxyz
                       for p, e, a in cases])
        self.assertTrue(np.allclose(swingspin.isb_angles(qs), np.array(cases), atol=1e-9))
        back = swingspin.rotations_from_isb(np.array(cases))
        self.assertTrue(np.allclose(np.abs(np.sum(back * qs, axis=1)), 1.0, atol=1e-12))

    def test_abduction_is_a_swing_and_flexion_reads_plane_90_axial_minus_90(self):
        # Elbow out to the right (Z): about thorax X by -90.
        abd = swingspin.Rotation.from_matrix(rx(-90))
        flex = swingspin.Rotation.from_matrix(rz(90))
        r = swingspin.readout(np.array([abd.wxyz, flex.wxyz]))
        self.assertTrue(np.allclose(r["elevation_deg"], [90, 90], atol=1e-9))
        self.assertTrue(np.allclose(r["plane_deg"], [0, 90], atol=1e-9))
        self.assertTrue(np.allclose(r["axial_deg"], [0, -90], atol=1e-9))
        self.assertTrue(np.allclose(r["swing_deg"], [90, 90], atol=1e-9))
        self.assertTrue(np.allclose(r["spin_deg"], [0, 0], atol=1e-9))


class LikeTheCommandLine(unittest.TestCase):
    def essay(self, name):
        with open(os.path.join(SOURCE, "examples", name)) as f:
            lines = [l for l in f if l.strip()]
        out = cli("frames", name.split("_")[1].split(".")[0], stdin="".join(lines)).stdout
        return [json.loads(l) for l in lines], [json.loads(l) for l in out.splitlines()]

    def assertSame(self, got, want):
        if isinstance(want, dict):
            self.assertEqual(set(got), set(want))
            for k in want:
                self.assertSame(got[k], want[k])
        elif isinstance(want, list):
            self.assertEqual(len(got), len(want))
            for g, w in zip(got, want):
                self.assertSame(g, w)
        elif isinstance(want, float):
            self.assertAlmostEqual(got, want, places=12)
        else:
            self.assertEqual(got, want)

    def rotation(self, j):
        if "quaternion" in j:
            return swingspin.Rotation(*j["quaternion"])
        return swingspin.Rotation.from_axis_angle(j["axis"], j["angle_deg"])

    def test_decompose_the_essays_examples(self):
        requests, answers = self.essay("essay_decompose.jsonl")
        self.assertGreater(len(requests), 0)
        for req, ans in zip(requests, answers):
            self.assertSame(swingspin.decompose(self.rotation(req["rotation"]), req["axis"]), ans)

    def test_solve_the_essays_examples(self):
        requests, answers = self.essay("essay_solve.jsonl")
        for req, ans in zip(requests, answers):
            got = swingspin.solve_frames(req["from"], req["to"], req.get("axis", "F1"))
            self.assertSame(got, ans)

    def test_errors_carry_the_command_lines_message(self):
        out = cli("frames", "decompose",
                  stdin='{"rotation": {"quaternion": [0, 0, 0, 0]}, "axis": [0, 1, 0]}\n').stdout
        want = json.loads(out)["error"]
        with self.assertRaises(swingspin.Error) as e:
            swingspin.Rotation(0, 0, 0, 0)
        self.assertEqual(str(e.exception), want["message"])
        self.assertEqual(e.exception.code, want["code"])
        self.assertIsInstance(e.exception, ValueError)
        out = cli("frames", "decompose",
                  stdin='{"rotation": {"quaternion": [1, 0, 0, 0]}, "axis": [0, 0, 0]}\n').stdout
        want = json.loads(out)["error"]
        with self.assertRaises(swingspin.Error) as e:
            swingspin.decompose(swingspin.Rotation.identity(), [0, 0, 0])
        self.assertEqual(str(e.exception), want["message"])

    def test_a_recording_replays_as_replay_json(self):
        with tempfile.TemporaryDirectory() as tmp:
            rec = os.path.join(tmp, "rec.csv")
            p = cli("readout", "--pace", "0", "--duration", "3", "--json", "--record", rec)
            self.assertEqual(p.returncode, 0, p.stderr)
            lines = cli("replay", rec, "--speed", "0", "--json").stdout.splitlines()
            samples = [json.loads(l) for l in lines]
            r = swingspin.read_recording(rec)
            self.assertEqual(len(r), len(samples))
            self.assertGreater(len(r), 100)
            got = r.replay()
            for key, pick in (("plane_deg", lambda s: s["isb"]["plane_deg"]),
                              ("elevation_deg", lambda s: s["isb"]["elevation_deg"]),
                              ("axial_deg", lambda s: s["isb"]["axial_deg"]),
                              ("swing_deg", lambda s: s["swing_spin"]["swing_deg"]),
                              ("spin_deg", lambda s: s["swing_spin"]["spin_deg"]),
                              ("t_s", lambda s: s["t_s"])):
                want = np.array([pick(s) for s in samples])
                self.assertTrue(np.allclose(got[key], want, atol=1e-9, rtol=0), key)
            # The angles recorded are those the recording's readout showed.
            rec_angles = r.recorded_angles_deg
            self.assertTrue(np.allclose(rec_angles[:, 1], got["elevation_deg"], atol=1e-9))
            self.assertEqual(r.check(), [])
            self.assertEqual(r.q_world_imu.shape, (len(r), 4))


def find_key(tree, key):
    if isinstance(tree, dict):
        for k, v in tree.items():
            if k == key:
                return v
            found = find_key(v, key)
            if found is not None:
                return found
    return None


class Calibration(unittest.TestCase):
    def test_a_calibration_file_and_a_calibrated_recording(self):
        import tomllib
        with tempfile.TemporaryDirectory() as tmp:
            cal = os.path.join(tmp, "cal.toml")
            p = cli("calibrate", "--mount-error-deg", "15", "--countdown-s", "0", "--pace", "0",
                    "--output", cal)
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            c = swingspin.read_calibration(cal)
            with open(cal, "rb") as f:
                toml = tomllib.load(f)
            for key in ("q_humerus_imu", "q_world_thorax", "q_thorax_humerus_reference"):
                want = find_key(toml, key)
                self.assertIsNotNone(want, key)
                # The file's quaternion, w first, as the module gives it.
                self.assertTrue(np.allclose(c["mounting"][key], want, atol=1e-12), key)
            self.assertEqual(c["heading_source"], find_key(toml, "heading_source"))
            # A readout made with it replays in Python as on the command line.
            rec = os.path.join(tmp, "rec.csv")
            p = cli("readout", "--calibration", cal, "--mount-error-deg", "15", "--pace", "0",
                    "--duration", "3", "--json", "--record", rec)
            self.assertEqual(p.returncode, 0, p.stderr)
            r = swingspin.read_recording(rec)
            self.assertEqual(r.header["calibration"], cal)
            self.assertTrue(np.allclose(r.header["mounting"]["q_humerus_imu"],
                                        c["mounting"]["q_humerus_imu"], atol=1e-12))
            samples = [json.loads(l) for l in
                       cli("replay", rec, "--speed", "0", "--json").stdout.splitlines()]
            got = r.replay()
            self.assertTrue(np.allclose(got["elevation_deg"],
                                        [s["isb"]["elevation_deg"] for s in samples], atol=1e-9))
            self.assertEqual(r.check(), [])


class Recordings(unittest.TestCase):
    def test_the_hand_made_recording(self):
        r = swingspin.read_recording(os.path.join(DATA, "hand.csv"))
        self.assertEqual(len(r), 4)
        self.assertEqual(list(r.t_s), [0.0, 0.5, 1.0, 1.5])
        self.assertEqual(r.lines, [11, 12, 13, 14])
        self.assertIsNone(r.q_world_thorax_imu)
        self.assertEqual(r.header["source"], "written by hand for the export tests")
        got = r.replay()
        self.assertTrue(np.allclose(got["elevation_deg"], [0, 90, 45, 90], atol=1e-9))
        self.assertTrue(np.allclose(got["spin_deg"], [0, 0, 30, 0], atol=1e-9))
        # The same columns as readout() of the same rotations, plus t_s (one
        # filler for both; the docs promise it).
        each = swingspin.readout(got["q_thorax_humerus"])
        self.assertEqual(set(got), set(each) | {"t_s"})
        for k in each:
            self.assertTrue(np.allclose(got[k], each[k], atol=1e-9, equal_nan=True), k)

    def test_write_then_read_back(self):
        t = np.arange(50) * 0.01
        angles = np.stack([np.zeros(50), np.linspace(0, 120, 50), np.full(50, 10.0)], axis=1)
        q = swingspin.rotations_from_isb(angles)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "w.csv")
            mounting = {"q_humerus_imu": [1, 0, 0, 0], "q_world_thorax": [1, 0, 0, 0],
                        "q_thorax_humerus_reference": [1, 0, 0, 0]}
            swingspin.write_recording(path, t, q, mounting=mounting)
            with self.assertRaises(swingspin.Error) as e:
                swingspin.write_recording(path, t, q)
            self.assertIn("overwrite=True", str(e.exception))
            r = swingspin.read_recording(path)
            self.assertTrue(np.array_equal(r.q_world_imu, q))
            self.assertTrue(np.array_equal(r.t_s, t))
            self.assertTrue(np.allclose(r.replay()["elevation_deg"], angles[:, 1], atol=1e-9))
            # And the command line reads it.
            p = cli("replay", path, "--speed", "0", "--json")
            self.assertEqual(p.returncode, 0, p.stderr)
            self.assertEqual(len(p.stdout.splitlines()), 50)

    def test_a_bad_file_raises_naming_the_line(self):
        with self.assertRaises(swingspin.Error) as e:
            swingspin.read_recording(os.path.join(DATA, "no_such.csv"))
        self.assertEqual(e.exception.code, "not_found")
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "bad.csv")
            with open(os.path.join(DATA, "hand.csv")) as f:
                text = f.read().replace("0.5,0.7071067811865476", "0.5,x", 1)
            with open(path, "w") as f:
                f.write(text)
            with self.assertRaises(swingspin.Error) as e:
                swingspin.read_recording(path)
            self.assertIn("bad.csv:12: column q_world_imu_w", str(e.exception))

    def test_the_checks(self):
        r = swingspin.read_recording(os.path.join(DATA, "defects.csv"))
        w = r.check()
        self.assertEqual(len(w), 2)
        self.assertIn("defects.csv:13: the time goes backwards", w[0])
        self.assertIn("defects.csv:14: the recorded angles disagree", w[1])


class Rig(unittest.TestCase):
    def test_a_simulated_session_reaches_an_isb_target(self):
        rig = swingspin.SimulatedRig()
        self.assertLess(rig.isb()[1], 1.0)  # it starts hanging
        m = rig.move_to_isb(30, 60, 20)
        self.assertLess(m["error_deg"], 2.0)
        plane, elev, axial = rig.isb()
        self.assertAlmostEqual(elev, 60, delta=2.0)
        self.assertAlmostEqual(plane, 30, delta=2.0)
        self.assertAlmostEqual(axial, 20, delta=2.0)
        # The measured pose is within error_deg of the target, by the
        # module's own distance and by a hand matrix.
        target = swingspin.Rotation.from_matrix(mul(mul(ry(30), rx(-60)), ry(20)))
        self.assertAlmostEqual(rig.pose().angular_distance_deg(target), m["error_deg"], delta=0.05)

    def test_a_sequence_runs(self):
        rig = swingspin.SimulatedRig()
        moves = rig.run_sequence(os.path.join(SOURCE, "sequences", "codman.seq"))
        self.assertGreater(len(moves), 0)
        for m in moves:
            self.assertLess(m["error_deg"], 2.0)
            self.assertGreater(m["line"], 0)

    def test_a_bad_target_is_refused_as_the_cli_refuses_it(self):
        rig = swingspin.SimulatedRig()
        with self.assertRaises(swingspin.Error):
            rig.move_to_isb(0, 400, 0)
        with self.assertRaises(swingspin.Error) as e:
            swingspin.SimulatedRig(os.path.join(DATA, "no_such_rig.toml"))
        self.assertIn("no_such_rig.toml", str(e.exception))


class Module(unittest.TestCase):
    def test_version_is_the_projects(self):
        self.assertEqual(swingspin.__version__, os.environ["SWINGSPIN_VERSION"])

    def test_docstrings(self):
        for name in ("readout", "isb_angles", "read_recording", "write_recording", "decompose",
                     "solve_frames", "SimulatedRig", "Rotation"):
            self.assertTrue(getattr(swingspin, name).__doc__, name)

    def test_shapes_are_checked(self):
        with self.assertRaises(swingspin.Error) as e:
            swingspin.readout(np.zeros((3, 3)))
        self.assertIn("N x 4", str(e.exception))
        with self.assertRaises(swingspin.Error) as e:
            swingspin.readout(np.array([[1, 0, 0, 0], [0, 0, 0, 0]], dtype=float))
        self.assertIn("row 1", str(e.exception))

    def test_vectorised_readout_equals_one_by_one(self):
        rng = np.random.default_rng(7)
        q = rng.normal(size=(200, 4))
        q /= np.linalg.norm(q, axis=1)[:, None]
        all_at_once = swingspin.readout(q)
        for i in range(0, 200, 17):
            one = swingspin.readout(q[i])
            for k in ("plane_deg", "elevation_deg", "axial_deg", "swing_deg"):
                self.assertEqual(all_at_once[k][i], one[k][0])
            # The ISB angles alone (another function of the core): the same
            # to rounding.
            self.assertAlmostEqual(all_at_once["elevation_deg"][i],
                                   swingspin.Rotation(*q[i]).isb()[1], places=10)


class ReadmeExample(unittest.TestCase):
    """The README's "From Python" lines, reading part (matplotlib optional)."""

    def test_readme_example(self):
        r = swingspin.read_recording(os.path.join(DATA, "hand.csv"))
        a = r.replay()
        self.assertEqual(a["elevation_deg"].shape, (4,))
        try:
            import matplotlib
        except ImportError:
            self.skipTest("matplotlib is not installed (optional)")
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        plt.plot(a["t_s"], a["elevation_deg"])


if __name__ == "__main__":
    unittest.main()

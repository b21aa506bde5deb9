"""Behaviour of the refold Python module against the C++ library it wraps (docs/python.md)."""

import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import numpy as np

import refold

SOURCE = os.environ.get("REFOLD_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
MODELS = os.path.join(SOURCE, "models")
CLI = os.environ.get("REFOLD_CLI", "")
HALF_FOLD = "-1 -1 -1 1 1.4 0"


class Simulation(unittest.TestCase):
    def test_the_version_is_the_projects(self):
        self.assertRegex(refold.__version__, r"^\d+\.\d+\.\d+$")

    def test_flat_cloth_is_the_grid_on_the_table(self):
        flat = refold.flat_cloth()
        self.assertEqual(flat.shape, (1024, 3))
        self.assertEqual(flat.dtype, np.float32)
        self.assertTrue(np.all(flat[:, 2] == 0))
        self.assertAlmostEqual(float(np.linalg.norm(flat[1] - flat[0])), 0.24 / 31, places=6)
        self.assertAlmostEqual(float(np.linalg.norm(flat[32] - flat[0])), 0.24 / 31, places=6)

    def test_step_by_step_reproduces_a_whole_run_to_the_bit(self):
        whole = refold.Simulator()
        run = whole.run(HALF_FOLD)
        plan = refold.plan_trajectory(HALF_FOLD)
        sim = refold.Simulator()
        for hand in range(plan["hands"]):
            sim.grasp(hand, plan["grasp_vertex"][hand])
        for f in range(plan["motion_frames"]):
            sim.step(plan["motions"][f])
        for hand in range(2):
            sim.release(hand)
        for _ in range(plan["settle_frames"]):
            sim.step()
        frames = 1 + plan["motion_frames"] + plan["settle_frames"]
        self.assertEqual(run["positions"].shape, (frames, 1024, 3))
        self.assertEqual(run["motion_frames"], plan["motion_frames"])
        self.assertTrue(np.array_equal(sim.positions, run["positions"][-1]))
        self.assertTrue(np.array_equal(whole.positions, run["positions"][-1]))
        self.assertEqual(sim.frame, frames - 1)
        self.assertEqual(sim.grasped, (-1, -1))
        # the half fold lays the far edge onto the near one
        self.assertLess(refold.iou(run["positions"][-1], refold.flat_cloth()), 0.6)

    def test_a_held_vertex_follows_the_hand(self):
        sim = refold.Simulator(material="swimsuit", bending="isometric")
        sim.grasp(0, 0)
        start = sim.positions[0].copy()
        for _ in range(10):
            sim.step([0.0, 0.0, 0.002])
        np.testing.assert_allclose(sim.positions[0], start + [0, 0, 0.02], atol=1e-6)
        np.testing.assert_allclose(sim.hands[0], start + [0, 0, 0.02], atol=1e-6)
        self.assertTrue(np.isnan(sim.hands[1]).all())

    def test_a_mirrored_or_turned_fold_folds_the_cloth_near_the_mirrored_or_turned_outcome(self):
        i, j = np.divmod(np.arange(1024), 32)

        def mean_distance(a, b):
            return float(np.linalg.norm(a - b, axis=1).mean())

        for text in (HALF_FOLD, "0.3 -0.8 nan nan -0.5 0.9"):
            m = refold.Manipulation.parse(text)
            np.testing.assert_array_equal(m.mirrored().mirrored().to_array(), m.to_array())
            np.testing.assert_array_equal(m.rotated(-1).rotated(1).to_array(), m.to_array())
            final = refold.Simulator().run(text)["positions"][-1]
            mirrored = refold.Simulator().run(str(m.mirrored()))["positions"][-1]
            turned = refold.Simulator().run(str(m.rotated(1)))["positions"][-1]
            # vertex (i, j) of the fold is vertex (31 - i, j) of its mirror image, at x -> -x;
            # a quarter turn takes vertex (i, j) to (31 - j, i) and (x, y) to (-y, x)
            mirror_image = final[(31 - i) * 32 + j] * [-1, 1, 1]
            turned_image = final[:, [1, 0, 2]][j * 32 + (31 - i)] * [-1, 1, 1]
            # up to the grid's triangulation, whose diagonals all run one way (the mirror image
            # of the cloth is another discretization): 8-10 mm for the mirror, 2-7 mm for the turn
            self.assertLess(mean_distance(mirrored, mirror_image), 0.012, text)
            self.assertLess(mean_distance(turned, turned_image), 0.008, text)
            self.assertGreater(mean_distance(mirrored, final), 0.03, text)

    def test_arrays_come_back_without_a_copy(self):
        flat = refold.flat_cloth()
        self.assertFalse(flat.flags.owndata)  # the C++ buffer, kept alive by the array
        self.assertIsNotNone(flat.base)
        run = refold.Simulator().run(HALF_FOLD)
        self.assertFalse(run["positions"].flags.owndata)
        color, depth, _ = refold.SimulatedCamera().capture(flat)
        self.assertFalse(depth.flags.owndata)
        flat[0] = 7  # writable, and the next call's array is its own
        self.assertEqual(float(refold.flat_cloth()[0, 0]), np.float32(-0.12))

    def test_bad_input_is_a_value_error_naming_it(self):
        sim = refold.Simulator()
        with self.assertRaisesRegex(ValueError, r"mesh must have shape \(1024, 3\) or \(32, 32, 3\), not \(5, 3\)"):
            sim.reset(np.zeros((5, 3)))
        mesh = refold.flat_cloth()
        mesh[7, 2] = np.nan
        with self.assertRaisesRegex(ValueError, "mesh has a non-finite value"):
            sim.reset(mesh)
        with self.assertRaisesRegex(ValueError, "hand must be 0 or 1, not 2"):
            sim.grasp(2, 0)
        with self.assertRaisesRegex(ValueError, "unknown material 'silk'"):
            refold.Simulator(material="silk")
        with self.assertRaisesRegex(ValueError, "must hold real numbers"):
            sim.step(np.array(["a", "b", "c"]))

    def test_a_long_call_lets_other_python_threads_run(self):
        sim = refold.Simulator(substeps=40)  # one run: about half a second
        ticks = []
        worker = threading.Thread(target=sim.run, args=(HALF_FOLD,))
        start = time.monotonic()
        worker.start()
        while worker.is_alive():
            ticks.append(time.monotonic())
        took = time.monotonic() - start
        gaps = np.diff([start] + ticks)
        # with the GIL held this thread would wait for the whole call
        self.assertLess(gaps.max(), 0.5 * took)

    def test_ten_thousand_calls_do_not_leak(self):
        flat = refold.flat_cloth()
        for _ in range(100):
            refold.vertex_error(flat, flat)
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        for _ in range(10000):
            refold.vertex_error(flat, flat)
            refold.Manipulation.parse(HALF_FOLD)
            refold.flat_cloth()  # an array over a C++ buffer, freed with the array
        grown_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
        self.assertLess(grown_kb, 20000)  # a copy of either mesh kept per call would be 240 MB

    @unittest.skipUnless(CLI, "REFOLD_CLI names the refold binary (set by CTest)")
    def test_a_bad_manipulation_gets_the_message_the_cli_prints(self):
        text = "-1 -1 nan nan 9 0"
        with self.assertRaises(ValueError) as raised:
            refold.Manipulation.parse(text)
        cli = subprocess.run([CLI, "sim", "--manipulation", text, "--out", "/nonexistent/x"],
                             capture_output=True, text=True)
        self.assertEqual(cli.returncode, 2)
        self.assertIn(str(raised.exception), cli.stderr)


def read_ply_vertices(path):
    """The vertices of a binary little-endian PLY written by refold, (N, 3) float32."""
    with open(path, "rb") as f:
        data = f.read()
    header, body = data.split(b"end_header\n", 1)
    count = int(next(line.split()[2] for line in header.decode().splitlines()
                     if line.startswith("element vertex")))
    return np.frombuffer(body[:12 * count], dtype="<f4").reshape(count, 3)


@unittest.skipUnless(CLI, "REFOLD_CLI names the refold binary (set by CTest)")
class SameAsTheCli(unittest.TestCase):
    def test_the_half_fold_and_its_prediction_are_the_clis(self):
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run([CLI, "sim", "--manipulation", HALF_FOLD, "--all-frames", "--out", tmp],
                           check=True, capture_output=True)
            final = refold.Simulator().run(HALF_FOLD)["positions"][-1]
            self.assertLessEqual(np.abs(final - read_ply_vertices(os.path.join(tmp, "final.ply"))).max(), 1e-6)
            plan = subprocess.run([CLI, "manip", "--manipulation", HALF_FOLD, "--json"],
                                  check=True, capture_output=True, text=True).stdout
            with open(os.path.join(tmp, "motions.json"), "w") as f:
                f.write(plan)
            out = os.path.join(tmp, "predicted")
            subprocess.run([CLI, "predict", "--mesh", os.path.join(tmp, "frame_0000.ply"),
                            "--grasp", "-1 -1 -1 1", "--motions", os.path.join(tmp, "motions.json"),
                            "--model", os.path.join(MODELS, "predictor"), "--out", out],
                           check=True, capture_output=True)
            predicted_files = [n for n in os.listdir(out) if n.endswith(".ply")]
            self.assertTrue(predicted_files)
            plan = refold.plan_trajectory(HALF_FOLD)
            ours = refold.Predictor.load(os.path.join(MODELS, "predictor")).predict(
                refold.flat_cloth(), plan["grasp_vertex"], plan["motions"][:plan["motion_frames"]],
                settle_frames=plan["settle_frames"])[0]
            theirs = read_ply_vertices(os.path.join(out, sorted(predicted_files)[-1]))
            self.assertLessEqual(np.abs(ours - theirs).max(), 1e-6)


    def test_an_rgbd_frame_on_disk_is_estimated_as_the_cli_estimates_it(self):
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run([CLI, "sim", "--manipulation", HALF_FOLD, "--out", tmp], check=True,
                           capture_output=True)
            frame = os.path.join(tmp, "frame")
            subprocess.run([CLI, "render-rgbd", "--mesh", os.path.join(tmp, "final.ply"), "--out",
                            frame], check=True, capture_output=True)
            cli_mesh = os.path.join(tmp, "cli.ply")
            subprocess.run([CLI, "estimate", "--color", os.path.join(frame, "color.png"), "--depth",
                            os.path.join(frame, "depth.png"), "--camera",
                            os.path.join(frame, "camera.json"), "--model", os.path.join(MODELS, "vtm"),
                            "--out", cli_mesh], check=True, capture_output=True)
            color, depth, camera = refold.read_rgbd(frame)
            self.assertEqual(color.shape, (camera.height, camera.width, 3))
            ours = refold.Estimator.load(os.path.join(MODELS, "vtm")).from_rgbd(color, depth, camera)
            self.assertLessEqual(np.abs(ours["mesh"] - refold.read_mesh(cli_mesh)).max(), 1e-6)
            # write_mesh writes the PLY the CLI reads
            written = os.path.join(tmp, "ours.ply")
            refold.write_mesh(written, ours["mesh"])
            np.testing.assert_array_equal(read_ply_vertices(written), ours["mesh"])
            with self.assertRaises(FileNotFoundError):
                refold.read_rgbd(tmp)  # no color.png there

    def test_a_paper_pipeline_check_is_refold_corrects(self):
        goal = refold.Simulator().run(HALF_FOLD)["positions"][-1]
        short = "-1 -1 -1 1 1.1 0"
        with tempfile.TemporaryDirectory() as tmp:
            plan_json = subprocess.run([CLI, "manip", "--manipulation", short, "--json"], check=True,
                                       capture_output=True, text=True).stdout
            with open(os.path.join(tmp, "motions.json"), "w") as f:
                f.write(plan_json)
            flat_ply, goal_ply = os.path.join(tmp, "flat.ply"), os.path.join(tmp, "goal.ply")
            refold.write_mesh(flat_ply, refold.flat_cloth())
            refold.write_mesh(goal_ply, goal)
            out = subprocess.run([CLI, "correct", "--pipeline", "paper", "--mesh", flat_ply, "--grasp",
                                  "-1 -1 -1 1", "--motions", os.path.join(tmp, "motions.json"),
                                  "--goal", goal_ply, "--models", MODELS, "--out",
                                  os.path.join(tmp, "out"), "--json"],
                                 check=True, capture_output=True, text=True).stdout
            cli = json.loads(out)
        plan = refold.plan_trajectory(short)
        corrector = refold.Corrector(pipeline="paper", models=MODELS,
                                     settle_frames=plan["settle_frames"])
        self.assertEqual(corrector.threshold, cli["threshold"])
        corrector.begin(refold.flat_cloth(), goal)
        d = corrector.check(refold.flat_cloth(), plan["grasp_vertex"], None,
                            plan["motions"][:plan["motion_frames"]])
        # the same net on the same input in another process: equal to float32 rounding
        self.assertAlmostEqual(d["predicted_mse"] / cli["predicted_mse"], 1, delta=1e-6)
        self.assertEqual(d["triggered"], cli["triggered"])
        self.assertEqual(d["corrected"], cli["corrected"])
        self.assertIsNone(d["friction"])
        with self.assertRaisesRegex(ValueError, "material is the simulator planner's"):
            refold.Corrector(pipeline="paper", material="tshirt", models=MODELS)
        with self.assertRaisesRegex(ValueError, "expected best or paper"):
            refold.Corrector(pipeline="fast")


class Environment(unittest.TestCase):
    def test_the_planned_motions_reach_the_goal_in_the_undisturbed_world(self):
        env = refold.FoldEnv(manipulation=HALF_FOLD)
        obs, info = env.reset(seed=1)
        self.assertEqual(obs["mesh"].shape, (1024, 3))
        for f, action in enumerate(info["plan"]):
            obs, reward, terminated, truncated, step_info = env.step(action)
            self.assertEqual(terminated, f == len(info["plan"]) - 1)
            self.assertFalse(truncated)
        self.assertEqual(reward, 0.0)  # the goal is this plan's outcome in this world
        with self.assertRaisesRegex(RuntimeError, "call reset"):
            env.step(info["plan"][0])

    def test_a_push_moves_the_outcome_away_from_the_goal(self):
        env = refold.FoldEnv(manipulation=HALF_FOLD, scenario="push")
        _, info = env.reset()
        for action in info["plan"]:
            _, reward, terminated, _, step_info = env.step(action)
        self.assertTrue(terminated)
        self.assertLess(reward, -0.02)
        self.assertAlmostEqual(-reward, step_info["error"])

    def test_random_steps_are_deterministic_for_a_seed(self):
        def episode(seed):
            env = refold.FoldEnv(scenario="slip", max_motion_frames=500)
            rng = np.random.default_rng(seed)
            _, info = env.reset(seed=seed)
            held = np.array([[v >= 0] for v in info["grasped"]], dtype=float)
            steps, terminated = 0, False
            while not terminated:
                _, reward, terminated, _, _ = env.step(rng.uniform(-0.002, 0.002, (2, 3)) * held)
                steps += 1
            return steps, reward, info["manipulation"]
        a = episode(3) + episode(4)
        self.assertEqual(a, episode(3) + episode(4))
        self.assertEqual(a[0] + a[3], 1000)
        self.assertNotEqual(a[2], a[5])  # another seed, another goal

    def test_the_rgbd_observation_is_the_camera_frame(self):
        env = refold.FoldEnv(manipulation=HALF_FOLD, observe="rgbd")
        obs, _ = env.reset()
        self.assertEqual(obs["color"].dtype, np.uint8)
        self.assertEqual(obs["depth"].shape, obs["color"].shape[:2])
        with self.assertRaisesRegex(ValueError, "observe must be"):
            refold.FoldEnv(observe="lidar")


class Examples(unittest.TestCase):
    def test_the_robot_loop_corrects_the_push(self):
        script = os.path.join(SOURCE, "examples", "robot_loop.py")
        out = subprocess.run([sys.executable, script, "--threshold", "0.0001"], check=True,
                             capture_output=True, text=True, env=dict(os.environ)).stdout
        without, with_, n = re.search(r"([\d.]+) without correction, ([\d.]+) with (\d+)", out).groups()
        self.assertGreaterEqual(int(n), 1)
        self.assertLess(float(with_), 0.5 * float(without))


    def test_the_fold_is_plotted(self):
        script = os.path.join(SOURCE, "examples", "plot_fold.py")
        with tempfile.TemporaryDirectory() as tmp:
            png = os.path.join(tmp, "fold.png")
            out = subprocess.run([sys.executable, script, "--manipulation", HALF_FOLD, "--out", png],
                                 check=True, capture_output=True, text=True, env=dict(os.environ)).stdout
            self.assertIn("wrote " + png, out)
            import matplotlib.image
            self.assertEqual(matplotlib.image.imread(png).shape[:2], (420, 1200))

    @unittest.skipUnless(CLI, "REFOLD_CLI names the refold binary (set by CTest)")
    def test_an_rgbd_frame_on_disk_is_estimated(self):
        script = os.path.join(SOURCE, "examples", "estimate_rgbd.py")
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run([CLI, "sim", "--manipulation", "-1 -1 nan nan 1.4 1.4", "--out", tmp],
                           check=True, capture_output=True)
            final, frame, mesh = (os.path.join(tmp, n) for n in ("final.ply", "frame", "mesh.ply"))
            subprocess.run([CLI, "render-rgbd", "--mesh", final, "--out", frame], check=True,
                           capture_output=True)
            out = subprocess.run([sys.executable, script, frame, "--model", os.path.join(MODELS, "vtm"),
                                  "--out", mesh, "--truth", final], check=True, capture_output=True,
                                 text=True, env=dict(os.environ)).stdout
            error = float(re.search(r"error ([\d.]+) cloth lengths", out).group(1))
            self.assertLess(error, 0.1)
            self.assertEqual(read_ply_vertices(mesh).shape, (1024, 3))


class Correction(unittest.TestCase):
    def test_a_check_corrects_a_short_fold_towards_the_goal(self):
        goal = refold.Simulator().run(HALF_FOLD)["positions"][-1]
        short = "-1 -1 -1 1 1.1 0"  # the same fold, released 0.3 short
        plan = refold.plan_trajectory(short)
        motions = plan["motions"][:plan["motion_frames"]]
        corrector = refold.Corrector(settle_frames=plan["settle_frames"])
        flat = refold.flat_cloth()
        corrector.begin(flat, goal)
        d = corrector.check(flat, plan["grasp_vertex"], None, motions)
        self.assertTrue(d["triggered"])
        self.assertTrue(d["corrected"])
        self.assertEqual(d["motions"].shape, motions.shape)
        self.assertEqual(d["friction"], 0.3)  # nothing executed yet: the nominal model

        def outcome(rows):
            sim = refold.Simulator()
            for hand in range(plan["hands"]):
                sim.grasp(hand, plan["grasp_vertex"][hand])
            for row in rows:
                sim.step(row)
            sim.release(0)
            sim.release(1)
            for _ in range(plan["settle_frames"]):
                sim.step()
            return sim.positions

        before = refold.vertex_error(goal, outcome(motions), min_over_labelings=False)
        after = refold.vertex_error(goal, outcome(d["motions"]), min_over_labelings=False)
        self.assertLess(after, 0.7 * before)

    def test_a_check_needs_begin_and_motions_for_held_hands_only(self):
        corrector = refold.Corrector()
        flat = refold.flat_cloth()
        with self.assertRaisesRegex(ValueError, "before Corrector.begin"):
            corrector.check(flat, (0, -1), None, np.zeros((3, 2, 3)))
        corrector.begin(flat, flat)
        with self.assertRaisesRegex(ValueError, "moves hand 1, which grasped says holds nothing"):
            corrector.check(flat, (0, -1), None, np.ones((3, 2, 3)) * 0.001)


@unittest.skipUnless(CLI, "REFOLD_CLI names the refold binary (set by CTest)")
class Data(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = os.path.join(cls.tmp.name, "small")
        subprocess.run([CLI, "generate", "--sequences", "3", "--seed", "5", "--out", cls.dir],
                       check=True, capture_output=True)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_a_sequence_is_what_the_simulator_makes_of_its_manipulations(self):
        data = refold.Dataset(self.dir)
        self.assertEqual(len(data), 3)
        self.assertEqual(sorted(data.split("all")), [0, 1, 2])
        seq = data.sequence(1)
        frames = seq["positions"].shape[0]
        self.assertEqual(seq["grasped"].shape, (frames, 2))
        self.assertEqual(seq["spans"][-1][1], frames - 1)
        np.testing.assert_array_equal(data.frame(1, frames // 2), seq["positions"][frames // 2])
        sim = refold.Simulator(material=data.meta["material"],
                               bending=data.meta["generator"]["sim"]["bending"])
        for row, (first, last) in zip(seq["manipulations"], seq["spans"]):
            run = sim.run(str(refold.Manipulation.from_array(row.astype(float))))
            # the dataset stores the manipulations as float32, the generator ran them in double:
            # the replay's arcs differ in the 7th digit, its meshes by about a micrometre
            np.testing.assert_allclose(run["positions"][-1], seq["positions"][last], atol=1e-5)

    def test_predictor_examples_are_the_manipulations_in_their_normalized_frames(self):
        data = refold.Dataset(self.dir)
        examples = refold.PredictorExamples(self.dir, split="all")
        manipulations = [data.sequence(s)["spans"] for s in data.split("all")]
        self.assertEqual(len(examples), sum(len(spans) for spans in manipulations))
        e = examples[-1]
        seq = data.sequence(e["sequence"])
        first, last = seq["spans"][e["manipulation"]]
        world = seq["positions"][first:last + 1]
        # the cloth's XY box centre at the manipulation's first frame at the origin, 1.4 / 0.24
        # normalized units per meter, z not moved
        centre = (world[0, :, :2].min(axis=0) + world[0, :, :2].max(axis=0)) / 2
        expected = (world - [centre[0], centre[1], 0]) * (1.4 / 0.24)
        np.testing.assert_allclose(e["positions"], expected, atol=1e-5)
        self.assertEqual(e["motions"].shape, (last - first, 6))
        np.testing.assert_allclose(e["motions"][:, :3], seq["motions"][first:last, 0] * (1.4 / 0.24),
                                   atol=1e-6)
        start = 5
        b = examples.batch([len(examples) - 1], rotate=False, starts=[start])
        np.testing.assert_array_equal(b["shape"][0, :, :3], e["positions"][start])
        n = last - first - start
        self.assertEqual(b["target"].shape, (1, n, 1024, 3))
        np.testing.assert_array_equal(b["target"][0], e["positions"][start + 1:])
        np.testing.assert_array_equal(b["motions"][0], e["motions"][start:])
        self.assertTrue((b["mask"] == 1).all())
        drawn = examples.batch([0, 1, 2], seed=4)
        self.assertEqual(drawn["shape"].shape, (3, 1024, 5))
        np.testing.assert_array_equal(drawn["target"], examples.batch([0, 1, 2], seed=4)["target"])
        with self.assertRaisesRegex(ValueError, r"starts\[0\] must be in"):
            examples.batch([0], starts=[10 ** 6])
        with self.assertRaises(IndexError):
            examples[len(examples)]

    def test_vtm_samples_are_the_frames_seen_as_training_sees_them(self):
        data = refold.Dataset(self.dir)
        samples = refold.VtmSamples(self.dir, split="all")
        frames = sum(data.sequence(s)["positions"].shape[0] for s in data.split("all"))
        self.assertEqual(len(samples), frames)
        truth = samples.truth(40)
        np.testing.assert_array_equal(truth["mesh"], data.frame(truth["sequence"], truth["frame"]))
        a = samples.sample(40, seed=7)
        self.assertEqual(a["voxels"].shape, (32, 32, 32))
        self.assertGreater(int(a["voxels"].sum()), 50)
        self.assertGreater(int(a["visible"].sum()), 0)
        # the target is the true mesh moved rigidly (and maybe mirrored) into the input's
        # normalized frame: every distance between two vertices is the mesh's, scaled
        def distances(p):
            return np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
        np.testing.assert_allclose(distances(a["target"][::9]), distances(truth["mesh"][::9]) * (1.4 / 0.24),
                                   atol=1e-4)
        b = samples.sample(40, seed=7)
        np.testing.assert_array_equal(a["voxels"], b["voxels"])
        self.assertFalse(np.array_equal(a["input_points"], samples.sample(40, seed=8)["input_points"]))
        with self.assertRaisesRegex(ValueError, "expected default or paper"):
            refold.VtmSamples(self.dir, recipe="mine")

    def test_a_missing_or_foreign_directory_is_refused(self):
        with self.assertRaises(FileNotFoundError):
            refold.Dataset(os.path.join(self.tmp.name, "none"))
        with self.assertRaisesRegex(ValueError, "meta.json"):
            refold.Dataset(self.tmp.name)


class Perception(unittest.TestCase):
    def test_the_camera_frame_of_the_flat_cloth_comes_back_as_its_points(self):
        flat = refold.flat_cloth()
        color, depth, camera = refold.SimulatedCamera(seed=5).capture(flat)
        mask, points = refold.perceive(color, depth, camera)
        self.assertEqual(mask.shape, depth.shape)
        self.assertGreater(len(points), 1000)
        self.assertLess(np.abs(points[:, 2]).max(), 0.01)  # on the table, within the noise
        half = 0.12 + 0.005
        self.assertLess(np.abs(points[:, :2]).max(), half)
        # the camera is found again from the table's depth alone
        prior = refold.Camera()
        prior.camera_to_world = camera.camera_to_world
        found = refold.calibrate(depth, prior)
        np.testing.assert_allclose(found.camera_to_world[:3, 3], camera.camera_to_world[:3, 3],
                                   atol=0.01)
        v = refold.voxelize(points)
        self.assertEqual(v["voxels"].shape, (32, 32, 32))
        self.assertGreater(int(v["voxels"].sum()), 100)
        # points a hair under the table (the depth noise) fall outside the grid's z range
        self.assertLess(v["dropped"], len(points))
        with self.assertRaisesRegex(ValueError, "points has a non-finite value"):
            refold.voxelize(np.full((3, 3), np.nan))


class Learned(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.vtm = refold.Estimator.load(os.path.join(MODELS, "vtm"))
        cls.predictor = refold.Predictor.load(os.path.join(MODELS, "predictor"))

    def test_the_flat_cloth_seen_by_the_camera_is_estimated_flat(self):
        flat = refold.flat_cloth()
        color, depth, camera = refold.SimulatedCamera(seed=3).capture(flat)
        self.assertEqual(color.shape, (camera.height, camera.width, 3))
        self.assertEqual(color.dtype, np.uint8)
        self.assertEqual(depth.dtype, np.uint16)
        self.vtm.reset(flat)
        e = self.vtm.from_rgbd(color, depth, camera)
        self.assertEqual(e["mesh"].shape, (1024, 3))
        self.assertTrue((e["sigma"] > 0).all())
        self.assertLess(refold.vertex_error(flat, e["mesh"]), 0.05)
        # the same cloth as a point cloud (its vertices)
        self.vtm.reset(flat)
        self.assertLess(refold.vertex_error(flat, self.vtm.from_points(flat)["mesh"]), 0.05)

    def test_a_voxel_grid_is_estimated_as_its_points_are(self):
        folded = refold.Simulator().run("-1 -1 nan nan 1.4 1.4")["positions"][-1]
        color, depth, camera = refold.SimulatedCamera(seed=2).capture(folded)
        _, points = refold.perceive(color, depth, camera)
        v = refold.voxelize(points, canonical_heading=True)  # the committed model's input
        self.vtm.reset()
        from_points = self.vtm.from_points(points)
        self.vtm.reset()
        from_grid = self.vtm.from_voxels(v["voxels"], v["centre"], v["heading"], v["heading_shift"])
        np.testing.assert_allclose(from_grid["mu"], from_points["mu"], atol=1e-6)
        np.testing.assert_allclose(from_grid["mesh"], from_points["mesh"], atol=1e-6)
        with self.assertRaisesRegex(ValueError, "pass the grid's heading"):
            self.vtm.from_voxels(v["voxels"], v["centre"])
        with self.assertRaisesRegex(ValueError, r"voxels must be a \(32, 32, 32\) uint8 grid"):
            self.vtm.from_voxels(np.zeros((16, 16, 16)), v["centre"], 0.1)

    def test_refinement_pulls_a_noisy_mesh_back_to_the_grids_lengths(self):
        flat = refold.flat_cloth()
        noisy = flat + np.random.default_rng(4).normal(0, 0.004, flat.shape).astype(np.float32)
        noisy[:, 2] = np.abs(noisy[:, 2])

        def edge_error(mesh):  # mean |length - rest| of the grid's horizontal edges, meters
            g = mesh.reshape(32, 32, 3)
            return float(np.abs(np.linalg.norm(g[:, 1:] - g[:, :-1], axis=-1) - 0.24 / 31).mean())

        # mu is the noisy mesh with a wide sigma: the springs win and restore the lengths
        r = refold.refine(noisy, np.full((1024, 3), 1e-4, np.float32))
        self.assertLess(r["final_loss"], r["initial_loss"])
        self.assertLess(edge_error(r["mesh"]), 0.5 * edge_error(noisy))
        # the true flat cloth with a tight sigma stays where it is (within a millimetre)
        r = refold.refine(flat, np.full((1024, 3), 1e-6, np.float32))
        self.assertLess(np.abs(r["mesh"] - flat).max(), 0.001)
        with self.assertRaisesRegex(ValueError, "variances must be > 0"):
            refold.refine(flat, np.zeros((1024, 3)))

    def test_the_predicted_fold_is_nearer_the_simulated_one_than_the_start(self):
        plan = refold.plan_trajectory(HALF_FOLD)
        motions = plan["motions"][:plan["motion_frames"]]
        out = self.predictor.predict(refold.flat_cloth(), plan["grasp_vertex"], motions,
                                     settle_frames=plan["settle_frames"])
        self.assertEqual(out.shape, (1, 1024, 3))
        folded = refold.Simulator().run(HALF_FOLD)["positions"][-1]
        self.assertLess(refold.vertex_error(folded, out[0]),
                        0.5 * refold.vertex_error(folded, refold.flat_cloth()))
        frames = self.predictor.predict(refold.flat_cloth(), plan["grasp_vertex"], motions,
                                        settle_frames=plan["settle_frames"], all_frames=True)
        self.assertEqual(frames.shape[1:], (1024, 3))
        np.testing.assert_allclose(frames[-1], out[0], atol=1e-6)  # decoded by another path

    def test_the_motion_gradient_matches_finite_differences_of_its_loss(self):
        plan = refold.plan_trajectory(HALF_FOLD)
        motions = plan["motions"][:plan["motion_frames"]].copy()
        goal = refold.Simulator().run("-1 -1 -1 1 1.2 0")["positions"][-1]
        args = (refold.flat_cloth(), plan["grasp_vertex"])
        g = self.predictor.gradient(*args, motions, goal)
        self.assertEqual(g["grad"].shape, motions.shape)
        self.assertTrue(np.isfinite(g["grad"]).all())
        self.assertTrue((g["grad"][:, 1] == 0).all() == (plan["hands"] == 1))
        # the largest component of the gradient, by central differences of the loss
        f, h, k = np.unravel_index(np.argmax(np.abs(g["grad"])), g["grad"].shape)
        eps = 2e-4
        up, down = motions.copy(), motions.copy()
        up[f, h, k] += eps
        down[f, h, k] -= eps
        fd = (self.predictor.gradient(*args, up, goal)["loss"] -
              self.predictor.gradient(*args, down, goal)["loss"]) / (2 * eps)
        self.assertAlmostEqual(fd / g["grad"][f, h, k], 1.0, delta=0.1)
        np.testing.assert_allclose(
            g["outcome"], self.predictor.predict(*args, motions, settle_frames=40)[0], atol=1e-5)

    def test_a_missing_model_folder_is_file_not_found(self):
        with self.assertRaises(FileNotFoundError):
            refold.Estimator.load("/nonexistent/vtm")
        with self.assertRaises(FileNotFoundError):
            refold.Predictor.load("/nonexistent/predictor")


if __name__ == "__main__":
    unittest.main()

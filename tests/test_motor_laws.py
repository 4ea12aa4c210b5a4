#!/usr/bin/python3
"""The load-dependent motor laws and the hook on a flagellum: each test could fail. The motor laws
continue the archived steady 64^3 flagellum at 100 Hz (postprocess/runs/64/single_ccw, t = 0.1 s;
at 32^3 the helix is thinner than a cell and never steady); the hook runs at 32^3.

  constant torque    a torque motor at the torque that 100 Hz needs turns at 100 Hz (Stokes
                     is linear: torque is proportional to rate), within 1 %
  curve              the steady (rate, torque) lies on the curve within 1 %, on the falling
                     branch and on the plateau, at the rate where the curve meets the load
  restart            a torque and a curve run continue bit for bit from a checkpoint
  hook               a softer hook tilts the helix axis more

    /usr/bin/python3 tests/test_motor_laws.py FLAGELLA
"""
import csv
import math
import os
import shutil
import sys
import tempfile
import unittest

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "postprocess"))
import flagella_run  # noqa: E402

FLAGELLA = None
SPLIT = ["-ts_type", "rosw", "-ts_rosw_type", "2m", "-ts_adapt_type", "basic", "-ts_rtol",
         "1e-4", "-ts_atol", "1e-4", "-ts_dt", "2e-5", "-output_interval", "5e-4"]
STEADY = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "postprocess", "runs",
                      "64", "single_ccw")
SCENE = ["-options_file", os.path.join(STEADY, "options.txt"), *SPLIT, "-checkpoint_interval",
         "0"]
T_SPIN_UP = 0.1    # s: the archived run's end, where the load laws start
T_END = 0.11       # s
WINDOW = 0.005     # s: the steady values are means over the last WINDOW


def rows(out, name="rods.csv"):
    with open(os.path.join(out, name)) as f:
        return list(csv.DictReader(f))


def mean(table, key, t0, t1):
    v = [float(r[key]) for r in table if t0 - 1e-9 <= float(r["time"]) <= t1 + 1e-9]
    return sum(v) / len(v)


def angle_rate(table, t0, t1):
    """The motor's mean rate (Hz) over [t0, t1] from its unwrapped angle."""
    inside = [r for r in table if t0 - 1e-9 <= float(r["time"]) <= t1 + 1e-9]
    a, b = inside[0], inside[-1]
    return ((float(b["motor_angle"]) - float(a["motor_angle"])) /
            (float(b["time"]) - float(a["time"])) / (2 * math.pi))


class MotorLaws(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="flagella_motor_laws_")
        cls.checkpoint = os.path.join(STEADY, [f for f in os.listdir(STEADY)
                                               if f.startswith("checkpoint_")][0])
        cls.torque = mean(rows(STEADY), "motor_torque", T_SPIN_UP - WINDOW, T_SPIN_UP)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    @classmethod
    def run_case(cls, name, extra):
        out = os.path.join(cls.tmp, name)
        flagella_run.run([FLAGELLA, *SCENE, *extra, "-output_dir", out], out)
        return out

    def continue_with(self, name, law, t_end=T_END, extra=()):
        return self.run_case(name, [*law, "-restart", self.checkpoint, "-ts_max_time",
                                    repr(t_end), *extra])

    @classmethod
    def wisdom(cls):
        """One FFTW plan for every run (a plan measured anew may round differently)."""
        return ["-fft_wisdom", os.path.join(cls.tmp, "fftw_wisdom")]

    def steady(self, out):
        """Rate (Hz, from the angle) and the torque the rod takes, over the last WINDOW."""
        table = rows(out)
        return (angle_rate(table, T_END - WINDOW, T_END),
                mean(table, "motor_torque", T_END - WINDOW, T_END))

    def test_constant_torque_turns_at_the_prescribed_rate(self):
        out = self.continue_with("torque", ["-rod_motor_law", "torque", "-rod_motor_torque",
                                            repr(self.torque)])
        rate, torque = self.steady(out)
        self.assertAlmostEqual(rate / 100, 1, delta=0.01, msg=f"rate {rate} Hz")
        self.assertAlmostEqual(torque / self.torque, 1, delta=0.01)

    def check_on_curve(self, out, stall, knee, zero_load, expected_rate):
        rate, torque = self.steady(out)
        curve = stall if rate <= knee else stall * (zero_load - rate) / (zero_load - knee)
        self.assertAlmostEqual(torque / curve, 1, delta=0.01,
                               msg=f"({rate} Hz, {torque}) off the curve ({curve})")
        self.assertAlmostEqual(rate / expected_rate, 1, delta=0.01, msg=f"rate {rate} Hz")
        self.assertAlmostEqual(float(rows(out)[-1]["motor_frequency"]) / rate, 1, delta=0.05)

    def test_curve_falling_branch(self):
        # A line from 2 T at rest to 0 at 200 Hz meets the load line (T at 100 Hz) at 100 Hz.
        law = ["-rod_motor_law", "curve", "-rod_motor_stall_torque", repr(2 * self.torque),
               "-rod_motor_knee_frequency", "0", "-rod_motor_zero_load_frequency", "200"]
        self.check_on_curve(self.continue_with("curve_falling", law), 2 * self.torque, 0, 200,
                            100)

    def test_curve_plateau(self):
        # The stall torque T up to 150 Hz: the rod turns at 100 Hz on the plateau.
        law = ["-rod_motor_law", "curve", "-rod_motor_stall_torque", repr(self.torque),
               "-rod_motor_knee_frequency", "150", "-rod_motor_zero_load_frequency", "300"]
        self.check_on_curve(self.continue_with("curve_plateau", law), self.torque, 150, 300,
                            100)

    def check_restart(self, name, law):
        t_end = T_SPIN_UP + 0.004
        whole = self.continue_with(name + "_whole", law, t_end,
                                   ["-checkpoint_interval", "0.001", *self.wisdom()])
        self.assertEqual(flagella_run.read_status(whole)["status"], "finished")
        # The first checkpoint, at 0.101 s (the interval counts from t = 0).
        first = min((f for f in os.listdir(whole) if f.startswith("checkpoint_")),
                    key=lambda f: int(f[len("checkpoint_"):-len(".h5")]))
        step = int(first[len("checkpoint_"):-len(".h5")])
        second = self.run_case(name + "_second", [*law, "-restart", os.path.join(whole, first),
                                                  "-ts_max_time", repr(t_end), *self.wisdom()])
        after = lambda out: [r for r in rows(out) if int(r["step"]) > step]
        self.assertGreater(len(after(whole)), 2)
        self.assertEqual(after(whole), after(second))

    def test_restart_rate(self):
        self.check_restart("restart_rate", [])

    def test_restart_torque(self):
        self.check_restart("restart_torque", ["-rod_motor_law", "torque", "-rod_motor_torque",
                                              repr(0.8 * self.torque)])

    def test_restart_curve(self):
        self.check_restart("restart_curve",
                           ["-rod_motor_law", "curve", "-rod_motor_stall_torque",
                            repr(2 * self.torque), "-rod_motor_zero_load_frequency", "200"])


def helix_tilt(out, t0):
    """Mean angle (rad) between the motor axis (z) and the principal axis of the distal half's
    nodes over the outputs from t0."""
    tilts = []
    for t, path in flagella_run.read_pvd(os.path.join(out, "rods.pvd")):
        if t < t0 - 1e-9:
            continue
        reader = vtk.vtkXMLPolyDataReader()
        reader.SetFileName(path)
        reader.Update()
        X = vtk_to_numpy(reader.GetOutput().GetPoints().GetData())
        distal = X[len(X) // 2:] - X[len(X) // 2:].mean(axis=0)
        axis = np.linalg.svd(distal, full_matrices=False)[2][0]
        tilts.append(math.acos(min(1.0, abs(axis[2]))))
    return sum(tilts) / len(tilts)


class Hook(unittest.TestCase):
    def test_softer_hook_tilts_the_helix_more(self):
        tmp = tempfile.mkdtemp(prefix="flagella_hook_")
        try:
            tilt = {}
            for name, modulus in (("stiff", "3.5e-3"), ("soft", "3.5e-5")):
                out = os.path.join(tmp, name)
                flagella_run.run([FLAGELLA, "-options_file", "options/quick_single_ccw.opts",
                                  *SPLIT, "-ts_max_time", "0.03", "-rod_hook_length",
                                  "0.3", "-rod_hook_a1", modulus, "-rod_hook_a2", modulus,
                                  "-output_dir", out], out)
                tilt[name] = helix_tilt(out, 0.02)
            # Measured: 0.107 and 0.163 rad (1.5x).
            self.assertGreater(tilt["soft"], 1.25 * tilt["stiff"], msg=str(tilt))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    FLAGELLA = os.path.abspath(sys.argv.pop(1))
    unittest.main()

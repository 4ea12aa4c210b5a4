#!/usr/bin/python3
"""The bundling criterion of postprocess/reproduce.py (bundling()) on synthetic pairs.csv rows:
every outcome, the measured lifetimes and crossings, and the edges of its thresholds.

    /usr/bin/python3 tests/test_bundling.py [-v]

The outputs are H = 2^-10 s apart (about the 1 ms of reproduce.py), so that a stretch of k
outputs lasts exactly k H and the thresholds set to multiples of H are met exactly. Bundled
outputs have separation 0.5 um and linking number 2, the others separation 2 um (linking 2).
"""
import argparse
import math
import os
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "postprocess"))
from reproduce import add_bundling_arguments, bundling  # noqa: E402

H = 2.0 ** -10  # s between outputs


def criterion(**thresholds):
    """The criterion's arguments: reproduce.py's defaults, with some set."""
    parser = argparse.ArgumentParser()
    add_bundling_arguments(parser)
    args = parser.parse_args([])
    for name, value in thresholds.items():
        setattr(args, name, value)
    return args


def pairs(separation, linking):
    """pairs.csv rows (strings, as csv.DictReader gives them) of outputs k H, k = 0, 1, ..."""
    return [{"step": str(10 * k), "time": repr(k * H), "rod_a": "0", "rod_b": "1",
             "distal_separation": repr(s), "linking_number": repr(lk), "tip_phase": "0.0"}
            for k, (s, lk) in enumerate(zip(separation, linking))]


def stretches(n, *spans):
    """n outputs, bundled at the k in one of the spans [a, b) (b None: to the end)."""
    on = [any(a <= k < (n if b is None else b) for a, b in spans) for k in range(n)]
    return pairs([0.5 if b else 2.0 for b in on], [2.0] * n)


class Outcomes(unittest.TestCase):
    def check(self, rows, outcome, first, longest, args=None):
        r = bundling(rows, args or criterion())
        self.assertEqual(r["outcome"], outcome)
        if first is None:
            self.assertIsNone(r["first_bundled"])
        else:
            self.assertEqual(r["first_bundled"], first * H)
        self.assertEqual(r["longest_bundled"], longest * H)
        return r

    def test_defaults(self):
        args = criterion()
        self.assertEqual((args.bundle_separation, args.bundle_linking, args.final_window,
                          args.min_lifetime), (1.0, 0.5, 0.1, 0.02))

    def test_bundle(self):  # bundled from output 100 to the end (output 511)
        r = self.check(stretches(512, (100, None)), "bundle", 100, 411)
        self.assertEqual(r["final_fraction_bundled"], 1.0)
        self.assertEqual(r["crossings"], 0)
        self.assertIsNone(r["first_crossing"])

    def test_no_bundle(self):
        r = self.check(stretches(512), "no bundle", None, 0)
        self.assertEqual(r["final_fraction_bundled"], 0.0)

    def test_transient_bundle(self):  # the lifetime: the longest of the bundled stretches
        self.check(stretches(512, (100, 200)), "transient bundle", 100, 100)
        self.check(stretches(512, (50, 80), (100, 200), (300, 340)), "transient bundle", 50, 100)

    def test_too_short(self):  # 20 H = 0.0195 s < --min-lifetime 0.02 s < 21 H
        self.check(stretches(512, (100, 120), (300, 320)), "no bundle", 100, 20)
        self.check(stretches(512, (100, 121)), "transient bundle", 100, 21)

    def test_bundle_forming_late(self):
        # bundled at 32 of the 103 outputs of the last 0.1 s, for 31 H = 0.030 s up to the end
        r = self.check(stretches(512, (480, None)), "bundle forming", 480, 31)
        self.assertEqual(r["final_fraction_bundled"], 32 / 103)
        self.check(stretches(512, (495, None)), "no bundle", 495, 16)  # 0.016 s: too short
        self.check(stretches(512, (100, 200), (495, None)), "transient bundle", 100, 100)
        self.check(stretches(512, (100, 110), (480, None)), "bundle forming", 100, 31)

    def test_stopped_early(self):  # a run that ends at 60 H = 0.059 s, before --final-window
        self.check(stretches(61, (30, None)), "bundle forming", 30, 30)
        self.check(stretches(61, (3, None)), "bundle", 3, 57)  # 58 of 61 outputs
        self.check(stretches(61, (10, 40)), "transient bundle", 10, 30)

    def test_separation_threshold(self):  # bundled only below it
        n = 200
        self.check(pairs([1.0] * n, [2.0] * n), "no bundle", None, 0)
        self.check(pairs([math.nextafter(1.0, 0.0)] * n, [2.0] * n), "bundle", 0, n - 1)
        args = criterion(bundle_separation=0.25)
        self.check(pairs([0.25] * n, [2.0] * n), "no bundle", None, 0, args)
        self.check(pairs([0.125] * n, [2.0] * n), "bundle", 0, n - 1, args)

    def test_linking_threshold(self):  # bundled only above it in magnitude, either handedness
        n = 200
        for sign in (1, -1):
            self.check(pairs([0.5] * n, [sign * 0.5] * n), "no bundle", None, 0)
            self.check(pairs([0.5] * n, [sign * math.nextafter(0.5, 1.0)] * n), "bundle", 0, n - 1)
            args = criterion(bundle_linking=1.5)
            self.check(pairs([0.5] * n, [sign * 1.5] * n), "no bundle", None, 0, args)
            self.check(pairs([0.5] * n, [sign * 1.75] * n), "bundle", 0, n - 1, args)

    def test_min_lifetime_threshold(self):  # a stretch of exactly --min-lifetime counts
        args = criterion(min_lifetime=32 * H)
        self.check(stretches(512, (100, 132)), "transient bundle", 100, 32, args)
        self.check(stretches(512, (100, 131)), "no bundle", 100, 31, args)
        self.check(stretches(512, (480, None)), "no bundle", 480, 31, args)
        self.check(stretches(513, (480, None)), "bundle forming", 480, 32, args)

    def test_final_window_threshold(self):  # "bundle" at >= 90 % of its outputs
        args = criterion(final_window=19 * H)  # the last 20 outputs
        r = self.check(stretches(200, (0, 180), (182, None)), "bundle", 0, 180, args)
        self.assertEqual(r["final_fraction_bundled"], 18 / 20)
        r = self.check(stretches(200, (0, 180), (183, None)), "transient bundle", 0, 180, args)
        self.assertEqual(r["final_fraction_bundled"], 17 / 20)

    def test_final_means(self):  # of the outputs of the last --final-window only
        n = 512  # the last 0.1 s: outputs 409 to 511
        separation = [0.25 if k < 409 else 0.75 for k in range(n)]
        linking = [-2.0 if k < 409 else -3.0 for k in range(n)]
        r = self.check(pairs(separation, linking), "bundle", 0, n - 1)
        self.assertAlmostEqual(r["final_separation"], 0.75, places=12)
        self.assertAlmostEqual(r["final_linking"], -3.0, places=12)
        self.assertEqual(r["crossings"], 1)  # -2 to -3 between outputs 408 and 409
        self.assertEqual(r["first_crossing"], 409 * H)

    def test_crossings(self):  # jumps of the linking number by more than 0.5 between outputs
        linking = [2.0] * 10 + [2.75] * 10 + [3.25] * 10 + [2.25] * 10  # +0.75, +0.5, -1.0
        r = self.check(pairs([0.5] * 40, linking), "bundle", 0, 39)
        self.assertEqual(r["crossings"], 2)
        self.assertEqual(r["first_crossing"], 10 * H)


if __name__ == "__main__":
    unittest.main()

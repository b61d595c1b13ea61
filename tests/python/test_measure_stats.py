"""The bpy-free half of Measure (addon/pure/measure.py): statistics against hand-computed values, the
automatic colour range, the report's millimetres, the colour maps' ends, and the histogram and
legend pictures (valid PNG, drawn); and the module's calls over several pairs, which give the
values of one call per pair."""

import json
import math
import os
import sys
import tempfile
import unittest

import pngcheck

STAGED = os.path.join(os.environ.get("STRATA_BUILD_DIR", "build"), "strata")
sys.path.insert(0, os.path.join(STAGED, "pure"))
sys.path.insert(0, STAGED)  # the native module, beside the add-on's package
import measure  # noqa: E402  (the staged add-on's module, imported as a plain module)
import _strata  # noqa: E402


class StatisticsTest(unittest.TestCase):
    def test_percentiles_interpolate_between_ranks_and_nans_are_counted_not_used(self):
        stats = measure.statistics([4.0, math.nan, 1.0, 3.0, 2.0, 5.0, math.nan], scale=10.0)
        self.assertEqual(stats["vertex_count"], 7)
        self.assertEqual(stats["no_hit"], 2)
        self.assertEqual((stats["min"], stats["median"], stats["max"], stats["mean"]), (10.0, 30.0, 50.0, 30.0))
        self.assertAlmostEqual(stats["p5"], 12.0)  # rank 0.2 between 10 and 20
        self.assertAlmostEqual(stats["p95"], 48.0)

    def test_no_values_at_all_gives_nan_stats_and_null_json(self):
        stats = measure.statistics([math.nan, math.nan])
        self.assertTrue(math.isnan(stats["median"]))
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "r.json")
            measure.write_report(path, measure.report("THICKNESS", [
                {"layer": "A", "reference": "B", "stats": {"strata_thickness": stats}}], 1000.0))
            with open(path) as handle:
                data = json.load(handle)
        self.assertIsNone(data["pairs"][0]["strata_thickness"]["median"])
        self.assertEqual(data["pairs"][0]["strata_thickness"]["no_hit"], 2)

    def test_report_converts_scene_units_to_millimetres_but_not_counts(self):
        stats = measure.statistics([0.002, 0.004])
        data = measure.report("CHANGE", [{"layer": "A", "reference": "B", "stats": {"strata_change": stats}}], 1000.0)
        entry = data["pairs"][0]["strata_change"]
        self.assertAlmostEqual(entry["median"], 3.0)
        self.assertEqual(entry["vertex_count"], 2)
        self.assertEqual((data["measure"], data["unit"]), ("change", "mm"))

    def test_auto_range_spans_percentiles_and_change_is_symmetric_about_zero(self):
        a, b = measure.statistics([1.0, 2.0, 3.0]), measure.statistics([-5.0, 0.0, 0.5])
        lo, hi = measure.auto_range([a], "THICKNESS")
        self.assertAlmostEqual(lo, 1.1)
        self.assertAlmostEqual(hi, 2.9)
        lo, hi = measure.auto_range([b], "CHANGE")
        self.assertAlmostEqual(lo, -hi)
        self.assertAlmostEqual(hi, 4.5)
        lo, hi = measure.auto_range([measure.statistics([0.4, 0.4])], "THICKNESS")
        self.assertLess(lo, 0.4)
        self.assertGreater(hi, 0.4)


class PicturesTest(unittest.TestCase):
    def test_colour_maps_end_at_their_tables_ends_and_the_image_has_a_no_value_row(self):
        self.assertEqual(measure.color_at("THICKNESS", 0.0), measure.VIRIDIS[0])
        self.assertEqual(measure.color_at("THICKNESS", 2.0), measure.VIRIDIS[-1])
        self.assertEqual(measure.color_at("CHANGE", 0.5), measure.RDBU[8])  # the diverging map's neutral middle
        pixels = measure.map_image_pixels("CHANGE", 8)
        self.assertEqual(len(pixels), 8 * 2 * 4)
        self.assertEqual(tuple(round(v * 255) for v in pixels[8 * 4 : 8 * 4 + 3]), measure.NO_VALUE)

    def test_histogram_is_a_drawn_png(self):
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "h.png")
            values = [math.sin(i) * 2.0 for i in range(5000)] + [math.nan] * 3
            measure.write_atomically(path, measure.histogram_png(values, "CHANGE", (-2.0, 2.0)))
            width, height, _ = pngcheck.read_png(path)
            self.assertEqual((width, height), (640, 360))
            self.assertTrue(pngcheck.looks_drawn(path))

    def test_legend_overlays_the_top_right_corner_of_a_bottom_first_image(self):
        canvas = measure.legend_canvas("THICKNESS", (0.0, 4.0), height=60)
        width, height = canvas.width + 30, 100
        pixels = [0.0] * (width * height * 4)
        measure.overlay(pixels, width, height, canvas, margin=12)
        top_right = 4 * ((height - 13) * width + width - 13)
        bottom_left = 4 * (2 * width + 2)
        self.assertEqual(pixels[top_right + 3], 1.0)
        self.assertEqual(pixels[bottom_left + 3], 0.0)

    def test_values_are_short_in_the_pictures(self):
        self.assertEqual(measure.format_value(4.0), "4.00")
        self.assertEqual(measure.format_value(-0.0123), "-0.0123")
        self.assertEqual(measure.format_value(123.4), "123")


class PairsCallTest(unittest.TestCase):
    """measure_thickness_pairs / measure_change_pairs (the add-on's thickness uses the first)."""

    @classmethod
    def setUpClass(cls):
        from array import array

        cls.plates = []
        for layer in range(3):
            poly = _strata.sample_plate(layer, 0)
            sizes = poly["face_sizes"]
            starts = array("i", [sum(sizes[:i]) for i in range(len(sizes))])
            cls.plates.append(_strata.prepare_mesh(poly["positions"], poly["loop_vertices"], starts, sizes,
                                                   normals=False))

    def test_both_pairs_in_one_call_give_the_values_of_one_call_per_pair_bit_for_bit(self):
        p = self.plates
        thickness = _strata.measure_thickness_pairs([{"mesh": p[0], "inner": p[1]}, {"mesh": p[1], "inner": p[2]}])
        change = _strata.measure_change_pairs([{"mesh": p[0], "reference": p[1]}, {"mesh": p[1], "reference": p[2]}])
        self.assertEqual(len(thickness), 2)
        for i in range(2):
            single = _strata.measure_thickness(p[i], p[i + 1])
            self.assertEqual(bytes(thickness[i]["closest"]), bytes(single["closest"]))
            self.assertEqual(bytes(thickness[i]["along_normal"]), bytes(single["along_normal"]))
            self.assertEqual(thickness[i]["no_hit"], single["no_hit"])
            self.assertEqual(bytes(change[i]), bytes(_strata.measure_change(p[i], p[i + 1])))
            self.assertGreater(min(thickness[i]["closest"]), 0.0)  # the plates are nested, not touching

    def test_a_bad_pair_is_named_and_nothing_is_returned(self):
        p = self.plates
        with self.assertRaises(_strata.Error) as caught:
            _strata.measure_thickness_pairs([{"mesh": p[0], "inner": p[1]}, {"mesh": p[1], "inner": "Core"}])
        self.assertIn("pairs[1].inner", str(caught.exception))
        with self.assertRaises(_strata.Error) as caught:
            _strata.measure_change_pairs([{"mesh": p[0], "reference": p[1], "colour": 1}])
        self.assertIn("pairs[0]", str(caught.exception))
        self.assertIn("colour", str(caught.exception))
        self.assertEqual(_strata.measure_thickness_pairs([]), [])


if __name__ == "__main__":
    unittest.main()

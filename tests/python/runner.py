"""Runs tests/python/test_*.py: tests of code and files that need no Blender.

    python3 tests/python/runner.py [--build DIR] [--results FILE] [-k SUBSTRING]

The bpy-free add-on modules are importable from the staged build (STRATA_BUILD_DIR/strata/pure,
put on sys.path as plain modules). Exits 1 when a test fails.
"""

import argparse
import json
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    parser = argparse.ArgumentParser(prog="runner.py")
    parser.add_argument("--build", default=os.path.join(HERE, "..", "..", "build"))
    parser.add_argument("--results", default=None)
    parser.add_argument("-k", dest="pattern", default=None)
    args = parser.parse_args()
    os.environ["STRATA_BUILD_DIR"] = os.path.abspath(args.build)
    sys.path.insert(0, HERE)
    suite = unittest.TestLoader().discover(HERE, pattern="test_*.py", top_level_dir=HERE)

    def flat(s):
        for t in s:
            if isinstance(t, unittest.TestSuite):
                yield from flat(t)
            elif args.pattern is None or args.pattern in t.id():
                yield t

    result = unittest.TextTestRunner(verbosity=2, stream=sys.stdout).run(unittest.TestSuite(flat(suite)))
    failed = len(result.failures) + len(result.errors) + len(result.unexpectedSuccesses)
    skipped = len(result.skipped)
    passed = result.testsRun - failed - skipped
    print(f"python runner: {passed} passed, {failed} failed, {skipped} skipped")
    if args.results:
        with open(args.results, "w", encoding="utf-8") as handle:
            json.dump({"passed": passed, "failed": failed, "skipped": skipped}, handle)
    return 1 if failed or result.testsRun == 0 else 0


if __name__ == "__main__":
    sys.exit(main())

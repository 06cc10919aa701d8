"""ctest's entry: the client's unittest suite against a real server.

    python3 run_tests.py                      numpy and pandas as installed (CI: required)
    python3 run_tests.py --without numpy,pandas,matplotlib
                                              as on a machine without them: their
                                              imports fail, the client must still work

Exits 77 (ctest's skip) when numpy or pandas is missing for the first form,
unless MECANUM_REQUIRE_NOTEBOOK=1 (CI), where that is a failure.
"""
import importlib.abc
import os
import sys
import unittest


class _Blocked(importlib.abc.MetaPathFinder):
    def __init__(self, names):
        self.names = names

    def find_spec(self, fullname, path=None, target=None):
        if fullname.split(".")[0] in self.names:
            raise ModuleNotFoundError(f"No module named {fullname!r} (blocked by the test)", name=fullname)
        return None


def main():
    args = sys.argv[1:]
    blocked = set()
    if args[:1] == ["--without"]:
        blocked = set(args[1].split(","))
        sys.meta_path.insert(0, _Blocked(blocked))
    else:
        missing = [m for m in ("numpy", "pandas") if not _importable(m)]
        if missing:
            why = f"{', '.join(missing)} missing (scripts/setup.sh test installs python3-numpy, python3-pandas)"
            if os.environ.get("MECANUM_REQUIRE_NOTEBOOK") == "1":
                print(f"python client tests: FAIL: {why}", file=sys.stderr)
                return 1
            print(f"python client tests: SKIPPED: {why}", file=sys.stderr)
            return 77
    here = os.path.dirname(os.path.abspath(__file__))
    sys.path[:0] = [here, os.path.dirname(here)]
    os.environ["PYCLIENT_BLOCKED"] = ",".join(sorted(blocked))
    suite = unittest.defaultTestLoader.loadTestsFromName("test_client")
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    return 0 if result.wasSuccessful() and result.testsRun > 0 else 1


def _importable(name):
    try:
        __import__(name)
        return True
    except ImportError:
        return False


if __name__ == "__main__":
    sys.exit(main())

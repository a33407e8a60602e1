"""Where the default test suite's time goes: per test file and the slowest tests.

    python benchmarks/suite_durations.py [--top 30] [--xml FILE] [-- <extra pytest args>]

Runs README's test command (``pytest -q``, with the project's addopts: one process per
core) writing a JUnit XML, then prints two tables from it: seconds per test file (setup,
call and teardown of its tests summed, so a module's trained fixture counts where it is
built) with its share of the total, and the ``--top`` slowest tests. ``--xml FILE`` reads an
XML written before instead of running the suite. With N processes the wall time is about
the total over N. Run it on a fresh clone with nothing else running; its result for a
commit goes into the closing note, not into an assert.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ElementTree
from collections import defaultdict
from pathlib import Path


def read_cases(xml: Path) -> list[tuple[str, str, float, str]]:
    """``(file, test, seconds, outcome)`` of every test case in a JUnit XML."""
    cases = []
    for case in ElementTree.parse(xml).getroot().iter("testcase"):
        module = case.get("classname", "").split(".")
        # classname is tests.test_x or tests.test_x.TestClass
        file = next((f"{'/'.join(module[:i + 1])}.py" for i, part in enumerate(module) if part.startswith("test_")),
                    case.get("file") or case.get("classname", "?"))
        outcome = "skipped" if case.find("skipped") is not None else (
            "failed" if case.find("failure") is not None or case.find("error") is not None else "passed")
        cases.append((file, case.get("name", "?"), float(case.get("time", 0.0)), outcome))
    return cases


def tables(cases: list[tuple[str, str, float, str]], top: int) -> str:
    """The per-file and slowest-test tables, as Markdown."""
    total = sum(seconds for _, _, seconds, _ in cases) or 1.0
    per_file: dict[str, list[float]] = defaultdict(list)
    for file, _, seconds, _ in cases:
        per_file[file].append(seconds)
    lines = [f"{len(cases)} tests, {total:.0f} s summed over the processes", "",
             "| test file | tests | seconds | share |", "|---|---|---|---|"]
    for file, times in sorted(per_file.items(), key=lambda item: -sum(item[1])):
        lines.append(f"| {file} | {len(times)} | {sum(times):.1f} | {100 * sum(times) / total:.1f}% |")
    lines += ["", f"| slowest {top} tests | seconds |", "|---|---|"]
    for file, name, seconds, outcome in sorted(cases, key=lambda case: -case[2])[:top]:
        lines.append(f"| {file}::{name}{'' if outcome == 'passed' else f' ({outcome})'} | {seconds:.1f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=30, help="how many of the slowest tests (default 30)")
    parser.add_argument("--xml", type=Path, help="read this JUnit XML instead of running the suite")
    parser.add_argument("pytest_args", nargs="*", help="after --: extra arguments for pytest")
    args = parser.parse_args()
    if args.top < 1:
        parser.error("--top must be >= 1")
    xml = args.xml
    if xml is None:
        xml = Path(tempfile.mkdtemp()) / "suite.xml"
        start = time.perf_counter()
        result = subprocess.run([sys.executable, "-m", "pytest", "-q", f"--junitxml={xml}", *args.pytest_args])
        print(f"pytest exited {result.returncode} after {time.perf_counter() - start:.0f} s wall")
    elif not xml.is_file():
        parser.error(f"--xml {xml}: not a file (give the JUnit XML a pytest --junitxml run wrote)")
    try:
        cases = read_cases(xml)
    except ElementTree.ParseError as error:
        parser.error(f"--xml {xml}: not a JUnit XML ({error})")
    print(tables(cases, args.top))


if __name__ == "__main__":
    main()

"""The fuzzer (``fuzz_fmi.py``) against the packaged FMUs, as part of the test suite.

``SCARA_FUZZ_SEEDS`` sets the number of seeds (default 400: per FMU, 400 sequences of
random and adversarial calls and 100 sequences of 40 mutated serialized states, each
sequence in its own forked process). ``SCARA_FUZZ_FIRST_SEED`` shifts them. A longer run:
``SCARA_FUZZ_SEEDS=4000 bash tools/test.sh``, or
``python tests/python/fuzz_fmi.py --dir DIR --seeds 4000``.

The fuzzer runs in a process of its own, without fmpy and numpy, so that forking a child
per sequence stays cheap.
"""

import json
import os
import pathlib
import subprocess
import sys

SEEDS = int(os.environ.get("SCARA_FUZZ_SEEDS", "400"))
FIRST = int(os.environ.get("SCARA_FUZZ_FIRST_SEED", "0"))
FUZZER = pathlib.Path(__file__).with_name("fuzz_fmi.py")


def test_random_and_adversarial_calls_and_mutated_states_break_no_guarantee(fmu_dir):
    run = subprocess.run(
        [sys.executable, str(FUZZER), "--dir", str(fmu_dir), "--seeds", str(SEEDS),
         "--first-seed", str(FIRST)],
        capture_output=True, text=True, timeout=3600)
    lines = run.stdout.splitlines()
    assert lines, run.stderr
    totals = json.loads(lines[0])
    print(f"fuzz ({SEEDS} seeds from {FIRST}): {lines[0]}", file=sys.stderr)
    failures = [line for line in lines[1:] if line.startswith("FAIL")]
    assert run.returncode == 0 and not failures, "\n".join(failures[:20]) or run.stderr
    models, per_seed_states = 4, sum(1 for s in range(FIRST, FIRST + SEEDS) if s % 4 == 0)
    assert totals["sequences"] == models * (SEEDS + per_seed_states)
    # The run reached what it is meant to: errors, successes, accepted and refused states.
    assert totals["statuses"][0] > 0 and totals["statuses"][3] > 0
    assert 0 < totals["states_accepted"] < totals["states_tried"]

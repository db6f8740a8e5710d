"""scripts/evaluate.py's command line: the seeds it runs."""

import argparse
import importlib.util
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "evaluate_script", Path(__file__).parents[1] / "scripts" / "evaluate.py")
evaluate_script = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(evaluate_script)


def test_seed_list_parses_and_rejects_bad_input():
    assert evaluate_script.seed_list("1,2,4") == [1, 2, 4]
    assert evaluate_script.seed_list("7") == [7]
    with pytest.raises(argparse.ArgumentTypeError, match="comma-separated integers"):
        evaluate_script.seed_list("1,x")
    with pytest.raises(argparse.ArgumentTypeError, match="non-negative"):
        evaluate_script.seed_list("3,-1")


def test_seeds_override_first_seed_and_episodes():
    args = argparse.Namespace(seeds=None, seed=5, episodes=3)
    assert evaluate_script.seeds_of(args) == [5, 6, 7]
    args.seeds = [9, 2]
    assert evaluate_script.seeds_of(args) == [9, 2]

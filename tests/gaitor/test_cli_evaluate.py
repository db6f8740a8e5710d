"""scripts/evaluate.py's command line (:mod:`gaitor.cli.evaluate`): the seeds it runs."""

import argparse

import pytest

from gaitor.cli import evaluate as evaluate_script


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


def test_policy_config_json_is_parsed_and_bad_input_rejected():
    assert evaluate_script.json_dict('{"stance_threshold": 0.6}') == {"stance_threshold": 0.6}
    with pytest.raises(argparse.ArgumentTypeError, match="JSON object"):
        evaluate_script.json_dict("{stance_threshold: 0.6}")
    with pytest.raises(argparse.ArgumentTypeError, match="JSON object"):
        evaluate_script.json_dict("[0.6]")


def test_policy_config_reaches_the_gaitor_policy():
    args = argparse.Namespace(checkpoint=None, policy_config={
        "stance_threshold": 0.6, "encoder_stages": 8, "wbc": {"swing_weight": 10}})
    make_policy, label = evaluate_script.policy_factory("gaitor", args)
    policy = make_policy()
    assert label == "gaitor"
    assert policy.config.stance_threshold == 0.6
    assert policy.config.encoder_stages == 8
    assert policy.config.wbc.swing_weight == 10.0
    # the fields not named keep the shipped settings
    assert policy.config.wbc.dynamic_com_kd_xy == 12.0
    assert policy.config.unload_s == 0.04


def test_the_command_line_starts_without_torch():
    # an expert-only evaluation needs no torch (gaitor's package imports it on first use)
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", "import sys, gaitor.cli.evaluate; "
                           "print('torch' in sys.modules)"], capture_output=True, text=True)
    assert done.stdout.strip() == "False", done.stderr


def test_an_episode_shorter_than_the_tracking_skip_gives_strict_json_with_null(tmp_path):
    import json
    import math

    out = tmp_path / "report.json"
    evaluate_script.main(["--controller", "expert", "--planner", "heuristic", "--episodes", "1",
                          "--terrain", "flat", "--max-seconds", "0.5", "--json", str(out)])
    text = out.read_text()
    report = json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in the report"))
    assert report["tracking_rmse_rad"] is None  # not measured: the 1 s skip is longer
    assert report["episodes_run"] == 1 and report["success_rate"] == 1.0  # flat: no fall
    assert evaluate_script.report_json({"a": [math.nan, 1.5, math.inf], "b": {"c": -math.inf}}) \
        == json.dumps({"a": [None, 1.5, None], "b": {"c": None}}, indent=2)


def test_expert_config_reaches_the_expert_and_bad_overrides_are_refused(capsys):
    from gaitor.cli import sweep as sweep_script

    args = argparse.Namespace(gait="trot", planner="heuristic", expert_config={
        "slip": {"slippery_friction": 0.3}, "max_corrected_speed_mps": None,
        "cadence_schedule": {}})
    make_policy, label = evaluate_script.policy_factory("expert", args)
    expert = make_policy()
    assert label == "expert (heuristic footsteps)"
    assert expert.config.slip.slippery_friction == 0.3
    assert expert.slip.config.slippery_friction == 0.3
    assert expert.config.max_corrected_speed_mps is None
    assert expert.config.cadence_schedule.speeds_mps == (0.3, 0.5)
    assert expert.config.slip.speed_mps == 0.2  # the fields not named keep their defaults
    for argv, message in (
            (["--expert-config", '{"slip": {"speed": 1}}'], "unknown field"),
            (["--expert-config", '{"replan_ticks": 2.5}'], "expected int like 8, got 2.5"),
            (["--expert-config", '{"slip": {"speed_mps": NaN}}'], "must be a finite number"),
            (["--controller", "gaitor", "--expert-config", "{}"], "add expert to --controller")):
        with pytest.raises(SystemExit) as exit_:
            sweep_script.parse_args(argv)
        assert exit_.value.code == 2
        assert message in capsys.readouterr().err

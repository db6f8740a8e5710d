"""DAgger's collection (gaitor.dagger): where the expert takes over, the episodes it writes,
and the training windows they give."""

import json

import numpy as np
import pytest

from expert.dataset import EpisodeTask, GenerationConfig, generate
from expert.gaits import CRAWL, PACE, TROT
from gaitor.dagger import (
    PHASE_SHIFT_ATTR,
    DaggerRunner,
    HandoverRules,
    Probe,
    handover_tick,
    holdable_phase_shift,
    teacher_seconds,
)
from gaitor.data import TEACHER_ATTR, WindowConfig, load_dataset, window_ends
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.dataset import DatasetReader
from gaitor_env.dataset.replay import replay_dataset
from gaitor_env.errors import DatasetError
from gaitor_env.gaits import GAIT_TABLE
from gaitor_env.terrain import TerrainSpec

CADENCE = 1 / 0.72
CADENCE_PACE = GAIT_TABLE["pace"].cadence_hz


def _probe(ticks: int, fell_at: int | None, contacts_follow_schedule: bool = True,
           gait=TROT, contacts_lag: float = 0.0) -> Probe:
    """Gaitor's clock at the trot's cadence; its feet follow ``gait``'s schedule
    ``contacts_lag`` cycles behind the clock (or the opposite of it)."""
    phase = (np.arange(ticks) * CADENCE * CONTROL_DT_S) % 1.0
    contact = np.array([gait.in_stance((p - contacts_lag) % 1.0) for p in phase])
    if not contacts_follow_schedule:
        contact = ~contact
    tilt = np.zeros(ticks)
    tilt[ticks // 2] = 0.3  # the nearest miss, half-way
    label = {"trot": 1.0, "crawl": 0.0, "pace": -1.0}[gait.name]
    return Probe(phase, contact, np.full(ticks, label), fell_at,
                 "tilt" if fell_at else "success", tilt)


def _task(seed: int = 3, seconds: float = 3.0) -> EpisodeTask:
    return EpisodeTask(index=0, seed=seed, gait="trot",
                       terrain=TerrainSpec.flat(goal_x=1000.0).to_dict(),
                       commands=[{"t": 0.0, "vx": 0.5, "vy": 0.0, "yaw_rate": 0.0, "gait": 1.0}],
                       seconds=seconds, planner="heuristic")


def _holdable(probe: Probe, handover: tuple[int, float], rules: HandoverRules,
              gait=TROT) -> bool:
    k, shift = handover
    phase = (probe.phase[k] + shift) % 1.0
    return bool((probe.contact[k] == gait.in_stance(phase)).all()
                and gait.swing_progress(phase).max() <= rules.max_swing_progress
                and abs(shift) <= rules.max_phase_shift)


@pytest.mark.parametrize("seed", range(8))
def test_the_expert_takes_over_before_the_fall_where_its_legs_can_hold(seed):
    rules = HandoverRules(before_fall_s=(0.3, 1.0), search_back_s=0.25)
    probe = _probe(4000, fell_at=3000)
    handover = handover_tick(probe, _task(seed), rules)
    ticks = lambda s: int(round(s / CONTROL_DT_S))  # noqa: E731
    assert 3000 - ticks(1.0) - ticks(0.25) <= handover[0] <= 3000 - ticks(0.3)
    assert _holdable(probe, handover, rules) and handover[1] == 0.0
    # the tick is drawn from the task's seed: the same task, the same tick
    assert handover_tick(probe, _task(seed), rules) == handover


def test_without_a_fall_the_takeover_leaves_the_teacher_its_time():
    rules = HandoverRules(min_prefix_s=1.0, teacher_s=5.0)
    probe = _probe(4000, fell_at=None)
    picks = {handover_tick(probe, _task(seed), rules) for seed in range(20)}
    assert len(picks) > 10  # drawn, not fixed
    assert all(400 - 100 <= h[0] <= 4000 - 2000 and _holdable(probe, h, rules) for h in picks)


def test_without_a_fall_max_tilt_takes_over_before_the_nearest_miss():
    rules = HandoverRules(without_fall="max_tilt", before_fall_s=(0.3, 1.0))
    probe = _probe(4000, fell_at=None)
    for seed in range(8):
        handover = handover_tick(probe, _task(seed), rules)
        assert 2000 - 400 - 100 <= handover[0] <= 2000 - 120 and _holdable(probe, handover, rules)


def test_max_tilt_skips_a_tilt_too_early_to_take_over_before():
    rules = HandoverRules(without_fall="max_tilt", min_prefix_s=1.0)
    probe = _probe(4000, fell_at=None)
    probe.tilt[100] = 1.0  # the start's sway: before min_prefix_s
    for seed in range(4):
        t0, _ = handover_tick(probe, _task(seed), rules)
        assert 2000 - 400 - 100 <= t0 <= 2000 - 120


def test_no_takeover_where_contacts_never_agree_or_the_run_is_too_short():
    rules = HandoverRules()
    assert handover_tick(_probe(4000, 3000, contacts_follow_schedule=False), _task(),
                         rules) is None
    assert handover_tick(_probe(2000, fell_at=None), _task(), rules) is None  # 5 s + 1 s > 5 s


@pytest.mark.parametrize("gait", [TROT, CRAWL, PACE], ids=lambda g: g.name)
def test_the_expert_clock_starts_at_the_nearest_phase_the_contacts_follow(gait):
    """Feet 0.1 cycles behind Gaitor's clock: few hand-overs at its phase, more at the nearest
    phase within the allowed shift whose schedule the contacts follow."""
    probe = _probe(4000, 3000, gait=gait, contacts_lag=0.1)
    unshifted = HandoverRules(search_back_s=0.05)
    rules = HandoverRules(max_phase_shift=0.15, search_back_s=0.05)
    found = [h for h in (handover_tick(probe, _task(seed), rules) for seed in range(12)) if h]
    without = [h for h in (handover_tick(probe, _task(seed), unshifted) for seed in range(12))
               if h]
    assert len(found) >= 8 and len(found) >= len(without) + 5
    assert any(shift != 0.0 for _, shift in found)
    for handover in found:
        assert _holdable(probe, handover, rules, gait)
        k, shift = handover
        steps = int(round(abs(shift) * 400))  # the shifts are tried on a 1/400-cycle grid
        smaller = np.arange(1 - steps, steps) / 400
        assert holdable_phase_shift(gait, probe.phase[k], probe.contact[k], smaller,
                                    rules.max_swing_progress) is None  # the nearest one
    with pytest.raises(ValueError, match="max_phase_shift"):
        HandoverRules(max_phase_shift=0.6)


def test_a_phase_shift_finds_no_schedule_the_contacts_never_follow():
    contact = np.array([True, False, True, False])  # LF, RF down, the hinds up: a bound
    shifts = np.linspace(-0.5, 0.5, 401)
    for gait in (TROT, CRAWL, PACE):
        assert holdable_phase_shift(gait, 0.3, contact, shifts, 1.0) is None


def test_handover_rules_refuse_bad_values():
    for bad in ({"before_fall_s": (1.0, 0.3)}, {"before_fall_s": (-0.1, 0.3)},
                {"teacher_s": 0.0}, {"min_prefix_s": float("inf")},
                {"max_swing_progress": 0.0}, {"max_swing_progress": 1.5},
                {"max_phase_shift": -0.01}, {"without_fall": "worst"}):
        with pytest.raises(ValueError):
            HandoverRules(**bad)


@pytest.fixture(scope="module")
def dagger_folder(tmp_path_factory):
    """A DAgger folder of one 3 s flat pace, pushed: Gaitor 1 s or more, the expert up to
    1.5 s."""
    out = tmp_path_factory.mktemp("dagger") / "round"
    flat = {"gait_mix": ("pace",), "pace_seconds": 3.0,  # flat-ground tasks of 3 s
            "push_interval_s": (0.8, 1.2)}  # pushed in both runs, so that it replays
    runner = DaggerRunner(None, "{}", HandoverRules(min_prefix_s=1.0, teacher_s=1.5))
    summary = generate(GenerationConfig(minutes=1 / 60, seed=100_000, **flat), out, workers=1,
                       progress=False, runner=runner)
    return out, summary


def test_a_dagger_episode_is_gaitor_then_the_expert_and_replays(dagger_folder):
    out, summary = dagger_folder
    assert summary["episodes_kept"] >= 1
    reader = DatasetReader(out)
    episode = reader.episode(0)
    attrs, infos = episode["attrs"], episode["infos"]
    t0, fell = attrs[TEACHER_ATTR], attrs["probe_fell_at_tick"]
    assert attrs[PHASE_SHIFT_ATTR] == 0.0  # the default: the expert starts at Gaitor's phase
    if fell >= 0:  # 0.3-1.0 s before Gaitor's fall, moved back by 0.25 s at most
        assert fell - 500 <= t0 <= fell - 120
    else:  # anywhere that leaves the expert its 1.5 s
        assert 400 - 100 <= t0 < 1200 - 600
    steps = len(episode["actions"])
    assert steps == min(1200, t0 + 600)  # the expert's 1.5 s, within the task's 3 s
    assert len(reader) == 1
    assert teacher_seconds(out) == pytest.approx((steps - t0) * CONTROL_DT_S)
    # Gaitor's rows carry its clock's phase; the expert goes on from it, one tick later
    phase = infos["gait_phase"].astype(float)
    assert ((phase >= 0) & (phase <= 1)).all()  # float32: 1 - 1e-9 is stored as 1
    tick = CADENCE_PACE * CONTROL_DT_S
    assert (phase[t0] - phase[t0 - 1]) % 1.0 == pytest.approx(tick, abs=1e-6)
    assert np.median(np.diff(phase[t0:]) % 1.0) == pytest.approx(tick, abs=1e-6)
    # the folder's config says who drove, and a resumed run must say the same
    saved = json.loads((out / "generation.json").read_text())
    assert saved["runner"]["kind"] == "dagger"
    with pytest.raises(DatasetError, match="different configuration"):
        generate(GenerationConfig(minutes=1 / 60, seed=100_000, gait_mix=("pace",),
                                  pace_seconds=3.0, push_interval_s=(0.8, 1.2)), out,
                 resume=True, progress=False)
    assert attrs["pushes"]  # the pushes acted in the recording, or it would not replay
    result = next(replay_dataset(out, 1))
    assert result.max_abs_diff == 0.0 and result.replayed == result.steps


def test_training_windows_of_a_dagger_episode_end_after_the_takeover(dagger_folder,
                                                                     tiny_dataset):
    out, _ = dagger_folder
    data = load_dataset([tiny_dataset[0], out])
    n_ref = len(DatasetReader(tiny_dataset[0]))
    assert data.teacher_from[:n_ref].tolist() == [0] * n_ref
    e = n_ref  # the DAgger episode
    t0 = int(data.teacher_from[e])
    assert t0 > 0
    ends = window_ends(data, np.array([e]), WindowConfig(), stride=1)
    assert ends.min() == data.starts[e] + t0
    assert ends.max() == data.starts[e] + data.lengths[e] - 1 - WindowConfig().horizon
    # the reference episodes keep every window
    ref = window_ends(data, np.array([0]), WindowConfig(), stride=1)
    assert ref.min() == data.starts[0]


def test_training_takes_the_reference_and_the_dagger_folders(dagger_folder, tiny_dataset,
                                                             tmp_path):
    from gaitor.data import split_episodes
    from gaitor.training import TrainConfig, train_gaitor

    folders = [tiny_dataset[0], dagger_folder[0]]
    metrics = train_gaitor(folders, tmp_path / "g.pt",
                           config=TrainConfig(epochs=1, planner_epochs=1, phase_epochs=0,
                                              validation_windows=200), progress=False)
    data = load_dataset(folders)
    window = WindowConfig()
    train, _ = split_episodes(len(data.starts), window)
    assert metrics["train_episodes"] + metrics["validation_episodes"] == len(data.starts) == 3
    # every training window of a DAgger episode ends at its hand-over or later
    assert metrics["train_windows"] == len(window_ends(data, train, window))


@pytest.mark.parametrize("argv, message", [
    (["--rules", '{"before_fall_s": [1.0, 0.3]}'], "before_fall_s must be a range"),
    (["--rules", "[1]"], "expected a JSON object"),
    (["--rules", '{"without_fal": "max_tilt"}'], "without_fal"),
    (["--config", "{nope"], "not JSON"),
    (["--checkpoint", "no/such/gaitor.pt"], "--checkpoint"),
])
def test_the_dagger_script_refuses_bad_arguments_before_writing(argv, message, tmp_path,
                                                                capsys):
    import runpy
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "scripts" / "dagger.py"
    saved = sys.argv
    sys.argv = ["dagger.py", "--out", str(tmp_path / "round"), "--workers", "1", *argv]
    try:
        with pytest.raises(SystemExit) as exit_info:
            runpy.run_path(str(script), run_name="__main__")
    finally:
        sys.argv = saved
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "round").exists()

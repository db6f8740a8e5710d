"""gaitor.demo: the frame recorder leaves the run as it is, and the GIF holds its frames."""

import numpy as np
import pytest

from expert import ExpertController
from gaitor.demo import DEMO_COMMAND, SnapshotRecorder, _write_gif
from gaitor_env.evaluation import run_episode


def test_demo_walks_the_evaluation_command_of_the_trot():
    assert DEMO_COMMAND == {"vx": 0.5, "gait": 1.0}


def test_recorder_keeps_a_state_every_40_ms_and_changes_nothing(make_env):
    plain, _ = run_episode(make_env(command=DEMO_COMMAND), ExpertController(gait="trot"), 0,
                           max_seconds=0.3)
    recorder = SnapshotRecorder(make_env(command=DEMO_COMMAND))
    recorded, log = run_episode(recorder, ExpertController(gait="trot"), 0, max_seconds=0.3)
    assert recorder.every_ticks == 16
    assert len(recorder.snapshots) == 120 // 16 == 7
    assert recorder.snapshots[0].shape == (19,)  # free joint (7) + 12 joints
    # The last snapshot is the state after tick 112: base position of that tick's observation.
    np.testing.assert_array_equal(recorder.snapshots[-1][:3], log.array("base_pos")[111])
    assert recorded.seconds == plain.seconds and recorded.distance_m == plain.distance_m
    assert recorded.swing_heights_m == plain.swing_heights_m
    recorder.reset(seed=0)
    assert recorder.snapshots == []


def test_gif_has_one_frame_per_snapshot_where_rendering_works(make_env, tmp_path):
    Image = pytest.importorskip("PIL.Image")
    env = make_env(render_mode="rgb_array")
    env.reset(seed=0)
    snapshots = [env.scene.data.qpos.copy() for _ in range(3)]
    for k, qpos in enumerate(snapshots):  # three distinct frames: the base 0, 0.1, 0.2 m up
        qpos[2] += 0.1 * k
    path = _write_gif(env, snapshots, tmp_path / "demo.gif")
    if path is None:
        pytest.skip("no offscreen OpenGL here")
    with Image.open(path) as gif:
        assert gif.n_frames == 3 and gif.size == (320, 240)
        assert gif.info["duration"] == 40

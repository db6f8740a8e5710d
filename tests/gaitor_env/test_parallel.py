"""Executors (gaitor_env/parallel.py): the local pool and Ray give the same episodes, datasets
and reports; Ray reruns a task whose worker died; --ray without Ray says how to install it.

One local Ray instance of 2 CPUs serves the module (started by the first test that needs it,
shut down after the last)."""

import importlib.util
import json
import os
import re
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gaitor_env import parallel
from gaitor_env.arguments import ray_address
from gaitor_env.dataset import DatasetReader
from gaitor_env.dataset.storage import finished_episode_files, kept_episodes

ROOT = Path(__file__).resolve().parents[2]
# the Ray tests share one instance: `--dist loadgroup` keeps them on one xdist worker
pytestmark = pytest.mark.xdist_group(name="ray")
TINY = {"gait_mix": ["pace"], "pace_seconds": 1.0}  # 1-s episodes on flat ground


@pytest.fixture(scope="module")
def ray_executor():
    pytest.importorskip("ray")  # part of the test extras
    with parallel.RayExecutor(parallel.LOCAL_RAY, workers=2) as executor:
        yield executor


# The tasks below are defined inside their tests: Ray ships them by value (a test module is
# no importable module on a worker).

def test_a_task_whose_worker_dies_runs_again_on_a_new_worker(ray_executor, tmp_path):
    def die_the_first_time(marker: str) -> int:  # leaves the dying worker's pid in marker
        path = Path(marker)
        if not path.exists():
            path.write_text(str(os.getpid()))
            os._exit(1)
        return os.getpid()

    marker = tmp_path / "died_once"
    pid = ray_executor.submit(die_the_first_time, str(marker)).get()
    assert marker.exists() and pid != int(marker.read_text())


def test_an_error_of_the_task_itself_is_raised_at_once_not_retried(ray_executor, tmp_path):
    def raise_and_count(counter: str) -> None:
        with open(counter, "a") as f:
            f.write("x")
        raise ValueError("the task's own error")

    counter = tmp_path / "calls"
    with pytest.raises(ValueError, match="the task's own error"):
        ray_executor.submit(raise_and_count, str(counter)).get()
    assert counter.read_text() == "x"


def test_ray_workers_get_one_blas_thread_and_this_checkout(ray_executor):
    def worker_setup(_: int) -> dict:
        import gaitor_env

        return {"blas": [os.environ.get(n) for n in parallel.BLAS_THREAD_VARS],
                "package": gaitor_env.__file__, "path": sys.path, "pid": os.getpid()}

    seen = ray_executor.map(worker_setup, [0, 1])
    for worker in seen:
        assert worker["blas"] == ["1", "1", "1"]
        assert Path(worker["package"]).resolve() == ROOT / "gaitor_env" / "__init__.py"
        assert str(ROOT) in worker["path"] and worker["pid"] != os.getpid()
    assert ray_executor.slots == 2 and ray_executor.split([5, 3, 4]) == [[5], [3], [4]]


def test_pool_and_inline_executors_deal_seeds_and_keep_the_order():
    assert parallel.InlineExecutor().map(sorted, [[3, 1], [2]]) == [[1, 3], [2]]
    with parallel.open_executor(workers=2) as pool:
        assert pool.slots == 2 and pool.split([4, 3, 2, 1, 0]) == [[4, 2, 0], [3, 1]]
        assert pool.split([]) == [[]] and pool.split([7]) == [[7]]
        assert pool.map(sorted, [[3, 1], [2], [9, 8]]) == [[1, 3], [2], [8, 9]]
    with pytest.raises(ValueError, match="at least one worker process, got 0"):
        parallel.PoolExecutor(0)


def _without_timings(text: str) -> str:
    assert text.count('"timings": {') == 1
    return re.sub(r'"timings": \{[^}]*\}', '"timings": {}', text)


def test_evaluation_on_ray_gives_the_pool_s_report_byte_for_byte(ray_executor, tmp_path):
    from gaitor.cli import evaluate as evaluate_script

    common = ["--controller", "expert", "--gait", "trot", "--seeds", "3,0,1",
              "--max-seconds", "0.4", "--workers", "2"]
    evaluate_script.main(common + ["--json", str(tmp_path / "pool.json")])
    evaluate_script.main(common + ["--ray", "--json", str(tmp_path / "ray.json")])
    pool, ray = ((tmp_path / f"{name}.json").read_text() for name in ("pool", "ray"))
    assert _without_timings(ray) == _without_timings(pool)
    report = json.loads(pool)
    assert [e["seed"] for e in report["episodes"]] == [0, 1, 3]
    assert report["episodes"][0]["seconds"] == 0.4


MINUTES = 2 / 60


def _generate_on_pool(out: Path) -> dict:
    from expert.dataset import GenerationConfig, generate

    return generate(GenerationConfig(minutes=MINUTES, seed=4, **TINY), out, workers=2,
                    progress=False)


class _Stopped(Exception):
    """The run's end, as a kill would bring it."""


def _generate_stopped_after_one(out: Path) -> None:
    from expert.dataset import GenerationConfig, generate

    def stop(episode: dict) -> None:
        raise _Stopped(episode["index"])

    generate(GenerationConfig(minutes=MINUTES, seed=4, **TINY), out, workers=1,
             progress=False, on_episode=stop)


def _generate_on_ray(out: Path, capsys, *options: str) -> dict:
    """scripts/generate_dataset.py --ray in this process (on the module's Ray instance)."""
    _script("generate_dataset.py").main([
        "--minutes", repr(MINUTES), "--seed", "4", "--workers", "2", "--out", str(out),
        "--no-progress", "--config", json.dumps(TINY), "--ray", *options])
    return json.loads(capsys.readouterr().out)


def _assert_same_datasets(a: Path, b: Path) -> None:
    assert kept_episodes(a) == kept_episodes(b)
    left, right = DatasetReader(a), DatasetReader(b)
    assert len(left) == len(right)
    for i in range(len(left)):
        _assert_same(left.episode(i), right.episode(i))


def _assert_same(x, y) -> None:
    if isinstance(x, dict):
        assert sorted(x) == sorted(y)
        for key in x:
            _assert_same(x[key], y[key])
    else:
        np.testing.assert_array_equal(x, y)


def test_generation_on_ray_and_its_resume_give_the_pool_s_episodes(ray_executor, tmp_path,
                                                                    capsys):
    pool = _generate_on_pool(tmp_path / "pool")
    ray = _generate_on_ray(tmp_path / "ray", capsys)
    # 1-s episodes: 2 to reach the target and the 2 already started in the window of 3
    assert pool["episodes_kept"] == ray["episodes_kept"] == 4
    _assert_same_datasets(tmp_path / "pool", tmp_path / "ray")
    # a run stopped after its first episode: only that episode's file is on disk
    killed = tmp_path / "killed"
    with pytest.raises(_Stopped):
        _generate_stopped_after_one(killed)
    assert len(finished_episode_files(killed)) == 1
    assert not (killed / "data" / "main_data.hdf5").exists()
    resumed = _generate_on_ray(killed, capsys, "--resume")
    assert resumed["episodes_kept"] == 4 and resumed["simulated_s_this_run"] == 3.0
    _assert_same_datasets(tmp_path / "pool", killed)


def _script(name: str):
    spec = importlib.util.spec_from_file_location(f"script_{name}", ROOT / "scripts" / name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_ray_option_without_ray_names_the_extra_and_writes_nothing(monkeypatch, capsys,
                                                                    tmp_path):
    from gaitor.cli import evaluate as evaluate_script

    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` fails as if not installed
    with pytest.raises(ImportError, match=re.escape('pip install -e ".[cluster]"')):
        parallel.RayExecutor()
    out, report = tmp_path / "dataset", tmp_path / "report.json"
    for main, argv in ((evaluate_script.main, ["--ray", "--json", str(report)]),
                       (_script("generate_dataset.py").main, ["--ray", "--out", str(out)])):
        with pytest.raises(SystemExit) as exit_:
            main(argv)
        assert exit_.value.code == 2
        assert ("argument --ray: --ray needs Ray, which is not installed"
                in capsys.readouterr().err)
    assert not out.exists() and not report.exists()


def test_an_address_where_no_cluster_answers_is_refused_at_once():
    pytest.importorskip("ray")
    with socket.socket() as free:  # a port nothing listens on
        free.bind(("127.0.0.1", 0))
        port = free.getsockname()[1]
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "evaluate.py"), "--ray",
                           f"127.0.0.1:{port}", "--episodes", "1"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    assert done.stderr.strip().endswith("start one with `ray start --head` and pass the "
                                         "address it prints")
    assert f"no Ray cluster answers at '127.0.0.1:{port}'" in done.stderr


def test_ray_addresses_are_checked():
    for good in ("10.0.0.1:6379", "head-node.local:6379", "ray://head:10001", "auto", "local"):
        assert ray_address(good) == good
    for bad in ("", "10.0.0.1", "http://head:6379", "head:port", "auto "):
        with pytest.raises(Exception, match="must be a Ray cluster address such as"):
            ray_address(bad)


def test_the_transition_experiment_refuses_ray(capsys):
    pytest.importorskip("ray")
    from gaitor.cli import evaluate as evaluate_script

    with pytest.raises(SystemExit):
        evaluate_script.parse_args(["--experiment", "transition", "--ray"])
    assert "--ray runs the courses experiment" in capsys.readouterr().err


def _blas_threads() -> list[int]:
    import threadpoolctl

    return [pool["num_threads"] for pool in threadpoolctl.threadpool_info()
            if pool["user_api"] == "blas"]


def test_in_process_runs_use_one_blas_thread_as_the_workers_do():
    from gaitor_env.parallel import InlineExecutor

    threads = InlineExecutor().submit(_blas_threads).get()
    assert threads and all(n == 1 for n in threads)

"""The GIL is released while the library works, progress reaches a Python callable, and memory
does not grow over calls."""

import gc
import os
import subprocess
import sys
import threading

import numpy as np
import pytest

import charanim
from conftest import QUICK, SOURCE, need, shrink, LAYER


class Counter(threading.Thread):
    """Counts in Python, holding the GIL for each step, until stopped."""

    def __init__(self):
        super().__init__(daemon=True)
        self.count = 0
        self.stop = threading.Event()

    def run(self):
        while not self.stop.is_set():
            self.count += 1


def test_a_second_thread_runs_while_animate_works():
    picture = shrink(charanim.read_image(need(LAYER)), 128)
    counter = Counter()
    counter.start()
    try:
        before = counter.count
        _, report = charanim.animate(picture, {**QUICK, "schedule": {"frames": 8}})
        during = counter.count - before
    finally:
        counter.stop.set()
        counter.join()
    # A held GIL would leave the counter where it was for the whole call (seconds of work):
    # the thread counts millions a second when it runs.
    assert report["timings_ms"]["total"] > 50
    assert during > 10_000, f"the counter moved {during} times in {report['timings_ms']['total']} ms"


def test_two_threads_animate_at_once_as_one_does(tiny):
    expected, _ = charanim.animate(tiny, QUICK)
    results = [None, None]

    def work(i):
        results[i] = charanim.animate(tiny, QUICK)[0]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for frames in results:
        assert all(np.array_equal(a, b) for a, b in zip(frames, expected))


def test_progress_names_the_stages_and_counts_the_frames(tiny):
    calls = []
    charanim.animate(tiny, {**QUICK, "schedule": {"frames": 4}},
                     progress=lambda stage, done, total: calls.append((stage, done, total)))
    stages = [c[0] for c in calls if c[1] == 0]
    assert stages[0] == "extract" and stages[-1] == "render"
    assert [c for c in calls if c[0] == "render"] == [("render", i, 4) for i in range(5)]


def test_an_exception_in_progress_is_raised_after_the_work(tiny):
    calls = []

    def progress(stage, done, total):
        calls.append(stage)
        raise ValueError("stop here")

    with pytest.raises(ValueError, match="stop here"):
        charanim.animate(tiny, QUICK, progress=progress)
    assert calls == ["extract"]  # not called again after it raised
    # The module still works.
    frames, _ = charanim.animate(tiny, QUICK, progress=lambda *a: None)
    assert len(frames) == 2


def test_a_progress_that_cannot_be_called_is_a_type_error(tiny):
    with pytest.raises(TypeError):
        charanim.animate(tiny, QUICK, progress=lambda: None)  # takes no arguments


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_no_leak_over_100_calls(tiny):
    gc.collect()
    rss = []
    for i in range(100):
        frames, report = charanim.animate(tiny, QUICK)
        del frames, report
        if i in (9, 99):
            gc.collect()
            rss.append(rss_bytes())
    after_10, after_100 = rss
    assert after_100 <= 1.1 * after_10, f"RSS {after_10 >> 20} MiB after 10, {after_100 >> 20} after 100"


def test_the_example_writes_a_gif(tiny_png, tmp_path):
    out = tmp_path / "tiny.gif"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    subprocess.run([sys.executable, str(SOURCE / "examples" / "python" / "animate.py"),
                    str(tiny_png), str(out)], check=True, env=env, capture_output=True)
    assert out.read_bytes()[:6] == b"GIF89a"

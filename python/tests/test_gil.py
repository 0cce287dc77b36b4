"""The GIL is released while a run or a campaign computes: a pure-Python thread keeps running meanwhile.

With the GIL held for the whole call, the counting thread below could not execute a single bytecode
until the call returned (a C call that holds the GIL is never preempted)."""

import threading

import vrp_guidance as vg


def count_while(call):
    done = threading.Event()
    counts = [0]

    def counter():
        while not done.is_set():
            counts[0] += 1

    t = threading.Thread(target=counter)
    t.start()
    try:
        before = counts[0]
        call()
        during = counts[0] - before
    finally:
        done.set()
        t.join()
    return during


def test_run_releases_the_gil():
    # 370 s of the paper's LNMPC: long enough for the counter to run many thousand times.
    assert count_while(lambda: vg.run("paper-constant-current")) > 10_000


def test_campaign_releases_the_gil():
    jobs = vg.grid("paper-constant-current", {"duration": [100.0], "seed": [1, 2]})
    assert count_while(lambda: vg.campaign(jobs, threads=1)) > 10_000

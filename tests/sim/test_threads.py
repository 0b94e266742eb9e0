"""`sim.threads.ThreadPool`: a pool whose threads ran before a fork still runs tasks in the child."""

import multiprocessing

from sim.threads import ThreadPool


def _in_child(pool, queue):
    queue.put(pool.submit(pow, 2, 10).result(timeout=20))


def test_a_pool_used_before_a_fork_runs_tasks_in_the_forked_child():
    pool = ThreadPool(1, "test")
    assert pool.submit(pow, 3, 2).result() == 9  # its thread now exists, in this process only
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=_in_child, args=(pool, queue))
    child.start()
    child.join(timeout=60)
    assert child.exitcode == 0 and queue.get(timeout=5) == 1024
    assert list(pool.map(abs, [-1, -2])) == [1, 2]  # and the parent's pool as it was

"""The package's one concurrency mechanism: simulators' physics shared out over threads through
``physics.step_pool`` (``PhysicsPool``), on persistent worker threads (``Worker``), and the cores
they may use.

Its own module below both of its users: the vector envs (``envs.vector.TrainStepper``) step every
train and twin through a pool of their own, and ``MonorailTrainEnv`` (``envs.monorail_train``) its
train and passive twin through a two-thread pool (``twin_thread``), so neither imports the other
for them.
"""

from __future__ import annotations

import functools
import os
import threading
import weakref
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..physics import step_pool


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS tells it, else every core)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class Slot:
    """One index's result from a worker: ``result()`` waits for it (and re-raises its error)."""

    __slots__ = ("_ready", "value", "error")

    def __init__(self) -> None:
        self._ready = threading.Lock()
        self._ready.acquire()
        self.value: Any = None
        self.error: BaseException | None = None

    def result(self) -> Any:
        with self._ready:
            pass
        if self.error is not None:
            raise self.error
        return self.value


class Worker:
    """A persistent thread that runs a list of work items when started, handing each result back
    through a lock. Locks are the cheapest wake-up Python has: a vector step's hand-off costs
    33-42 us on the reference VM in its slow hours, against 59-114 us for a ThreadPoolExecutor's
    submit and Future (``experiments/thread_handoff.py``, ``docs/scaling.md`` §3), and a vector
    step makes one per worker. Not re-entrant: work run on a worker must not start its stepper."""

    def __init__(self, name: str) -> None:
        self._go = threading.Lock()
        self._go.acquire()
        self._idle = threading.Lock()  # held while a batch runs: a new batch waits for the last one
        self._batch: tuple[Callable[[int], Any], list[tuple[int, Slot]]] | None = None
        self._stopping = False
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    def start(self, work: Callable[[int], Any], indices: list[int]) -> dict[int, Slot]:
        self._idle.acquire()
        if self._stopping:
            self._idle.release()
            raise RuntimeError("the stepper is closed: make a new vector env")
        slots = {i: Slot() for i in indices}
        self._batch = (work, list(slots.items()))
        self._go.release()
        return slots

    def _loop(self) -> None:
        while True:
            self._go.acquire()
            batch, self._batch = self._batch, None
            if self._stopping or batch is None:
                return
            try:
                self._run(*batch)
            finally:
                # idle first: dropping the batch may collect the stepper, whose finalizer stops this worker
                self._idle.release()
                del batch  # hold nothing of the caller's (its stepper, its envs) while waiting
            if self._stopping:
                return

    @staticmethod
    def _run(work: Callable[[int], Any], slots: list[tuple[int, Slot]]) -> None:
        for i, slot in slots:
            try:
                slot.value = work(i)
            except BaseException as exc:  # handed to the caller, as a Future would
                slot.error = exc
            slot._ready.release()

    def stop(self, join: bool = True) -> None:
        """End the thread after its current batch; ``join``: wait for that batch and the thread (the
        finalizer does not: it may run on this worker's own thread, or while a batch runs)."""
        if join:
            with self._idle:  # the running batch ends first
                self._stopping = True
        else:
            self._stopping = True
        try:
            self._go.release()
        except RuntimeError:  # already released: the thread wakes anyway and sees the flag
            pass
        if join and threading.current_thread() is not self._thread:
            self._thread.join()


def _stop_workers(workers: list[Worker]) -> None:
    """A collected pool's threads end with it (``PhysicsPool.close`` also joins them)."""
    for worker in workers:
        worker.stop(join=False)


#: A pool job: a simulator's model and data addresses, its physics steps, the env (owner) it belongs to.
PoolJob = tuple[int, int, int, int]


class PhysicsPool:
    """Physics steps of several simulators on ``threads`` threads, the calling thread one of them,
    one ``mj_step`` at a time from compiled code with no GIL held (``physics.step_pool``): helpers
    claim free jobs and step each to its end; the caller steps too, but returns to run an owner's
    Python (``done``) as soon as all that owner's jobs are done, and a helper carries on the job it
    let go. Each simulator's steps stay in order on one thread at a time, so the numbers are
    ``mj_step(model, data, nstep=steps)``'s bit for bit, whichever thread ran them.

    ``grace_ns``: how long a helper that is done stays parked, without the GIL, for the next ``run``
    (``step_pool.PARK_GRACE_NS``; a vector env's steps follow each other within it); 0: it leaves at
    once and the next ``run`` starts it again through its ``Worker``. ``workers`` also run whole
    work items (``TrainStepper.map``) once ``release_helpers`` has sent parked helpers away."""

    def __init__(self, threads: int, name: str = "monorail-env", grace_ns: int = step_pool.PARK_GRACE_NS) -> None:
        if int(threads) < 1:
            raise ValueError(f"num_threads = {threads!r}: must be >= 1")
        self.threads = int(threads)
        self.workers = [Worker(f"{name}-{w}") for w in range(1, self.threads)]
        self._finalizer = weakref.finalize(self, _stop_workers, self.workers)
        self.control = step_pool.control_array(self.threads, grace_ns)  # the generation and the helpers' states
        self._tables: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self.helper_slots: dict[int, Slot] = {}  # each started helper's batch, by its number
        self._closed = False

    def run(self, rows: Sequence[PoolJob], owners_jobs: Sequence[int], done: Callable[[int], None]) -> None:
        """The jobs ``rows`` (owner e's ``owners_jobs[e]`` of them, owners numbered from 0); ``done(e)`` on
        the calling thread as each owner's jobs are all done (in no set order).

        Helpers still parked from the last run are kept and take this one up without a hand-over
        through Python; those that left are started again. None is waited for at the end: once every
        job is done they touch no simulator. If anything raises, the helpers finish every job alone and
        none still steps when this returns."""
        if self._closed:
            raise RuntimeError("the stepper is closed: make a new vector env")
        if not rows:
            return
        if self._tables is None or self._tables[0].shape[0] != len(rows) or \
                self._tables[2].shape[0] != len(owners_jobs):
            self.release_helpers()  # parked helpers hold the old tables
            self._tables = step_pool.job_tables(len(rows), len(owners_jobs))
        jobs, state, jobs_left, handed_out = self._tables
        control = self.control
        kept = {me: step_pool.claim_helper(control, me) for me in range(2, self.threads + 1)}
        published = False
        try:
            for me, k in kept.items():
                if not k:  # it left: its last batch ends (its Python) before it is started again
                    self._wait_helper(me)
            jobs[:] = rows
            generation = step_pool.publish(jobs, state, jobs_left, handed_out, control,
                                           np.asarray(owners_jobs, dtype=np.int64))
            published = True
            for me, k in kept.items():
                if not k:
                    step_pool.set_control(control, step_pool.C_HELPERS + me, step_pool.H_WORKING)
                    try:
                        slot = self.workers[me - 2].start(functools.partial(self._helper, generation), [me])[me]
                    except BaseException:
                        step_pool.set_control(control, step_pool.C_HELPERS + me, step_pool.H_IDLE)
                        raise
                    self.helper_slots[me] = slot
            while (e := step_pool.run_caller(jobs, state, jobs_left, handed_out, 1, step_pool.MJ_STEP_ADDRESS,
                                             step_pool.YIELD_ADDRESS)) >= 0:
                done(e)
        except BaseException:
            if not published:  # the kept helpers wake to the last tables, every job done, and leave
                step_pool.set_control(control, step_pool.C_GENERATION, int(control[step_pool.C_GENERATION]) + 1)
            self.release_helpers()  # they finish every job alone; none may still step when this returns
            raise

    def step_simulators(self, owners: Sequence[Sequence[Any]], n_steps: Sequence[int],
                        done: Callable[[int], None]) -> None:
        """``run`` with owner e's jobs the simulators ``owners[e]`` (``TrainSimulator``s), each stepped
        ``n_steps[e]`` physics steps; their accounts (``TrainSimulator.stepped``) are the caller's."""
        rows = [(sim.model._address, sim.data._address, int(steps), e)
                for e, (sims, steps) in enumerate(zip(owners, n_steps, strict=True)) for sim in sims]
        self.run(rows, [len(sims) for sims in owners], done)

    @property
    def job_state(self) -> np.ndarray | None:
        """The last run's job states (``step_pool.S_*`` columns), None before the first."""
        return None if self._tables is None else self._tables[1]

    def _helper(self, generation: int, me: int) -> int:
        """Helper ``me``'s share of the pool from ``generation`` on (the steps it ran before it left)."""
        jobs, state, jobs_left, _ = self._tables  # type: ignore[misc]
        return step_pool.run_worker(jobs, state, jobs_left, self.control, me, generation, step_pool.MJ_STEP_ADDRESS,
                                    step_pool.YIELD_ADDRESS, step_pool.CLOCK_ADDRESS, np.zeros(2, dtype=np.int64))

    def _wait_helper(self, me: int) -> None:
        """Wait for helper ``me``'s last batch to end (its error is raised here)."""
        slot = self.helper_slots.pop(me, None)
        if slot is not None:
            slot.result()

    def release_helpers(self) -> None:
        """Send parked helpers away and wait for every helper's batch to end: before the threads run
        other work, the tables are replaced, or the pool closes."""
        if not self.helper_slots:
            return
        step_pool.set_control(self.control, step_pool.C_DISMISS, 1)
        try:
            for me in list(self.helper_slots):
                self._wait_helper(me)
        finally:
            step_pool.set_control(self.control, step_pool.C_DISMISS, 0)

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        """Send the helpers away and end the threads (a closed pool refuses to run)."""
        self._closed = True
        if self._finalizer.detach() is not None:
            self.release_helpers()
            for worker in self.workers:
                worker.stop()

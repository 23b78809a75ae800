"""A node process of a multi-process run (wires_bringup.graph): it creates its DDS participant
under the run's start lock, one process at a time (`participant_start`), and ends with the
harness that started it (`exit_with_harness`). A node started by hand (no WIRES_START_LOCK, no
WIRES_HARNESS_PID) does neither."""
import contextlib
import ctypes
import fcntl
import os
import signal
import sys
import time

from rclpy.logging import get_logger

START_LOCK_POLL_S = 0.01  # wall period of a node process's tries for the run's start lock
START_LOCK_TIMEOUT_S = 20.0  # wall time it waits for the lock at most (participant_start)
PR_SET_PDEATHSIG = 1         # prctl(2): the signal this process gets when its parent ends


def exit_with_harness():
    """A node process of a run (WIRES_HARNESS_PID: the harness's pid, wires_bringup.graph) is
    killed (SIGKILL) when the harness ends, however it ends (prctl PR_SET_PDEATHSIG: a SIGTERM
    would not stop a node stuck in a Fast DDS call), so that no node outlives its run; it exits
    at once when the harness has already ended. A node started by hand is left alone."""
    harness = os.environ.get("WIRES_HARNESS_PID", "")
    if not harness.isdigit():
        return
    prctl = ctypes.CDLL(None, use_errno=True).prctl
    prctl.argtypes = (ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong)
    if prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG)")
    if os.getppid() != int(harness):
        print(f"node process: its harness (pid {harness}) has ended: exiting", file=sys.stderr,
              flush=True)
        os._exit(1)


@contextlib.contextmanager
def participant_start():
    """Hold the run's start lock (the file WIRES_START_LOCK names, when set: a node process of
    a multi-process run) while this process creates its DDS participant (rmw_fastrtps creates
    it with the context's first node: around rclpy's Node constructor). Fast DDS 2.14 opens
    and checks its shared-memory ports under timeouts (eProsima/Fast-DDS#6117): participants
    created at the same moment by processes that load the CPU (imports at start-up) could
    match and never deliver to each other; created one at a time they do. A holder stuck for
    START_LOCK_TIMEOUT_S does not stall the others: they go on without the lock, with a
    warning."""
    path = os.environ.get("WIRES_START_LOCK")
    if not path:
        yield
        return
    with open(path, "a") as lock:
        locked = _take_lock(lock, path)
        try:
            yield
        finally:
            if locked:
                fcntl.flock(lock, fcntl.LOCK_UN)


def _take_lock(lock, path) -> bool:
    """Take the start lock `lock` (file `path`) within START_LOCK_TIMEOUT_S: True, else False
    with a warning."""
    deadline = time.monotonic() + START_LOCK_TIMEOUT_S
    while True:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            if time.monotonic() > deadline:
                get_logger("participant_start").warning(
                    f"start lock {path} held for {START_LOCK_TIMEOUT_S} s: going on without it")
                return False
            time.sleep(START_LOCK_POLL_S)

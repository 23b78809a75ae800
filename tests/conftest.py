"""Fixtures shared by the integration tests."""
import time
from pathlib import Path
from typing import Callable, NamedTuple

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from wires_bringup.graph import DomainLease


class RosGraph(NamedTuple):
    """An rclpy context on a ROS domain of its own, its single-threaded executor and `add(node)`
    (adds a node to the executor; the fixture destroys it at the end)."""
    context: Context
    executor: SingleThreadedExecutor
    add: Callable

    def spin_until(self, condition, timeout=10.0):
        """Spin until condition() holds (at most `timeout` s of wall time), then assert it."""
        end = time.monotonic() + timeout
        while not condition() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)
        assert condition()


@pytest.fixture
def ros():
    lease = DomainLease()
    context = Context()
    rclpy.init(context=context, domain_id=lease.id)
    executor = SingleThreadedExecutor(context=context)
    nodes = []

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    yield RosGraph(context, executor, add)
    for node in nodes:
        node.destroy_node()
    rclpy.shutdown(context=context)
    lease.release()


@pytest.fixture
def process_running():
    """pid -> whether that process runs (a zombie, dead and not yet reaped, does not)."""
    def running(pid) -> bool:
        try:
            return "State:\tZ" not in Path(f"/proc/{pid}/status").read_text()
        except FileNotFoundError:
            return False
    return running

"""Running one ewfc node in a process: init, spin, and a clean stop on SIGINT/SIGTERM.

rclpy's own signal handlers shut the context down at once, after which nothing can be
published; ewfc nodes must publish zero commands first. So rclpy is initialised without
signal handlers (``SignalHandlerOptions.NO``, rclpy's ``init`` since Galactic), SIGINT
and SIGTERM only set a flag (raising from a handler could land inside a call into
rclpy's C++ layer), the spin loop ends at its next turn, and the node's ``close()``
runs while the context is still alive.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from typing import Any, Protocol

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

#: How long one spin waits at most (s), so that signals are seen promptly even when
#: no timer fires (sim time before the first /clock).
SPIN_TIMEOUT = 0.1


_STOP = threading.Event()


def request_stop() -> None:
    """Ends :func:`spin_until_stopped` at its next turn (a node that is done calls it)."""
    _STOP.set()


class Closable(Protocol):
    """What :func:`spin_until_stopped` runs: a node and the last words before exit."""

    node: Node

    def close(self) -> None: ...


def make_node(name: str, use_sim_time: bool) -> Node:
    """A node named ``name``, on the /clock time when ``use_sim_time``."""
    return Node(name, parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, use_sim_time)])


def _on_signal(_signum: int, _frame: Any) -> None:
    request_stop()


def spin_until_stopped(build: Callable[[], Closable]) -> None:
    """Initialises rclpy, builds the node with ``build()``, spins until SIGINT, SIGTERM
    or :func:`request_stop`, then calls ``close()`` and shuts rclpy down."""
    _STOP.clear()
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    runner: Closable | None = None
    try:
        runner = build()
        executor = SingleThreadedExecutor()
        executor.add_node(runner.node)
        while rclpy.ok() and not _STOP.is_set():
            executor.spin_once(timeout_sec=SPIN_TIMEOUT)
    finally:
        try:
            if runner is not None:
                runner.close()
                runner.node.destroy_node()
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
            rclpy.try_shutdown()

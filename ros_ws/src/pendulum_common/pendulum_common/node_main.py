"""The ``main()`` of the stack's node executables: bad start-up input is one line, not a traceback.

Out-of-range or mistyped parameters, unknown names and unreadable parameter
files end the process with exit status 2 and ``<exe>: error: <reason>`` on
stderr; a failure of the node's own work (a recording that cannot be written) with status 1;
SIGINT and SIGTERM end it cleanly with status 0.

The executor: ``PENDULUM_EXECUTOR=events`` asks for rclpy's EventsExecutor
(``rclpy.experimental``), ``single`` for the SingleThreadedExecutor; unset, a node gets
:data:`DEFAULT_EXECUTOR`. An environment variable, as ``RMW_IMPLEMENTATION`` chooses the
middleware: it is machinery, not behaviour, it must be known before the node exists (the
executor is built first, see :func:`run_node`) and the processes an orchestrator starts inherit
it. A node that takes messages past its executor (``pendulum_common.exclusive``,
``pendulum_common.rt_wait.InlineTaker``) says so with ``events_refused`` and keeps the
SingleThreadedExecutor; so does every node when this rclpy has no EventsExecutor, or refuses to
build one. Each fallback is one warning line on stderr.
"""

from collections.abc import Callable
import os
import signal
import sys
import threading

import rclpy
from rclpy.context import Context
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

try:  # the pybind11 error type of rcl (a malformed --params-file)
    from rclpy._rclpy_pybind11 import RCLError
except ImportError:  # pragma: no cover - other rclpy builds
    RCLError = RuntimeError


EXECUTOR_ENV = 'PENDULUM_EXECUTOR'
EXECUTORS = ('single', 'events')
DEFAULT_EXECUTOR = 'single'


def executor_kind(environ: dict[str, str] | None = None) -> str:
    """The executor asked for by ``PENDULUM_EXECUTOR`` (:data:`DEFAULT_EXECUTOR` if unset).

    Raises
    ------
    ValueError
        An unknown name.
    """
    value = (os.environ if environ is None else environ).get(EXECUTOR_ENV, '').strip().lower()
    if not value:
        return DEFAULT_EXECUTOR
    if value not in EXECUTORS:
        raise ValueError(f'{EXECUTOR_ENV}={value!r}: expected one of {", ".join(EXECUTORS)}')
    return value


def make_executor(kind: str | None = None, context: Context | None = None,
                  program: str = 'node', events_refused: str | None = None
                  ) -> tuple[Executor, str]:
    """The executor of ``kind`` (default: :func:`executor_kind`), or the fallback.

    Parameters
    ----------
    kind : str, optional
        ``events`` or ``single``.
    context : rclpy.context.Context, optional
        The context (default: the global one).
    program : str
        Name in the warning line.
    events_refused : str, optional
        Why this node cannot run on the EventsExecutor; it then gets the SingleThreadedExecutor.

    Returns
    -------
    (Executor, str)
        The executor and the kind it is (``single`` after a fallback).
    """
    kind = executor_kind() if kind is None else kind
    if kind == 'events':
        reason = events_refused
        if reason is None:
            try:
                from rclpy.experimental import EventsExecutor
                return EventsExecutor(context=context), 'events'
            except ImportError:
                reason = 'this rclpy has no rclpy.experimental.EventsExecutor'
            except Exception as exc:  # noqa: BLE001 - any refusal of the C++ executor
                reason = f'the EventsExecutor was refused: {_one_line(exc)}'
        print(f'{program}: warning: {reason}; using the SingleThreadedExecutor',
              file=sys.stderr)
    return SingleThreadedExecutor(context=context), 'single'


def _one_line(exc):
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def run_node(program: str, make_node: Callable[[], Node], args: list[str] | None = None,
             start: Callable[[Node], None] | None = None,
             spin: Callable[[Executor, Node], None] | None = None,
             close: Callable[[Node, int], int] | None = None,
             failures: tuple[type[BaseException], ...] = (),
             deliver_before_shutdown: bool = False, events_refused: str | None = None) -> int:
    """Initialise rclpy, build the node, optionally ``start(node)``, spin until shutdown.

    Parameters
    ----------
    program : str
        Executable name used in error messages.
    make_node : callable
        ``make_node() -> Node``.
    args : list of str, optional
        Command-line arguments (``sys.argv`` by default).
    start : callable, optional
        Called with the node before spinning (e.g. lifecycle autostart); it may
        raise ``ValueError`` to refuse to start.
    spin : callable, optional
        ``spin(executor, node)`` instead of spinning until shutdown (a node whose work
        ends by itself, such as a player at the end of its recording).
    close : callable, optional
        ``close(node, code) -> code`` before the node is destroyed, on every way out (a
        recorder closes its file and reports what it wrote).
    failures : tuple of exception types
        Run-time failures of the node's own work: one line on stderr, exit status 1.
    deliver_before_shutdown : bool
        SIGINT and SIGTERM end the spin but leave the context valid until the node is
        destroyed, so that it can still publish and wait for acknowledgements on its way out
        (rclpy's own handlers shut the context down at once). Not with ``spin``.
    events_refused : str, optional
        Why the node cannot run on the EventsExecutor (see :func:`make_executor`).

    Returns
    -------
    int
        0, 1 (a failure), 2 (bad start-up input) or what ``close`` returns.
    """
    stop = threading.Event()
    try:
        kind = executor_kind()
    except ValueError as exc:
        print(f'{program}: error: {exc}', file=sys.stderr)
        return 2
    try:
        if deliver_before_shutdown:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
            for sig in (signal.SIGINT, signal.SIGTERM):
                signal.signal(sig, lambda *_: stop.set())
        else:
            rclpy.init(args=args)
    except RCLError as exc:
        print(f'{program}: error: {_one_line(exc)}', file=sys.stderr)
        return 2
    node = None
    code = 0
    # The executor exists before the node announces itself: a signal that shuts the context
    # down while an executor is being built leaves a half-made executor behind, whose
    # finaliser prints a traceback.
    executor, used = make_executor(kind, program=program, events_refused=events_refused)
    try:
        node = make_node()
        if start is not None:
            start(node)
        executor.add_node(node)
        if deliver_before_shutdown:
            while not stop.is_set():
                executor.spin_once(timeout_sec=0.05)
        elif spin is None and used == 'events':
            # The EventsExecutor's spin() keeps the GIL while it waits; spin_once releases it.
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
        elif spin is None:
            executor.spin()
        else:
            spin(executor, node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except failures as exc:
        print(f'{program}: error: {_one_line(exc)}', file=sys.stderr)
        code = 1
    except (ValueError, ParameterException) as exc:
        print(f'{program}: error: {_one_line(exc)}', file=sys.stderr)
        code = 2
    except RCLError as exc:
        # SIGINT shuts the context down from the signal handler; an executor building its
        # wait set at that instant fails with "context is not valid": a clean stop, not a crash.
        if rclpy.ok():
            print(f'{program}: error: {_one_line(exc)}', file=sys.stderr)
            code = 1
    finally:
        if node is not None:
            if close is not None:
                code = close(node, code)
            node.destroy_node()
        executor.shutdown()
        if rclpy.ok():
            rclpy.shutdown()
    return code

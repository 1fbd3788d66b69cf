"""The ``main()`` of the stack's node executables: bad start-up input is one line, not a traceback.

Out-of-range or mistyped parameters, unknown names and unreadable parameter
files end the process with exit status 2 and ``<exe>: error: <reason>`` on
stderr; SIGINT and SIGTERM end it cleanly with status 0.
"""

import sys

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

try:  # the pybind11 error type of rcl (a malformed --params-file)
    from rclpy._rclpy_pybind11 import RCLError
except ImportError:  # pragma: no cover - other rclpy builds
    RCLError = RuntimeError


def _one_line(exc):
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def run_node(program, make_node, args=None, start=None):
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
    """
    try:
        rclpy.init(args=args)
    except RCLError as exc:
        print(f'{program}: error: {_one_line(exc)}', file=sys.stderr)
        return 2
    node = None
    code = 0
    # The executor exists before the node announces itself: a signal that shuts the context
    # down while an executor is being built leaves a half-made executor behind, whose
    # finaliser prints a traceback.
    executor = SingleThreadedExecutor()
    try:
        # The executor first: one built after a signal has shut the context down fails half
        # way and its __del__ prints a traceback; before the node exists, no one signals yet.
        executor = SingleThreadedExecutor()
        node = make_node()
        if start is not None:
            start(node)
        executor.add_node(node)
        executor.spin()
    except (ValueError, ParameterException) as exc:
        print(f'{program}: error: {_one_line(exc)}', file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError as exc:
        # SIGINT shuts the context down from the signal handler; an executor building its
        # wait set at that instant fails with "context is not valid": a clean stop, not a crash.
        if rclpy.ok():
            print(f'{program}: error: {_one_line(exc)}', file=sys.stderr)
            code = 1
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code

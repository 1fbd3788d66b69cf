"""rclpy's EventsExecutor with the stack's usage, beside the SingleThreadedExecutor as reference.

Every entity kind the nodes use is exercised on each executor: timers, subscriptions with a
callback and raw ones, services, actions, parameter callbacks (through the parameter
services), QoS event callbacks, guard conditions, and the two places that take messages
past the executor (``pendulum_common.exclusive.ExclusiveSubscription`` and
``pendulum_common.rt_wait.InlineTaker``); the executors come from
``pendulum_common.node_main.make_executor``, as the nodes' do.

What the EventsExecutor of rclpy 7.1.6 cannot do is asserted as it is, so a fixed rclpy
fails here and is noticed:

* a subscription callback taking the message info (``callback(msg, info)``, the recorder's
  way to the reception stamp): ``spin_once`` raises ``SystemError: null argument to internal
  routine`` and the message is lost;
* a guard condition on a node: its ``spin_once`` raises ``RuntimeError: Guard conditions
  not supported`` (no node of the stack creates one);
* ``spin()`` keeps the GIL while it waits, so any other Python thread of the process (a test's,
  the plant's loop) barely runs and callbacks stall; ``spin_once(timeout)`` releases it, which
  is how ``run_node`` and this fixture spin it (not tested: the failure is a hang).
"""

import threading

from domains import claim_domain
from harness import wait_for
from pendulum_common.exclusive import ExclusiveSubscription
from pendulum_common.node_main import make_executor
from pendulum_common.rt_wait import InlineTaker
from pendulum_msgs.action import GolfSwing
from pendulum_msgs.srv import Reset
import pytest
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.action import ActionClient, ActionServer
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

pytestmark = pytest.mark.integration

KINDS = ['single', 'events']


@pytest.fixture(params=KINDS)
def spun(request):
    """``(make_node, kind, errors)``: nodes on a private context, spun by one executor of
    ``kind`` on a thread of its own; ``errors`` collects what ended the spin."""
    domain, lock = claim_domain()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    executor, used = make_executor(request.param, context=context)
    errors = []
    assert used == request.param, 'the EventsExecutor is missing from this rclpy'
    nodes = []

    def make_node(name):
        node = rclpy.create_node(name, context=context)
        nodes.append(node)
        executor.add_node(node)
        return node

    stop = threading.Event()

    def spin():
        # spin_once, not spin: the EventsExecutor's spin() keeps the GIL while it waits
        # (see the module docstring), which would starve this test's thread.
        try:
            while not stop.is_set() and context.ok():
                executor.spin_once(timeout_sec=0.05)
        except Exception as exc:  # noqa: BLE001 - kept for the test to see
            if context.ok():
                errors.append(exc)
    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield make_node, request.param, errors
    finally:
        stop.set()
        thread.join(timeout=5.0)
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        if context.ok():
            rclpy.shutdown(context=context)
        lock.close()


def test_timer(spun):
    make_node, _, _ = spun
    fired = []
    make_node('timer').create_timer(0.01, lambda: fired.append(1))
    wait_for(lambda: len(fired) >= 3, message='three timer callbacks')


@pytest.mark.parametrize('raw', [False, True])
def test_subscription(spun, raw):
    make_node, _, _ = spun
    node = make_node('sub')
    got = []
    node.create_subscription(String, 'chatter', got.append, 10, raw=raw)
    pub = node.create_publisher(String, 'chatter', 10)
    wait_for(lambda: pub.get_subscription_count() > 0, message='matched')

    def published_and_received():
        pub.publish(String(data='x'))
        return bool(got)
    wait_for(published_and_received, message='a message')
    assert isinstance(got[0], bytes if raw else String)


@pytest.mark.parametrize('raw', [False, True])
def test_subscription_with_message_info(spun, raw):
    make_node, kind, errors = spun
    node = make_node('sub_info')
    got = []
    node.create_subscription(String, 'info_chatter', lambda m, info: got.append(info), 10,
                             raw=raw)
    pub = node.create_publisher(String, 'info_chatter', 10)
    wait_for(lambda: pub.get_subscription_count() > 0, message='matched')

    def published_and_taken():
        pub.publish(String(data='x'))
        return bool(got or errors)
    wait_for(published_and_taken, message='a message or an error')
    if kind == 'events':
        # The recorder's callbacks are of this kind: it keeps the SingleThreadedExecutor.
        assert not got and isinstance(errors[0], SystemError)
    else:
        assert got[0]['received_timestamp'] > 0 and not errors


def test_service(spun):
    make_node, _, _ = spun
    node = make_node('srv')
    node.create_service(Reset, 'reset_me', lambda req, res: setattr(res, 'success', True) or res)
    client = node.create_client(Reset, 'reset_me')
    wait_for(client.service_is_ready, message='the service')
    future = client.call_async(Reset.Request())
    wait_for(future.done, message='the response')
    assert future.result().success


def test_action(spun):
    make_node, _, _ = spun
    node = make_node('act')

    def execute(handle):
        fb = GolfSwing.Feedback(phase='accelerate')
        handle.publish_feedback(fb)
        handle.succeed()
        return GolfSwing.Result(success=True, message='done')
    ActionServer(node, GolfSwing, 'swing', execute)
    client = ActionClient(node, GolfSwing, 'swing')
    wait_for(client.server_is_ready, message='the action server')
    feedback = []
    send = client.send_goal_async(GolfSwing.Goal(), feedback_callback=feedback.append)
    wait_for(send.done, message='the goal accepted')
    result = send.result().get_result_async()
    wait_for(result.done, message='the result')
    assert result.result().result.success
    wait_for(lambda: feedback, message='the feedback')


def test_parameter_callback(spun):
    make_node, _, _ = spun
    node = make_node('params')
    node.declare_parameter('gain', 1.0)
    seen = []

    def on_set(params):
        seen.extend(p.value for p in params)
        return SetParametersResult(successful=True)
    node.add_on_set_parameters_callback(on_set)
    client = AsyncParameterClient(make_node('param_client'), 'params')
    wait_for(lambda: client.services_are_ready(), message='the parameter services')
    future = client.set_parameters([Parameter('gain', value=2.0)])
    wait_for(future.done, message='set_parameters answered')
    assert seen == [2.0] and node.get_parameter('gain').value == 2.0


def test_qos_event_callback(spun):
    make_node, _, _ = spun
    node = make_node('events')
    incompatible, lost = [], []
    node.create_subscription(
        String, 'qos_topic', lambda _m: None,
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE),
        event_callbacks=SubscriptionEventCallbacks(incompatible_qos=incompatible.append,
                                                   message_lost=lost.append))
    # A best-effort writer cannot serve a reliable reader: the reader's event fires.
    node.create_publisher(String, 'qos_topic',
                          QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    wait_for(lambda: incompatible, message='the incompatible QoS event')


def test_guard_condition(spun):
    make_node, kind, errors = spun
    node = make_node('guard')
    fired = []
    gc = node.create_guard_condition(lambda: fired.append(1))
    gc.trigger()
    wait_for(lambda: fired or errors, message='the guard condition callback')
    if kind == 'events':
        # No node of the stack creates a guard condition; a node that did would stop its spin.
        assert not fired and 'Guard conditions not supported' in str(errors[0])
    else:
        assert fired and not errors


def _matched_pair(make_node, name):
    node = make_node(name)
    got = []
    sub = node.create_subscription(String, f'{name}_topic', got.append, 10)
    pub = node.create_publisher(String, f'{name}_topic', 10)
    wait_for(lambda: pub.get_subscription_count() > 0, message='matched')
    return node, sub, pub, got


def test_exclusive_subscription(spun):
    make_node, kind, _ = spun
    node, sub, pub, got = _matched_pair(make_node, 'excl')
    taken = ExclusiveSubscription(node, sub)
    waiter = taken.acquire()
    sent = [str(i) for i in range(8)]   # within the keep-last 10 of both ends
    for data in sent:
        pub.publish(String(data=data))
    mine = []
    while len(mine) < len(sent) and not got:
        if not any(waiter.wait(30_000_000_000)):
            break   # nothing more within 30 s: the assertion below says what arrived
        msg = waiter.take()
        while msg is not None:
            mine.append(msg.data)
            msg = waiter.take()
    # Every message to the waiter, none to the executor's callback.
    assert mine == sent and not got
    taken.release()

    def published_and_received():
        pub.publish(String(data='back'))
        return bool(got)
    wait_for(published_and_received, message='the executor has the subscription back')


def test_inline_taker(spun):
    make_node, _, _ = spun
    node = make_node('inline')
    inline = []
    done = threading.Event()
    state = {}

    def primary(msg):
        inline.append(msg.data)
        if msg.data == '0':
            # Take the rest past the executor, inside this callback (the golf controller's way).
            taker = state.setdefault('taker', InlineTaker(node, [primary]))
            m = taker.next(5_000_000_000)
            while m is not None and m.data != '2':
                inline.append(m.data)
                m = taker.next(5_000_000_000)
            if m is not None:
                inline.append(m.data)
            done.set()
    node.create_subscription(String, 'inline_topic', primary, 10)
    pub = node.create_publisher(String, 'inline_topic', 10)
    wait_for(lambda: pub.get_subscription_count() > 0, message='matched')
    for i in range(3):
        pub.publish(String(data=str(i)))
    wait_for(done.is_set, message='the inline takes')
    assert inline == ['0', '1', '2']

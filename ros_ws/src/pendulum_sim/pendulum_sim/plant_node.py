"""The plant node: a simulated pendulum rig that plays the hardware role.

It offers the hardware contract of the stack (see "The hardware contract" in README.md):

* publishes ``joint_states`` (``sensor_msgs/JointState``: names, angles [rad],
  rates [rad/s] and the effort actually applied [N m]) once per period, stamped
  with plant time;
* takes ``joint_commands`` (``pendulum_msgs/JointCommand``), rejecting (and
  counting) wrong-length or non-finite commands, saturating the rest at
  ``max_effort``;
* a stale-command watchdog on a steady clock that zeroes the effort and latches
  a fault until ``~/reset`` (armed by the first accepted command);
* ``~/estop`` (``std_srvs/Trigger``, latched) and ``~/reset``
  (``pendulum_msgs/Reset``);
* ``~/status`` (``pendulum_msgs/PlantStatus``) a few times a second;
* for the golf model, the ball: ``golf/impact`` (``pendulum_msgs/GolfImpact``).

It is a managed (lifecycle) node: parameters are read on *configure*, the loop
runs while *active*. With ``autostart`` (default) it configures and activates
itself, so ``ros2 run pendulum_sim plant`` alone gives a running plant.

Clock modes: ``realtime`` runs a deadline-driven loop at the period on its own
thread (zero-order hold of the newest command); ``lockstep`` publishes
``/clock`` and steps only when the command answering the last state has arrived
(deterministic: two runs with one seed give identical trajectories).
"""

import gc
import math
import os
import sys
import threading
import time

from builtin_interfaces.msg import Time as TimeMsg
import numpy as np
from pendulum_common.node_main import run_node
from pendulum_common.params import ParameterSpec, declare_all, validate_change
from pendulum_common.qos import (
    CLOCK_QOS,
    COMMAND_QOS,
    LATCHED_QOS,
    LOCKSTEP_STREAM_QOS,
    STATUS_PUBLISHER_QOS,
    STREAM_PUBLISHER_QOS,
)
from pendulum_common.rt_wait import SubscriptionWaiter
from pendulum_common.timing import (
    SPIN_MARGIN_NS,
    PeriodStats,
    deadline_sleep,
    promote_other_threads,
    try_realtime,
)
from pendulum_msgs.msg import GolfImpact, JointCommand, PlantStatus
from pendulum_msgs.srv import Reset
from rclpy.duration import Duration
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from pendulum_sim.core.ball_station import BallStation
from pendulum_sim.core.hardware import Imperfections, SimulatedPlant, validate_effort
from pendulum_sim.core.models import MODEL_MODULES, load_model, make_params

PARAMETERS = [
    ParameterSpec('model', 'furuta', 'Plant model', choices=tuple(MODEL_MODULES),
                  read_only=True),
    ParameterSpec('parameter_set', '', "Named parameter set of the model ('' = its default)",
                  read_only=True),
    ParameterSpec('period', 0.0015, 'Control period [s]', range=(1e-4, 0.1)),
    ParameterSpec('clock_mode', 'realtime', 'realtime (deadline loop) or lockstep (/clock)',
                  choices=('realtime', 'lockstep')),
    ParameterSpec('max_effort', 200.0, 'Saturation of every actuated joint [N m]',
                  range=(1e-3, 1e4), runtime=True),
    ParameterSpec('watchdog_timeout', 0.01, 'No fresh command for this long: zero effort and '
                  'fault [s] (steady clock; armed by the first command)', range=(1e-3, 10.0),
                  runtime=True),
    ParameterSpec('lockstep_timeout', 5.0, 'Lockstep: wall time to wait for the command '
                  'answering a state before the watchdog trips [s]', range=(1e-3, 600.0),
                  runtime=True),
    ParameterSpec('initial_position', [0.0], 'Initial joint angles [rad] (one value: the '
                  "model's default state)", vector=True),
    ParameterSpec('initial_velocity', [0.0], 'Initial joint rates [rad/s] (one value: zeros)',
                  vector=True),
    ParameterSpec('autostart', True, 'Configure and activate on start (ros2 run gives a '
                  'running plant)', read_only=True),
    ParameterSpec('status_rate', 5.0, 'Rate of ~/status [Hz]', range=(0.1, 100.0)),
    ParameterSpec('substeps', 1, 'RK4 steps per period', range=(1, 100)),
    ParameterSpec('realtime_priority', 0, 'SCHED_FIFO priority of the loop thread (0: off; '
                  'falls back to normal scheduling where not permitted)', range=(0, 99)),
    ParameterSpec('cpu', -1, 'CPU to pin the loop thread to (-1: no affinity)', range=(-1, 1023)),
    ParameterSpec('imperfections.encoder_counts', 0, 'Encoder counts per revolution (0: exact)',
                  range=(0, 1 << 24)),
    ParameterSpec('imperfections.position_noise_std', 0.0, 'Angle noise [rad]', range=(0.0, 1.0)),
    ParameterSpec('imperfections.velocity_noise_std', 0.0, 'Rate noise [rad/s]',
                  range=(0.0, 100.0)),
    ParameterSpec('imperfections.actuation_delay', 0.0, 'Actuation delay [s]', range=(0.0, 1.0)),
    ParameterSpec('imperfections.command_drop_probability', 0.0, 'Share of commands lost',
                  range=(0.0, 0.99)),
    ParameterSpec('imperfections.parameter_mismatch', 0.0, 'Relative spread of the true '
                  'parameters around the nominal ones', range=(0.0, 0.5)),
    ParameterSpec('imperfections.seed', 0, 'Seed of noise, drops and mismatch',
                  range=(0, 2**31 - 1)),
    ParameterSpec('ball.enabled', True, 'Tee up a golf ball (furuta model only)'),
    ParameterSpec('ball.position', 0.0, 'Base angle of the ball [rad]', range=(-math.pi, math.pi)),
    ParameterSpec('ball.window', 0.5, 'Contact window of the base angle [rad] (paper: 0.5)',
                  range=(1e-3, math.pi)),
    ParameterSpec('ball.loft', math.radians(12.0), 'Club loft [rad] (paper: 12 deg)',
                  range=(0.0, 1.5)),
    ParameterSpec('ball.flight_model', 'davies', 'Aerodynamic coefficients of the flight',
                  choices=('davies', 'bearman_harvey', 'smits_smith', 'ferguson2022')),
]
RUNTIME = {p.name for p in PARAMETERS if p.runtime}
# How long one wait for acknowledgements lasts before the held-back publication is retried.
HOLD_BACK_POLL_NS = 50_000_000
# Longest stall of the realtime loop that is integrated away [periods]; beyond it the plant
# time falls behind the wall clock (a stalled machine), which the controller sees as a gap.
MAX_CATCH_UP = 200


def stamp_from_ns(ns):
    return TimeMsg(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def stamp_to_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class PlantNode(LifecycleNode):
    """Lifecycle node wrapping a :class:`~pendulum_sim.core.hardware.SimulatedPlant`."""

    def __init__(self, node_name='plant', **kwargs):
        super().__init__(node_name, **kwargs)
        declare_all(self, PARAMETERS)
        model = load_model(self.get_parameter('model').value)
        self._model = model
        # Model parameters are parameters of the node too (model_params.<field>), with the
        # chosen set's values as defaults, so a YAML file can override any of them.
        base = make_params(model, self.get_parameter('parameter_set').value)
        self._model_param_names = []
        for field, value in vars(base).items():
            name = f'model_params.{field}'
            self.declare_parameter(name, value)
            self._model_param_names.append((name, field))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._lock = threading.Condition()
        self._running = threading.Event()
        self._thread = None
        self.hw = None
        self._reset_counters()

    # -- parameters -------------------------------------------------------
    def _on_set_parameters(self, params):
        configured = self.hw is not None
        return validate_change(PARAMETERS, params, configured, RUNTIME,
                               apply=self._apply_runtime)

    def _apply_runtime(self, name, value):
        if self.hw is None:
            return
        if name == 'max_effort':
            self.hw.max_effort = float(value)
        elif name == 'watchdog_timeout':
            self._watchdog_timeout = float(value)
        elif name == 'lockstep_timeout':
            self._lockstep_timeout = float(value)

    def _param(self, name):
        return self.get_parameter(name).value

    def _build(self):
        overrides = {field: self._param(name) for name, field in self._model_param_names}
        params = make_params(self._model, self._param('parameter_set'), overrides)
        imp = Imperfections(**{
            key: self._param(f'imperfections.{key}') for key in (
                'encoder_counts', 'position_noise_std', 'velocity_noise_std', 'actuation_delay',
                'command_drop_probability', 'parameter_mismatch', 'seed')})
        n = len(self._model.JOINT_NAMES)
        x0 = np.asarray(self._model.default_initial_state(), dtype=float)
        pos, vel = list(self._param('initial_position')), list(self._param('initial_velocity'))
        if len(pos) == n:
            x0[:n] = pos
        elif pos == [0.0] and self._model.NAME == 'furuta' and self._param('ball.enabled'):
            # The hanging head would rest on the ball: start with the base opposite it.
            x0[0] = math.remainder(self._param('ball.position') + math.pi, 2 * math.pi)
        elif pos != [0.0]:
            raise ValueError(f'initial_position must have {n} entries, got {len(pos)}')
        if len(vel) == n:
            x0[n:] = vel
        elif vel != [0.0]:
            raise ValueError(f'initial_velocity must have {n} entries, got {len(vel)}')
        hw = SimulatedPlant(self._model, params, self._param('period'), self._param('max_effort'),
                            imp, x0=x0, substeps=self._param('substeps'))
        ball = None
        if self._model.NAME == 'furuta' and self._param('ball.enabled'):
            ball = BallStation(hw.params, self._param('ball.position'), self._param('ball.window'),
                               self._param('ball.loft'), self._param('ball.flight_model'))
        return hw, ball, x0

    # -- lifecycle ----------------------------------------------------------
    def on_configure(self, state):
        try:
            self.hw, self.ball, self._x0 = self._build()
        except ValueError as exc:
            self.get_logger().error(f'configure failed: {exc}')
            self._fault_reason = str(exc)
            return TransitionCallbackReturn.FAILURE
        self._period_ns = int(round(self._param('period') * 1e9))
        self._clock_mode = self._param('clock_mode')
        self._watchdog_timeout = self._param('watchdog_timeout')
        self._lockstep_timeout = self._param('lockstep_timeout')
        self._reset_counters()
        stream_qos = (LOCKSTEP_STREAM_QOS if self._clock_mode == 'lockstep'
                      else STREAM_PUBLISHER_QOS)
        self._joint_pub = self.create_lifecycle_publisher(JointState, 'joint_states', stream_qos)
        self._impact_pub = self.create_lifecycle_publisher(GolfImpact, 'golf/impact', LATCHED_QOS)
        self._clock_pub = (self.create_publisher(Clock, '/clock', CLOCK_QOS)
                           if self._clock_mode == 'lockstep' else None)
        self._status_pub = self.create_publisher(PlantStatus, '~/status', STATUS_PUBLISHER_QOS)
        self._cmd_sub = self.create_subscription(JointCommand, 'joint_commands', self._on_command,
                                                 COMMAND_QOS)
        self._reset_srv = self.create_service(Reset, '~/reset', self._on_reset)
        self._estop_srv = self.create_service(Trigger, '~/estop', self._on_estop)
        self._status_timer = self.create_timer(1.0 / self._param('status_rate'),
                                               self._publish_status)
        self._joint_msg = JointState()
        self._joint_msg.name = list(self._model.JOINT_NAMES)
        self.get_logger().info(
            f'configured: model={self._model.NAME} period={self._param("period") * 1e3:.3f} ms '
            f'clock_mode={self._clock_mode} max_effort={self.hw.max_effort} N m')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        ret = super().on_activate(state)
        self._running.set()
        target = self._realtime_loop if self._clock_mode == 'realtime' else self._lockstep_loop
        self._thread = threading.Thread(target=target, name='plant-loop', daemon=True)
        self._thread.start()
        self.get_logger().info('active')
        return ret

    def on_deactivate(self, state):
        self._stop_loop()
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        self._stop_loop()
        self.destroy_subscription(self._cmd_sub)
        for srv in (self._reset_srv, self._estop_srv):
            self.destroy_service(srv)
        self.destroy_timer(self._status_timer)
        self.destroy_lifecycle_publisher(self._joint_pub)
        self.destroy_lifecycle_publisher(self._impact_pub)
        self.destroy_publisher(self._status_pub)
        if self._clock_pub is not None:
            self.destroy_publisher(self._clock_pub)
        self.hw = None
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        self._stop_loop()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        self._stop_loop()
        self._fault('lifecycle error')
        return TransitionCallbackReturn.SUCCESS

    def _stop_loop(self):
        self._running.clear()
        with self._lock:
            self._lock.notify_all()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        self._thread = None
        if self.hw is not None:
            with self._lock:
                self.hw.stop()

    def destroy_node(self):
        self._stop_loop()
        return super().destroy_node()

    # -- commands, services -------------------------------------------------
    def _reset_counters(self):
        self._tick = 0
        self._fault_flag = False
        self._fault_reason = ''
        self._estop = False
        self._armed = False
        self._pending = None          # lockstep: command answering the current state
        self._last_cmd_time = 0.0     # steady clock of the last accepted command
        self._state_ns = 0            # stamp of the last published state
        self._reset_ns = 0            # stamp of the last state published before ~/reset
        self.counts = dict(received=0, applied=0, rejected=0, dropped=0, watchdog_trips=0,
                           overruns=0, impacts=0, held_back=0)
        self.last_reject_reason = ''
        self._stats = PeriodStats()

    def _on_command(self, msg):
        with self._lock:
            self.counts['received'] += 1
            if self.hw is None:
                return
            try:
                effort = validate_effort(msg.effort, self.hw.n_inputs)
            except ValueError as exc:
                self._reject(str(exc))
                return
            answers = stamp_to_ns(msg.state_stamp)
            if self._clock_mode == 'lockstep' and answers != self._state_ns:
                self._reject('command answers a stale state')
                return
            if answers != 0 and answers <= self._reset_ns:
                # Computed for a state from before the reset (it was in flight): applying it
                # would re-arm the watchdog for a controller that may already have stopped.
                self._reject('command answers a state from before the last reset')
                return
            if self._fault_flag or self._estop:
                return  # latched: nothing is applied until reset
            self._last_cmd_time = time.monotonic()
            self._armed = True
            self._pending = effort
            self._lock.notify_all()

    def _reject(self, reason):
        self.counts['rejected'] += 1
        if reason != self.last_reject_reason:
            self.get_logger().warning(f'command rejected: {reason}')
        self.last_reject_reason = reason

    def _fault(self, reason):
        if not self._fault_flag:
            self.get_logger().error(f'fault: {reason}; effort zeroed until ~/reset')
        self._fault_flag = True
        self._fault_reason = reason
        self._pending = None
        if self.hw is not None:
            self.hw.stop()

    def _on_estop(self, request, response):
        with self._lock:
            self._estop = True
            self._pending = None
            if self.hw is not None:
                self.hw.stop()
        self.get_logger().warning('e-stop: effort zeroed, latched until ~/reset')
        response.success = True
        response.message = 'e-stop latched; call ~/reset to clear'
        return response

    def _on_reset(self, request, response):
        with self._lock:
            if self.hw is None:
                response.success = False
                response.message = 'plant is not configured'
                return response
            n = len(self._model.JOINT_NAMES)
            pos = list(request.position) or list(self._x0[:n])
            vel = list(request.velocity) or list(self._x0[n:])
            try:
                self.hw.reset(pos, vel)
            except ValueError as exc:
                response.success = False
                response.message = str(exc)
                return response
            if self.ball is not None:
                self.ball.reset()
            self._reset_ns = self._state_ns
            self._fault_flag = False
            self._fault_reason = ''
            self._estop = False
            self._armed = False
            self._pending = None
            self._lock.notify_all()
        self.get_logger().info('reset: faults and e-stop cleared, watchdog disarmed')
        response.success = True
        response.message = 'reset'
        return response

    # -- the loops ------------------------------------------------------------
    def _step(self):
        """Advance one period (lock held): apply the command, integrate, sense the ball."""
        hw = self.hw
        if self._pending is not None and not (self._fault_flag or self._estop):
            hw.write(self._pending)
            self.counts['applied'] += 1
            self.counts['dropped'] = hw.dropped
        self._pending = None
        x_prev = hw.x.copy()
        t_prev = hw.t
        hw.advance()
        self._tick += 1
        if self.ball is not None and not self.ball.hit:
            shot = self.ball.check(t_prev, x_prev, hw.x, hw.period)
            if shot is not None:
                hw.set_state(shot.impact.post_state)
                self.counts['impacts'] += 1
                return shot
        return None

    def _publish_state(self, stamp_ns):
        reading = self.hw.read()
        msg = self._joint_msg
        stamp = msg.header.stamp  # reused: no message allocated per tick
        stamp.sec, stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        msg.position = reading.position.tolist()
        msg.velocity = reading.velocity.tolist()
        msg.effort = reading.effort.tolist()
        self._state_ns = stamp_ns
        if self._clock_mode == 'lockstep':
            self._publish_held_back(self._joint_pub, msg)
        else:
            self._joint_pub.publish(msg)

    def _publish_held_back(self, publisher, msg):
        """Publish on a keep-all stream (lock held), waiting while a slow reader fills it.

        A full history refuses the sample; the lock is released while the writer waits for
        the readers' acknowledgements, so commands, services and statuses go on meanwhile.
        """
        waited_ns = 0
        while True:
            try:
                publisher.publish(msg)
                break
            except _rclpy.RCLError:
                if not self.context.ok():
                    raise
                if not self._running.is_set():
                    return  # stopping: nobody waits for this state
            if waited_ns == 0:
                self.counts['held_back'] += 1
            start = time.monotonic_ns()
            self._lock.release()
            try:
                publisher.wait_for_all_acked(Duration(nanoseconds=HOLD_BACK_POLL_NS))
            finally:
                self._lock.acquire()
            waited_ns += time.monotonic_ns() - start
        if waited_ns:
            self.get_logger().warning(
                f'{publisher.topic_name}: held back {waited_ns * 1e-9:.3f} s by a subscriber '
                'that had not acknowledged 5000 messages (lockstep: nothing is lost)')

    def _publish_shot(self, shot, stamp_ns):
        imp, flight = shot.impact, shot.flight
        msg = GolfImpact()
        msg.header.stamp = stamp_from_ns(stamp_ns)
        msg.header.frame_id = 'world'
        msg.pre_state = [float(v) for v in imp.pre_state]
        msg.post_state = [float(v) for v in imp.post_state]
        msg.head_speed = float(imp.head_speed)
        msg.ball_speed = float(imp.ball_speed)
        msg.launch_angle = float(imp.launch_angle)
        msg.spin = float(imp.spin)
        msg.carry = float(flight.carry)
        msg.apex = float(flight.apex)
        msg.flight_time = float(flight.flight_time)
        self._impact_pub.publish(msg)
        self.get_logger().info(
            f'impact: head {imp.head_speed:.2f} m/s, ball {imp.ball_speed:.2f} m/s at '
            f'{math.degrees(imp.launch_angle):.1f} deg, carry {flight.carry:.1f} m')

    def _check_watchdog(self, now):
        if (self._armed and not self._fault_flag
                and now - self._last_cmd_time > self._watchdog_timeout):
            self.counts['watchdog_trips'] += 1
            self._fault(f'watchdog: no command for {now - self._last_cmd_time:.4f} s')

    def _realtime_loop(self):
        self._guarded(self._realtime_ticks)

    def _lockstep_loop(self):
        self._guarded(self._lockstep_ticks)

    def _guarded(self, loop):
        # On SIGINT rclpy shuts the context down under the loop's feet: a failed publish
        # then ends the loop quietly (the effort is zeroed either way).
        try:
            loop()
        except Exception as exc:  # noqa: BLE001 - the loop thread must not die silently
            if self.context.ok():
                self.get_logger().fatal(f'plant loop failed: {exc!r}')
                raise
        finally:
            if self.hw is not None:
                with self._lock:
                    self.hw.stop()

    def _realtime_ticks(self):
        priority = self._param('realtime_priority')
        granted = try_realtime(priority, self._param('cpu'), self.get_logger())
        if granted['sched_fifo'] and priority > 1:
            # The executor and DDS threads of this process just below the loop: otherwise a
            # preempted one holding the GIL stalls the loop (see promote_other_threads).
            promote_other_threads(priority - 1, self.get_logger())
        period = self._period_ns
        clock = self.get_clock()
        waiter = self._own_commands()
        trace = self._trace_open()
        gc_enabled = self._gc_pause()
        try:
            deadline = time.perf_counter_ns() + period
            # States are stamped on the plant's own time grid (ROS time at activation plus
            # ticks x period), not with the instant of publication: a preemption between the
            # step and the stamp would otherwise pair a state with the wrong time. Missed
            # periods are integrated (below), so the grid stays on the wall clock.
            epoch_ns = clock.now().nanoseconds - self._tick * period
            last = None
            while self._running.is_set():
                # Commands are taken as they come until shortly before the deadline (a wait
                # set, no executor), then the loop spins to the deadline.
                self._await_commands(waiter, deadline - SPIN_MARGIN_NS, trace)
                deadline_sleep(deadline)
                now = time.perf_counter_ns()
                if last is not None:
                    self._stats.add((now - last) * 1e-9)
                last = now
                self._take_commands(waiter, trace)  # the last ones before the step
                missed = int((now - deadline) // period)
                with self._lock:
                    if self.hw is None:
                        break
                    self._check_watchdog(time.monotonic())
                    if missed > 0:
                        # Fell behind: a real rig's physics does not wait, so the missed
                        # periods are integrated now (the command held) and the state about to
                        # be published is the one of this instant; one state, not a burst.
                        self.counts['overruns'] += missed
                        deadline += missed * period
                        for _ in range(min(missed, MAX_CATCH_UP)):
                            caught = self._step()
                            if caught is not None:
                                self._publish_shot(caught, epoch_ns + self._tick * period)
                    shot = self._step()
                    stamp_ns = epoch_ns + self._tick * period
                    self._publish_state(stamp_ns)
                self._trace_state(trace, stamp_ns)
                if shot is not None:
                    self._publish_shot(shot, stamp_ns)
                self._gc_step()
                deadline += period
        finally:
            self._release_commands()
            self._gc_resume(gc_enabled)
            self._trace_save(trace)

    def _lockstep_ticks(self):
        # Commands come through the executor here (unlike the realtime loop): the plant waits
        # for each answer anyway. No subscriber of the streams loses a message however far it
        # falls behind: the keep-all publishers hold the loop back (_publish_held_back).
        period = self._period_ns
        clock_msg = Clock()
        while self._running.is_set():
            with self._lock:
                if self.hw is None:
                    break
                stamp_ns = self._tick * period
                clock_msg.clock.sec, clock_msg.clock.nanosec = divmod(stamp_ns, 1_000_000_000)
                self._publish_held_back(self._clock_pub, clock_msg)
                self._publish_state(stamp_ns)
                latched = self._fault_flag or self._estop
                # Before the first command nobody drives the plant: hold the state and
                # re-offer it. Faulted or stopped: step on at the real-time pace.
                wait = (self.hw.period if latched
                        else self._lockstep_timeout if self._armed else 0.1)
                answered = self._lock.wait_for(
                    lambda: self._pending is not None or not self._running.is_set(), wait)
                if not self._running.is_set():
                    break
                if not answered and not latched:
                    if not self._armed:
                        continue
                    self.counts['watchdog_trips'] += 1
                    self._fault(f'lockstep: no command answering the state within '
                                f'{self._lockstep_timeout:.3f} s')
                shot = self._step()
            if shot is not None:
                self._publish_shot(shot, self._tick * period)

    # -- the loop's own command path (no executor), garbage collector, trace ----------------
    def _own_commands(self):
        """Take ``joint_commands`` on the loop thread from a private wait set.

        rclpy's executor rebuilds its whole wait set in Python for every message (several
        hundred microseconds here); the loop waits on the command subscription alone and hands
        each message to :meth:`_on_command` itself. The subscription leaves the node's list
        (so the executor stops waiting on it) until :meth:`_release_commands`.
        """
        subs = self._subscriptions
        if self._cmd_sub in subs:
            subs.remove(self._cmd_sub)
            # Its QoS event handlers too: they share the reader's wake-up in the RMW, so an
            # executor still waiting on them wakes for every command, finds nothing ready and
            # rebuilds its wait set again: a hot loop fighting this thread for the GIL (half
            # the periods missed with a commanding controller, docs/benchmarks.md).
            self._cmd_events = list(self._cmd_sub.event_handlers)
            for handler in self._cmd_events:
                self.remove_waitable(handler)
            self._wake_executor()
        return SubscriptionWaiter(self.context, [self._cmd_sub])

    def _release_commands(self):
        if self._cmd_sub not in self._subscriptions:
            self._subscriptions.append(self._cmd_sub)
            for handler in getattr(self, '_cmd_events', ()):
                self.add_waitable(handler)
            self._cmd_events = []
            self._wake_executor()

    def _take_commands(self, waiter, trace):
        """Hand every waiting command to :meth:`_on_command`; return how many."""
        n = 0
        while True:
            msg = waiter.take()
            if msg is None:
                return n
            n += 1
            if trace is not None:
                self._trace_command(trace, msg)
            self._on_command(msg)

    def _await_commands(self, waiter, until_ns, trace):
        """Take commands as they arrive until ``until_ns`` (perf_counter_ns)."""
        while self._running.is_set():
            remaining = until_ns - time.perf_counter_ns()
            if remaining <= 0:
                return
            if waiter.wait(min(remaining, 50_000_000))[0]:
                self._take_commands(waiter, trace)

    def _gc_pause(self):
        """Freeze what exists and pause the collector for the loop; collect young objects
        at a known place in the cycle instead (:meth:`_gc_step`)."""
        enabled = gc.isenabled()
        gc.freeze()  # (no full collection first: it takes ~0.1 s in a big process)
        gc.disable()
        self._gc_ticks = 0
        return enabled

    def _gc_step(self):
        self._gc_ticks += 1
        if self._gc_ticks % 1000 == 0:  # right after a publication: the slack of the period
            gc.collect(1 if self._gc_ticks % 10_000 == 0 else 0)

    def _gc_resume(self, enabled):
        gc.unfreeze()
        if enabled:
            gc.enable()

    def _trace_open(self):
        """Per-tick trace for the benchmarks when PENDULUM_PLANT_TRACE names a file."""
        path = os.environ.get('PENDULUM_PLANT_TRACE')
        if not path:
            return None
        n = 1 << 19
        return {'path': path, 'i': -1, 'stamp_ns': np.zeros(n, np.int64),
                'pub_perf_ns': np.zeros(n, np.int64), 'cmd_perf_ns': np.zeros(n, np.int64),
                'in_time': np.zeros(n, bool)}

    def _trace_state(self, trace, stamp_ns):
        if trace is None or trace['i'] + 1 >= trace['stamp_ns'].size:
            return
        i = trace['i'] = trace['i'] + 1
        trace['pub_perf_ns'][i] = time.perf_counter_ns()
        trace['stamp_ns'][i] = stamp_ns

    def _trace_command(self, trace, msg):
        i = trace['i']
        if i < 0:
            return
        stamp = stamp_to_ns(msg.state_stamp)
        for j, in_time in ((i, True), (i - 1, False)):  # the state just out, or the one before
            if j >= 0 and trace['stamp_ns'][j] == stamp and not trace['cmd_perf_ns'][j]:
                trace['cmd_perf_ns'][j] = time.perf_counter_ns()
                trace['in_time'][j] = in_time
                return

    def _trace_save(self, trace):
        if trace is None:
            return
        n = trace['i'] + 1
        np.savez(trace['path'], **{k: v[:n] for k, v in trace.items()
                                    if isinstance(v, np.ndarray)})

    def _publish_status(self):
        if self.hw is None:
            return
        # Two controllers commanding one rig fight each other; no message field tells their
        # commands apart, so the plant refuses to be driven while it sees more than one.
        publishers = self.count_publishers(self._cmd_sub.topic_name)
        with self._lock:
            if publishers > 1 and self._armed and not self._fault_flag:
                self._fault(f'{publishers} publishers on {self._cmd_sub.topic_name}; '
                            'one controller at a time')
            msg = PlantStatus()
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.model = self._model.NAME
            msg.clock_mode = self._clock_mode
            msg.lifecycle_state = 'active' if self._running.is_set() else 'inactive'
            msg.fault = self._fault_flag
            msg.fault_reason = self._fault_reason
            msg.estop = self._estop
            msg.watchdog_armed = self._armed
            msg.ticks = self._tick
            c = self.counts
            msg.overruns = c['overruns']
            msg.commands_received = c['received']
            msg.commands_applied = c['applied']
            msg.commands_rejected = c['rejected']
            msg.commands_dropped = c['dropped']
            msg.watchdog_trips = c['watchdog_trips']
            msg.held_back = c['held_back']
            msg.period_mean_s, msg.period_p99_s, msg.period_max_s = self._stats.summary()
            msg.applied_effort = self.hw.applied_effort.tolist()
        self._status_pub.publish(msg)

    # -- views for tests and tools --------------------------------------------
    @property
    def fault(self):
        return self._fault_flag

    @property
    def ticks(self):
        """Integration steps taken since configure."""
        return self._tick

    @property
    def state(self):
        """True plant state (copy), for tests."""
        with self._lock:
            return None if self.hw is None else self.hw.x.copy()


def _autostart(node):
    if not node.get_parameter('autostart').value:
        return
    if node.trigger_configure() != TransitionCallbackReturn.SUCCESS:
        raise ValueError(f'cannot configure: {node._fault_reason}')
    node.trigger_activate()


def main(args=None):
    """Entry point of ``ros2 run pendulum_sim plant``."""
    return run_node('plant', PlantNode, args, start=_autostart)


if __name__ == '__main__':
    sys.exit(main())

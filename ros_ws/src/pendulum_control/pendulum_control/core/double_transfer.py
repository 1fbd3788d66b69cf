"""Phase state machine of the double pendulum state transfers (seed 001, Sec. III, Fig. 10).

The machine is given a chain of targets (``'DD-UD-UU'``, ``'DD-UD-LC-UU'``, ...) and runs one
*leg* per pair, each leg one of the paper's paths:

==========  ======  ===========================================================================
leg         path    law (phase names in brackets)
==========  ======  ===========================================================================
DD -> UD    11      link-1 energy control toward the UD energy [swing_up], then LQR at UD
                    with the arm brought back [stabilize_UD]
UD -> UU    9       link-2 energy control ``U2 -> 2 m2 g l2 + alpha`` under the two-step rule
                    [pump_link2], then LQR at UU [stabilize_UU]
UD -> LC    16      the same law with the larger ``alpha_lc``: link 2 rotates [limit_cycle]
LC -> UU    13      ``alpha`` lowered to ``alpha_uu``, capture at UU [pump_link2, stabilize_UU]
LC -> UD    14      ``U2 -> 0`` under the robust law, capture at UD [drain_link2, stabilize_UD]
UU -> LC    15      robust link-1 law + link-2 energy to ``alpha_lc`` [pump_link2, limit_cycle]
UU -> UD    (2.2)   robust (quadratic) stabilisation of link 1, link 2 drained [drain_link2]
UD -> DD    (down)  link-1 energy drained, arm damped [release, stabilize_DD]
==========  ======  ===========================================================================

A leg ends when the machine has *held* its target for ``dwell`` seconds (the final target is held
until the machine is stopped; ``hold_time`` reports how long). The paper's two-step rule
(Sec. III 2.4) is :meth:`DoubleTransfer._link2_law`: the energy term only acts while
``(theta1, theta1')`` are near Up-Down; the robust link-1 law acts always.
"""

from dataclasses import dataclass
import math

import numpy as np
from pendulum_common.core.spec import (
    document_fields,
    field_spec,
    from_mapping,
    positive,
    to_mapping,
    validate,
)
from pendulum_sim.core import double_furuta as df

from pendulum_control.core import double_control as dc

TARGETS = ('DD', 'UD', 'UU', 'DU', 'LC')

# (from, to) -> (paper path label, first phase)
LEGS = {
    ('DD', 'UD'): ('11', 'swing_up'),
    ('UD', 'UU'): ('9', 'pump_link2'),
    ('UD', 'LC'): ('16', 'pump_link2'),
    ('LC', 'UU'): ('13', 'pump_link2'),
    ('LC', 'UD'): ('14', 'drain_link2'),
    ('UU', 'LC'): ('15', 'pump_link2'),
    ('UU', 'UD'): ('UU-UD', 'drain_link2'),
    ('UD', 'DD'): ('UD-DD', 'release'),
}

# Shortest chain from an equilibrium to a target when no path is given.
DEFAULT_CHAINS = {
    ('DD', 'UD'): 'DD-UD', ('DD', 'UU'): 'DD-UD-UU', ('DD', 'LC'): 'DD-UD-LC',
    ('UD', 'UU'): 'UD-UU', ('UD', 'LC'): 'UD-LC', ('UD', 'DD'): 'UD-DD',
    ('UU', 'UD'): 'UU-UD', ('UU', 'LC'): 'UU-LC', ('UU', 'DD'): 'UU-UD-DD',
    ('LC', 'UU'): 'LC-UU', ('LC', 'UD'): 'LC-UD', ('LC', 'DD'): 'LC-UD-DD',
}


@document_fields
@dataclass(frozen=True)
class DoubleConfig:
    """Tunables of the transfer machine (SI units), validated at construction."""

    v_max: float = positive(60.0, 'rad/s^2', 'Arm acceleration limit of every law')
    k_e1: float = positive(200.0, '(rad/s^2)/(J rad/s)', 'Link-1 energy gain (path 11)')
    kick: float = positive(8.0, 'rad/s^2', 'Start of the swing from rest')
    v_swing: float = positive(15.0, 'rad/s^2', 'Arm acceleration limit of the swing-up')
    k_arm: float = positive(0.5, '1/s', 'Arm-rate damping during the swing-up')
    capture_ud: float = positive(0.35, 'rad', '|theta1| window for the UD capture')
    k_tilt: float = positive(100.0, 'rad/(J rad/s)', 'Link-2 energy law as a tilt of link 1')
    tilt_max: float = positive(0.2, 'rad', 'Limit of that tilt')
    lead: float = positive(0.15, 's', 'Phase lead of the tilt law')
    k_e2: float = positive(1.0e5, '(rad/s^2)/J^2', 'Link-2 energy gain (paths 9, 13, 15, 16)')
    v_e2_max: float = positive(25.0, 'rad/s^2', 'Limit of the link-2 energy term')
    alpha_uu: float = positive(0.01, 'J', 'U2d = 2 m2 g l2 + alpha_uu on the way to UU')
    alpha_lc: float = positive(0.08, 'J', "The limit cycle's scalar parameter (sets its period)")
    near_ud: float = positive(0.8, 'rad', "Two-step rule: energy law while |th1| + 0.2|th1'| is "
                          'below it')
    capture_uu: float = positive(0.35, 'rad', '|theta2| window for the UU capture')
    capture_uu_v: float = positive(100.0, '', "UU capture: LQR cost-to-go e'Pe below it (arm "
                               'excluded)')
    gamma: float = positive(100.0, '', 'H-infinity level of the robust link-1 design')
    r_robust: float = positive(0.1, '', 'Control weight of the robust link-1 design')
    dwell: float = positive(2.0, 's', 'Hold at an intermediate target before the next leg')
    settle_tol: float = positive(0.1, 'rad', '|theta1|, |theta2| errors counted as at the target')
    lc_turns: int = field_spec(3, range=(1, None), description=(
        'Full rotations of link 2 that make the limit cycle reached'))
    leg_timeout: float = positive(60.0, 's', 'A leg not done by then aborts the transfer')
    arm_rate_max: float = positive(40.0, 'rad/s', 'Arm faster than this: recover (swing up again)')
    max_recoveries: int = field_spec(3, range=(0, None), description=(
        'Link-1 recoveries allowed per transfer'))

    def __post_init__(self):
        validate(self)

    @classmethod
    def from_dict(cls, d):
        """Build from a mapping of field names (missing ones take defaults).

        Raises
        ------
        ValueError
            Unknown key, or a value out of its range (the message names the field).
        """
        return from_mapping(cls, d)

    def to_dict(self):
        """Plain ``dict`` of the fields."""
        return to_mapping(self)


def parse_path(path, start=None, target=None):
    """Chain of equilibria from ``path`` (``'DD-UD-UU'``) or from ``start``/``target``.

    Raises
    ------
    ValueError
        Unknown name, or a leg of the chain that no law implements.
    """
    if path:
        chain = [s.strip().upper() for s in path.replace('>', '-').split('-') if s.strip()]
    else:
        if start == target:
            chain = [start]
        elif (start, target) in DEFAULT_CHAINS:
            chain = DEFAULT_CHAINS[(start, target)].split('-')
        else:
            raise ValueError(f'no transfer from {start} to {target}')
    for name in chain:
        if name not in TARGETS:
            raise ValueError(f'unknown equilibrium {name!r} in path {path!r}; '
                             f'known: {", ".join(TARGETS)}')
    if target is not None and chain[-1] != target:
        raise ValueError(f'path {path!r} does not end at the target {target}')
    if start is not None and chain[0] != start:
        raise ValueError(f'path {"-".join(chain)} does not start at the current state {start}')
    for a, b in zip(chain, chain[1:], strict=False):
        if (a, b) not in LEGS:
            raise ValueError(f'no law for the leg {a}->{b}; legs: '
                             + ', '.join(f'{x}->{y}' for x, y in LEGS))
    return chain


def classify(x, tol=0.25, rate_tol=1.5):
    """Name of the equilibrium ``x`` is near (any arm angle), or ``''``."""
    x = np.asarray(x, dtype=float)
    if abs(x[4]) > rate_tol or abs(x[5]) > 2.0 * rate_tol:
        return ''
    for name in ('DD', 'UD', 'UU', 'DU'):
        eq = df.EQUILIBRIA[name]
        if abs(dc.wrap(x[1] - eq[1])) < tol and abs(dc.wrap(x[2] - eq[2])) < tol:
            return name
    return ''


class DoubleTransfer:
    """The transfer machine: ``start(t, x, path)``, then ``step(t, x) -> torque`` each period.

    Attributes
    ----------
    phase : str
        ``idle``, a law's phase (module docstring), ``done`` (never: the final target is held)
        or ``aborted``.
    equilibrium : str
        The equilibrium (or ``LC``) the state is currently at, ``''`` in between.
    log : list of (t, phase)
        Phase entries.
    leg_times : list of dict
        One per finished leg: ``path`` label, ``from``, ``to``, ``t_start``, ``t_reached``.
    """

    def __init__(self, p, config=None):
        self.p = p
        self.config = config or DoubleConfig()
        c = self.config
        self.lqr_ud = dc.lqr_at('UD', p)
        self.lqr_uu = dc.lqr_at('UU', p)
        self.robust = dc.robust_link1_design(p, gamma=c.gamma, r=c.r_robust)
        self.phase = 'idle'
        self.equilibrium = ''
        self.abort_reason = ''
        self.log = []
        self.leg_times = []
        self.chain = []
        self.leg = 0
        self.t_leg = 0.0
        self.t_phase = 0.0
        self.t_reached = None      # when the current leg's target was first held
        self.t_hold = None         # start of the current uninterrupted hold at the target
        self.hold_time = 0.0
        self.arm_ref = 0.0
        self.effort = 0.0
        self.v = 0.0
        self._near = False
        self._recovering = False
        self._t_ud = None
        self.recoveries = 0
        self.theta1_ref = 0.0
        self._turns = 0.0
        self._last_t = None
        self._last_th2 = None

    # -- control flow ----------------------------------------------------------------------
    def start(self, t, x, path=None, target=None):
        """Begin the chain ``path`` (or the default one to ``target``) from the state ``x``."""
        start = classify(x, tol=0.5, rate_tol=3.0) or None
        self.chain = parse_path(path, start=start if not path else None, target=target)
        if start is not None and path and self.chain[0] != start:
            raise ValueError(f'path {path} starts at {self.chain[0]} but the state is at {start}')
        self.leg = 0
        self.leg_times = []
        self.log = []
        self.recoveries = 0
        self._recovering = False
        self.abort_reason = ''
        self.hold_time = 0.0
        if len(self.chain) == 1:
            self._enter(t, self._hold_phase(self.chain[0]), x)
        else:
            self._begin_leg(t, x)

    def abort(self, t, reason):
        self.abort_reason = reason
        self._enter(t, 'aborted', None)

    @property
    def target(self):
        return self.chain[-1] if self.chain else ''

    @property
    def leg_target(self):
        return self.chain[min(self.leg + 1, len(self.chain) - 1)] if self.chain else ''

    @property
    def path_taken(self):
        """Paper path labels of the legs begun so far, e.g. ``'11,9'``."""
        return ','.join(LEGS[(a, b)][0] for a, b in
                        zip(self.chain[:self.leg + 2], self.chain[1:self.leg + 2], strict=False))

    def _begin_leg(self, t, x):
        a, b = self.chain[self.leg], self.chain[self.leg + 1]
        self.t_leg = t
        self.t_reached = None
        self.t_hold = None
        self._turns = 0.0
        self._recovering = False
        self._enter(t, LEGS[(a, b)][1], x)

    def _enter(self, t, phase, x):
        self.phase = phase
        self.t_phase = t
        self.log.append((t, phase))
        if x is not None and phase.startswith('stabilize'):
            self.arm_ref = 2.0 * math.pi * round(x[0] / (2.0 * math.pi))
        self._near = False

    def _hold_phase(self, name):
        return {'UD': 'stabilize_UD', 'UU': 'stabilize_UU', 'DD': 'stabilize_DD',
                'LC': 'limit_cycle'}[name]

    # -- the laws ------------------------------------------------------------------------
    def _alpha(self):
        return self.config.alpha_lc if self.leg_target == 'LC' else self.config.alpha_uu

    def _link2_law(self, x, alpha, drain=False):
        """Two-step rule: near Up-Down the link-2 energy law, far from it the robust law.

        Both act through the robust link-1 law: near Up-Down its reference tilt of link 1 is
        the energy law ``theta1_ref = sat(k_tilt (U2d - U2) (-cos theta2) theta2', tilt_max)``
        (tilting link 1 accelerates joint 2 sideways, ``L1 g k1 / m11 theta1``, and
        ``dU2/dt = -m2 l2 cos(theta2) theta2' a_joint2``), far from it the reference is upright.
        """
        c, p = self.config, self.p
        d = abs(dc.wrap(x[1])) + 0.2 * abs(x[4])
        if self._near:
            self._near = d < 1.5 * c.near_ud
        else:
            self._near = d < c.near_ud
        ref = 0.0
        if self._near:
            u2d = 0.0 if drain else 2.0 * p.m2 * p.g * p.l2 + alpha
            e = dc.link2_energy(x, p) - u2d
            if not drain and abs(x[5]) < 0.2 and abs(dc.wrap(x[2] - math.pi)) < 0.05:
                ref = c.tilt_max  # the law vanishes at theta2' = 0: start link 2 swinging
            else:
                # Phase lead: the tilt follows its reference with a lag, so use the rate of
                # link 2 predicted ``lead`` seconds ahead (pendulum about a fixed pivot).
                w0sq = p.m2 * p.g * p.l2 / (p.J2 + p.m2 * p.l2**2)
                th2 = x[2] + c.lead * x[5]
                w2 = x[5] + c.lead * w0sq * math.sin(x[2])
                ref = dc.sat(c.k_tilt * e * math.cos(th2) * w2, c.tilt_max)
        self.theta1_ref = ref
        return self.robust(x, theta0_ref=self.arm_ref, theta1_ref=ref)

    def _control(self, t, x):
        c, p, ph = self.config, self.p, self.phase
        if ph == 'swing_up':
            v = dc.link1_energy_law(x, p, c.k_e1, c.v_swing, kick=c.kick) - c.k_arm * x[3]
        elif ph == 'stabilize_UD':
            v = self.lqr_ud(x, self.arm_ref)
        elif ph == 'stabilize_UU':
            v = self.lqr_uu(x, self.arm_ref)
        elif ph in ('pump_link2', 'limit_cycle'):
            v = self._link2_law(x, self._alpha())
        elif ph == 'drain_link2':
            v = self._link2_law(x, 0.0, drain=True)
        elif ph == 'release':
            v = dc.link1_energy_law(x, p, c.k_e1, c.v_max, e_target=0.0) - c.k_arm * x[3]
        elif ph == 'stabilize_DD':
            e1 = dc.link1_energy(x, p)
            v = (-2.0 * dc.sat(x[0] - self.arm_ref, 1.0) - 3.0 * x[3]
                 + dc.sat(c.k_e1 * e1 * math.cos(x[1]) * x[4], 0.3 * c.v_max))
        else:
            return 0.0
        return dc.sat(v, c.v_max)

    # -- guards ----------------------------------------------------------------------------
    def _at(self, name, x):
        c = self.config
        if name == 'LC':
            return self.phase == 'limit_cycle' and self._turns >= c.lc_turns
        eq = df.EQUILIBRIA[name]
        return (abs(dc.wrap(x[1] - eq[1])) < c.settle_tol
                and abs(dc.wrap(x[2] - eq[2])) < c.settle_tol
                and abs(x[4]) < 1.0 and abs(x[5]) < 1.0)

    def _transitions(self, t, x):
        c, ph = self.config, self.phase
        th1, th2 = dc.wrap(x[1]), dc.wrap(x[2] - math.pi)
        # Guards first: link 1 fell during a link-2 law, or the arm ran away.
        if ph in ('pump_link2', 'drain_link2', 'limit_cycle') and abs(th1) > 1.2:
            self._recover(t, x, f'link 1 fell in {ph}')
        elif ph not in ('release', 'stabilize_DD') and abs(x[3]) > c.arm_rate_max:
            self._recover(t, x, f'arm ran away in {ph}')
        elif ph == 'swing_up' and abs(th1) < c.capture_ud and abs(x[4]) < 4.0:
            self._enter(t, 'stabilize_UD', x)
        elif ph == 'pump_link2':
            if self.leg_target == 'UU':
                e = self.lqr_uu.error(x, self.arm_ref)
                e[0] = 0.0
                if (abs(dc.wrap(x[2])) < c.capture_uu and abs(th1) < 0.3
                        and float(e @ self.lqr_uu.P @ e) < c.capture_uu_v):
                    self._enter(t, 'stabilize_UU', x)
            elif self.leg_target == 'LC' and dc.link2_energy(x, self.p) > (
                    2.0 * self.p.m2 * self.p.g * self.p.l2 + 0.5 * self._alpha()):
                self._enter(t, 'limit_cycle', x)
                self._turns = 0.0
        elif ph == 'drain_link2':
            if abs(th1) < 0.3 and abs(th2) < 0.3 and abs(x[5]) < 1.5:
                self._enter(t, 'stabilize_UD', x)
        elif ph == 'release' and dc.link1_energy(x, self.p) < 0.05 * dc.link1_energy_ud(self.p):
            self._enter(t, 'stabilize_DD', x)
        # Falling out of a stabilised equilibrium: back to the leg's transfer law.
        elif ph == 'stabilize_UD' and abs(th1) > 0.8:
            self._fallback(t, x)
        elif ph == 'stabilize_UU' and (abs(th1) > 0.8 or abs(dc.wrap(x[2])) > 0.8):
            self._fallback(t, x)

    def _fallback(self, t, x):
        """Lost a stabilised equilibrium: back to the leg's law, or recover link 1 first."""
        if len(self.chain) < 2:
            self._recover(t, x, f'fell out of {self.phase}')
            return
        self._reopen_last_leg(t)
        a, b = self.chain[self.leg], self.chain[self.leg + 1]
        first = LEGS[(a, b)][1]
        if first == 'swing_up' or abs(dc.wrap(x[1])) > 1.2:
            self._recover(t, x, f'fell out of {self.phase}')
        else:
            self._enter(t, first, x)

    def _reopen_last_leg(self, t):
        if len(self.chain) >= 2 and self.leg >= len(self.chain) - 1:
            # Lost the final target: redo the last leg (its hold starts again).
            self.leg = len(self.chain) - 2
            if self.leg_times:
                self.leg_times.pop()
            self.t_leg = t
            self.t_reached = None
            self.t_hold = None

    def _recover(self, t, x, why):
        """Link 1 fell (or the arm ran away): swing it up again to Up-Down, then resume the
        current leg from there (at most ``max_recoveries`` times, then abort)."""
        self.recoveries += 1
        if self.recoveries > self.config.max_recoveries:
            self.abort(t, f'{why}; {self.config.max_recoveries} recoveries used')
            return
        self._reopen_last_leg(t)
        self._recovering = True
        self.t_leg = t
        self.t_hold = None
        self._enter(t, 'swing_up', x)

    def _check_recovered(self, t, x):
        """After a recovery swing-up: resume the leg once Up-Down has been held ``dwell``."""
        if not self._recovering or self.phase != 'stabilize_UD':
            return
        if self._at('UD', x):
            if self._t_ud is None:
                self._t_ud = t
            if t - self._t_ud >= self.config.dwell:
                self._recovering = False
                self._t_ud = None
                if self.leg_target != 'UD' and self.leg < len(self.chain) - 1:
                    # Every leg not ending at UD starts, from UD, with the link-2 law.
                    self._enter(t, 'pump_link2', x)
        else:
            self._t_ud = None

    def _track_turns(self, x):
        if self._last_th2 is not None:
            self._turns += abs(dc.wrap(x[2] - self._last_th2)) / (2.0 * math.pi)
        self._last_th2 = x[2]

    # -- one period ------------------------------------------------------------------------
    def step(self, t, x):
        """Motor torque [N m] answering the state ``x`` at time ``t`` [s]."""
        x = np.asarray(x, dtype=float)
        if self.phase in ('idle', 'aborted', 'done'):
            self.effort = 0.0
            return 0.0
        if not np.all(np.isfinite(x)):
            self.abort(t, 'non-finite state')
            return 0.0
        self._track_turns(x)
        self._transitions(t, x)
        self._check_recovered(t, x)
        if self.phase == 'aborted':
            self.effort = 0.0
            return 0.0
        self.v = self._control(t, x)
        self.effort = dc.pfl_torque(x, self.v, self.p)
        self._update_progress(t, x)
        return self.effort

    def _update_progress(self, t, x):
        c = self.config
        final = self.leg >= len(self.chain) - 1
        name = self.chain[-1] if final else self.leg_target
        at = self._at(name, x)
        eq = classify(x)
        self.equilibrium = 'LC' if self.phase == 'limit_cycle' else eq
        if at:
            if self.t_hold is None:
                self.t_hold = t
            if self.t_reached is None:
                self.t_reached = t
        elif name != 'LC':
            self.t_hold = None
        self.hold_time = 0.0 if self.t_hold is None else t - self.t_hold
        if not final:
            if self.t_reached is None and t - self.t_leg > c.leg_timeout:
                self.abort(t, f'leg {self.chain[self.leg]}->{name} timed out')
                return
            last = self.leg == len(self.chain) - 2
            done = at and self.hold_time >= (0.0 if (last or name == 'LC') else c.dwell)
            if done:
                self.leg_times.append({
                    'path': LEGS[(self.chain[self.leg], name)][0],
                    'from': self.chain[self.leg], 'to': name,
                    't_start': self.t_leg, 't_reached': self.t_reached,
                })
                self.leg += 1
                if self.leg >= len(self.chain) - 1:
                    self.t_hold = t
                    self.t_reached = t
                    self.hold_time = 0.0
                    self._enter(t, self._hold_phase(self.chain[-1]), x)
                else:
                    self._begin_leg(t, x)
        elif self.t_reached is None and t - self.t_leg > c.leg_timeout:
            self.abort(t, f'target {name} not reached')

    def status(self):
        """Quantities for ``~/status`` and the figures."""
        return {'phase': self.phase, 'equilibrium': self.equilibrium, 'effort': self.effort,
                'v': self.v, 'leg': self.leg, 'hold_time': self.hold_time,
                'target': self.target, 'path_taken': self.path_taken}

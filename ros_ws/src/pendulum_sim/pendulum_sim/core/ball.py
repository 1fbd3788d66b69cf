"""Golf ball constants (Rules of Golf limits, the ball the paper's rig struck).

The mass is the maximum and the diameter the minimum the Rules of Golf allow
(1.620 oz, 1.680 in): a regulation ball is at those limits within a fraction
of a percent, so they stand for "a golf ball" here.
"""

from dataclasses import dataclass
import math

from pendulum_common.core.spec import Specified, document_fields, positive


@document_fields
@dataclass(frozen=True)
class Ball(Specified):
    """A golf ball as a rigid sphere, validated at construction.

    The inertia factor ``k`` (``I = k m r^2``) is 0.4 for the uniform solid sphere; a real
    ball's dense core puts it nearer 0.38-0.40, which lowers the launch spin by a few percent
    (the spin scales as ``1/k`` at fixed tangential impulse).
    """

    mass: float = positive(0.04593, 'kg', 'Mass (45.93 g)')
    diameter: float = positive(0.04267, 'm', 'Diameter (42.67 mm)')
    inertia_factor: float = positive(0.4, '', 'k in I = k m r^2')

    @property
    def radius(self) -> float:
        """Radius [m]."""
        return 0.5 * self.diameter

    @property
    def area(self) -> float:
        """Frontal (cross-section) area ``pi r^2`` [m^2], the aerodynamic reference area."""
        return math.pi * self.radius**2

    @property
    def inertia(self) -> float:
        """Moment of inertia about a diameter, ``k m r^2`` [kg m^2]."""
        return self.inertia_factor * self.mass * self.radius**2

"""Typed errors of the tether model.

The model never lets a physically meaningless configuration leak out as NaN: each limit of
validity of the constant-tension circular-arc model has its own exception, so that a
simulator, a controller or a ROS node can tell a singular tether from a bad parameter.
"""


class ParameterError(ValueError):
    """A parameter is outside its allowed range; the message names it and the range."""


class TetherModelError(ArithmeticError):
    """Base class of the configurations in which the arc model has no valid solution."""


class StraightTetherError(TetherModelError):
    """The tether would have to be (nearly) straight while carrying current.

    A straight current-carrying tether needs unbounded tension to balance the Lorentz force
    (paper, Sec. V, discussion of Fig. 7). The solver raises this once the tension needed
    exceeds the configured maximum (by default the tether's yield load).
    """


class ZeroCurrentError(TetherModelError):
    """The tether current is (nearly) zero: no Lorentz force and no control authority.

    With I -> 0 the tension of the massless tether vanishes and the resistor can no longer
    act on the subsatellite (Eqs. 11 and 14).
    """


class InfeasibleResistanceError(TetherModelError):
    """The total circuit resistance Res = Res_u + Res_i is not positive (or not finite)."""


class NonFiniteStateError(TetherModelError):
    """A state or input value is NaN or infinite."""

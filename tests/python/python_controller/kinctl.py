"""A controller a user writes in Python and exports with PythonFMU (`pythonfmu build -f
kinctl.py`), for the scorecard's tests (test_score_python.py): the controller's interface, and
voltages from a kinematic law on the pose error (wheel speeds of v = v_r + 2 e1, omega =
omega_r + 3 e3, times 10 V s/m per wheel): simple, and it tracks badly on purpose."""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class kinctl(Fmi2Slave):
    """The kinematic controller, the voltages computed in the step from the inputs before it."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = self.y = self.phi = 0.0
        self.x_ref = self.y_ref = self.phi_ref = 0.0
        self.v_ref = 0.5
        self.omega_ref = 1.0
        self.u1 = self.u2 = 0.0
        for n in ("x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"):
            self.register_variable(Real(n, causality=Fmi2Causality.input))
        for n in ("u1", "u2"):
            self.register_variable(Real(n, causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        c, s = math.cos(self.phi), math.sin(self.phi)
        e1 = c * (self.x_ref - self.x) + s * (self.y_ref - self.y)
        e3 = self.phi_ref - self.phi
        v = self.v_ref + 2.0 * e1
        w = self.omega_ref + 3.0 * e3
        self.u1 = 10.0 * (v + 0.75 * w)
        self.u2 = 10.0 * (v - 0.75 * w)
        return True

"""A mass on a spring and damper driven by an input force, integrated inside each
communication step by semi-implicit (symplectic) Euler with a fixed number of substeps:
the pythonfmu Co-Simulation FMU that Spindle's import is compared against fmpy with."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Oscillator(Fmi2Slave):

    author = "Spindle test suite"
    description = "Driven mass-spring-damper, m x'' + d x' + c x = force"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.mass = 2.0
        self.stiffness = 50.0
        self.damping = 0.8
        self.substeps = 10.0
        self.force = 0.0
        self.x = 0.1
        self.v = 0.0
        for name in ("mass", "stiffness", "damping", "substeps"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        self.register_variable(Real("force", causality=Fmi2Causality.input))
        self.register_variable(Real("x", causality=Fmi2Causality.output))
        self.register_variable(Real("v", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        n = max(1, int(self.substeps))
        h = step_size / n
        for _ in range(n):
            a = (self.force - self.damping * self.v - self.stiffness * self.x) / self.mass
            self.v += h * a
            self.x += h * self.v
        return True

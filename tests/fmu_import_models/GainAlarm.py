"""A pythonfmu Co-Simulation slave for the import tests: y = k·u, alarm = (y > threshold),
and fmi2DoStep fails (a Python exception: fmi2Fatal) once a step would pass failAt."""
from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability, Real, Boolean


class GainAlarm(Fmi2Slave):
    description = "y = k*u with an alarm above a threshold"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 0.0
        self.k = 2.0
        self.threshold = 1.0
        self.failAt = 1e30
        self.y = 0.0
        self.alarm = False
        tunable = Fmi2Variability.tunable
        self.register_variable(Real("u", causality=Fmi2Causality.input, description="input (1)"))
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=tunable, description="gain (1)"))
        self.register_variable(Real("threshold", causality=Fmi2Causality.parameter, variability=tunable, description="alarm level of y (1)"))
        self.register_variable(Real("failAt", causality=Fmi2Causality.parameter, variability=tunable, description="time after which doStep raises (s)"))
        self.register_variable(Real("y", causality=Fmi2Causality.output, description="k*u (1)"))
        self.register_variable(Boolean("alarm", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete, description="y > threshold"))

    def do_step(self, current_time, step_size):
        if current_time + step_size > self.failAt:
            raise RuntimeError(f"failAt = {self.failAt} s reached")
        self.y = self.k * self.u
        self.alarm = self.y > self.threshold
        return True

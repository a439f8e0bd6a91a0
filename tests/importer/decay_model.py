"""A foreign FMU for the importer tests, built with pythonfmu.

First-order lag with explicit Euler per communication step:
    dx/dt = (gain * u + bias - x) / tau   while `on`,
so the result depends on the step sizes, the input interpolation and the start values, which is
what an importer comparison must pin down.
"""
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String


class Decay(Fmi2Slave):

    author = "ies project tests"
    description = "first-order lag driven by a continuous, a discrete and a Boolean input"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau = 2.0
        self.gain = 1.0
        self.u = 0.0
        self.bias = 0
        self.on = True
        self.x = 1.0
        self.n = 0
        self.active = True
        self.label = "decay"
        self.register_variable(Real("tau", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("gain", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Integer("bias", causality=Fmi2Causality.input, variability=Fmi2Variability.discrete))
        self.register_variable(Boolean("on", causality=Fmi2Causality.input, variability=Fmi2Variability.discrete))
        self.register_variable(String("label", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("x", causality=Fmi2Causality.output))
        self.register_variable(Integer("n", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))
        self.register_variable(Boolean("active", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))

    def do_step(self, current_time, step_size):
        if self.on:
            self.x += step_size * (self.gain * self.u + self.bias - self.x) / self.tau
        self.n += 1
        self.active = bool(self.on)
        return True

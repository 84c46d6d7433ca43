// The Reference FMUs' Van der Pol oscillator (mu = 1) as the only block.
model VanDerPol "Van der Pol oscillator as a Model Exchange FMU block"
  Fmi.ModelExchange osc(fmu = "VanDerPol.fmu") "the FMU";
  output Real x0 "first state";
  output Real x1 "second state";
equation
  connect(osc.x0, x0);
  connect(osc.x1, x1);
  annotation(experiment(StopTime = 20, Interval = 0.01, Tolerance = 1e-9));
end VanDerPol;

// The Reference FMUs' Dahlquist (x' = -k x, x(0) = 1) as the only block; k set by name.
model Dahlquist "Dahlquist test equation as a Model Exchange FMU block"
  Fmi.ModelExchange fmu(fmu = "Dahlquist.fmu", k = 2) "the FMU";
  output Real x "its state";
equation
  connect(fmu.x, x);
  annotation(experiment(StopTime = 2, Interval = 0.01, Tolerance = 1e-9));
end Dahlquist;

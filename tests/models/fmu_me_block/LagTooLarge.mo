// The lag FMU refuses inputs above uMax: a step beyond it at t = 0.5 s stops the run.
model LagTooLarge "an input the FMU refuses"
  Blocks.Sources.Step target(height = 10, startTime = 0.5) "step to 10 m";
  Fmi.ModelExchange lag(fmu = "lag_me.fmu", uMax = 5) "the lag";
  output Real x(unit = "m") "the lag's output";
equation
  connect(target.y, lag.u);
  connect(lag.y, x);
  annotation(experiment(StopTime = 1, Interval = 0.01));
end LagTooLarge;

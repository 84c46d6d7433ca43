// A first-order lag driven by a unit step: the "hello world" of Spindle.
// Analytic solution: y(t) = 0 for t < t0, k*height*(1 - exp(-(t - t0)/T)) after.
model FirstOrder "step into a first-order lag"
  parameter Real T = 200*ms "time constant of the lag";
  parameter Real k = 2 "static gain";
  parameter Real t0 = 0.1*s "time of the step";
  Blocks.Sources.Step step(height = 1, startTime = t0) "unit step";
  Blocks.Continuous.FirstOrder lag(k = k, T = T) "the lag";
  output Real y "lag output";
equation
  connect(step.y, lag.u);
  connect(lag.y, y);
  annotation(experiment(StartTime = 0, StopTime = 1.5, Interval = 5e-3, Tolerance = 1e-8));
end FirstOrder;

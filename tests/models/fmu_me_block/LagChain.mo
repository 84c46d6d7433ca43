// A unit step through two instances of one Model Exchange FMU (first-order lags, time
// constant T each), the second driven by the first; the first's feedthrough output
// e = u - x integrated by a native block.
model LagChain "two lag FMU instances in series, a native integrator downstream"
  parameter Real T = 0.5 "time constant of both lags (s)";
  Blocks.Sources.Constant target(k = 1) "unit step at t = 0";
  Fmi.ModelExchange lag1(fmu = "lag_me.fmu", T = T) "first lag";
  Fmi.ModelExchange lag2(fmu = "lag_me.fmu", T = T) "second lag";
  Blocks.Continuous.Integrator area(k = 1) "integral of the first lag's error";
  output Real x1(unit = "m") "first lag's output";
  output Real x2(unit = "m") "second lag's output";
  output Real a "integral of u - x1 (m.s)";
equation
  connect(target.y, lag1.u);
  connect(lag1.y, lag2.u);
  connect(lag1.e, area.u);
  connect(lag1.y, x1);
  connect(lag2.y, x2);
  connect(area.y, a);
  annotation(experiment(StopTime = 3, Interval = 0.01, Tolerance = 1e-9));
end LagChain;

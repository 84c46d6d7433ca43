// The lag FMU in a loop through its feedthrough output: u = 1 - k·e with e = u - x, so
// u = (1 + k·x)/(1 + k) is an algebraic loop the assembly tears.
model LagLoop "the lag FMU's feedthrough output fed back to its input"
  Blocks.Sources.Constant one(k = 1) "reference";
  Fmi.ModelExchange lag(fmu = "lag_me.fmu", T = 0.5) "the lag";
  Blocks.Math.Gain k(k = 1) "feedback gain";
  Blocks.Math.Add sum(k1 = 1, k2 = -1) "1 - k e";
  output Real x(unit = "m") "the lag's output";
equation
  connect(one.y, sum.u1);
  connect(lag.e, k.u);
  connect(k.y, sum.u2);
  connect(sum.y, lag.u);
  connect(lag.y, x);
  annotation(experiment(StopTime = 3, Interval = 0.01, Tolerance = 1e-9));
end LagLoop;

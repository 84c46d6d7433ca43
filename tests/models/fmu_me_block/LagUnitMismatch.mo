// An FMU output in m connected to an output declared in rad/s: a located unit error.
model LagUnitMismatch "wrong unit on a Model Exchange FMU port"
  Blocks.Sources.Constant target(k = 1) "target";
  Fmi.ModelExchange lag(fmu = "lag_me.fmu") "the lag";
  output Real w(unit = "rad/s") "not a position";
equation
  connect(target.y, lag.u);
  connect(lag.y, w);
end LagUnitMismatch;

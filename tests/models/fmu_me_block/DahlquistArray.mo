// Three Dahlquist FMU blocks of one loaded archive (x' = -k x, x(0) = 1), element i
// given k = i by the split modifier: x[i] = e^(-i t).
model DahlquistArray "three Dahlquist Model Exchange FMU blocks, one decay rate each"
  Fmi.ModelExchange fmu[3](fmu = "Dahlquist.fmu", k = {1, 2, 3}) "the FMUs";
  output Real x[3] "their states";
equation
  for i in 1:3 loop
    connect(fmu[i].x, x[i]);
  end for;
  annotation(experiment(StopTime = 2, Interval = 0.01, Tolerance = 1e-9));
end DahlquistArray;

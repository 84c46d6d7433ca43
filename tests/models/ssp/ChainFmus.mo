// Three FMU blocks in a chain — a sine, a gain of 3, an integrator — the netlist the SSP
// tests (tests/ssp.rs) export as a package and run back.
model ChainFmus "sine FMU, gain FMU, integrator FMU"
  Fmi.CoSimulation src(fmu = "SineSource.fmu", communicationStep = 0.01) "the sine";
  Fmi.CoSimulation gain(fmu = "Gain.fmu", communicationStep = 0.01, k = 3) "three times the sine";
  Fmi.CoSimulation acc(fmu = "Accumulator.fmu", communicationStep = 0.01) "the integral";
  output Real y "the integral of 3·sin(2π·t)";
equation
  connect(src.y, gain.u);
  connect(gain.y, acc.u);
  connect(acc.y, y);
  annotation(experiment(StopTime = 1, Interval = 0.01));
end ChainFmus;

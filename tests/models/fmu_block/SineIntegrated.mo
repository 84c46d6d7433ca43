// SineSource.fmu (next to this file) into a native integrator, for the extrapolation test
// (tests/fmu_block.rs): with the sine held between points the integral is the left
// Riemann sum, with it extrapolated linearly the error is second order in h.
model SineIntegrated "sine FMU into a native integrator"
  parameter Real h = 0.01 "communication step (s)";
  parameter Real extrapolation = 0 "0: held between points, 1: linear from the last two";
  Fmi.CoSimulation src(fmu = "SineSource.fmu", communicationStep = h,
    extrapolation = extrapolation) "the sine";
  Blocks.Continuous.Integrator integral "its integral";
  output Real y "the integral";
equation
  connect(src.y, integral.u);
  connect(integral.y, y);
  annotation(experiment(StopTime = 1, Interval = 0.01, Tolerance = 1e-10));
end SineIntegrated;

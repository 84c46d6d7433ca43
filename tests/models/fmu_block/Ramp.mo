// A ramp of adjustable slope as a model without inputs, exported as an FMU for the
// test of arrays of FMU blocks (tests/fmu_block.rs): y = k·t exactly at every point.
model Ramp "a ramp of adjustable slope"
  parameter Real k = 1 "slope (1/s)";
  output Real y "k·t";
  Blocks.Sources.Constant slope(k = k) "the slope";
  Blocks.Continuous.Integrator integral "the integral of the slope";
equation
  connect(slope.y, integral.u);
  connect(integral.y, y);
  annotation(experiment(Tolerance = 1e-9));
end Ramp;

// y = k·u as a model, exported as an FMU for the SSP tests (tests/ssp.rs): its parameter
// k is what the package's parameter set binds.
model Gain "a gain with a parameter"
  parameter Real k = 1 "gain";
  input Real u "input";
  output Real y "k·u";
  Blocks.Math.Gain gain(k = k) "y = k·u";
equation
  connect(u, gain.u);
  connect(gain.y, y);
  annotation(experiment(Tolerance = 1e-9));
end Gain;

// A unit sine of 1 Hz as a model without inputs, exported as an FMU for the master
// algorithm tests (tests/fmu_block.rs): its output at every communication point is
// exactly sin(2π·t), so what the importer makes of it between points is all that differs.
model SineSource "a 1 Hz unit sine"
  output Real y "sin(2π·t)";
  Blocks.Sources.Sine sine(amplitude = 1, f = 1) "the sine";
equation
  connect(sine.y, y);
  annotation(experiment(Tolerance = 1e-9));
end SineSource;

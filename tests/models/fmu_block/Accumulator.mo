// An integrator as a model, exported as an FMU for the Gauss–Seidel test
// (tests/fmu_block.rs): y = ∫u, exact for the input it holds over each step.
model Accumulator "the integral of its input"
  input Real u "integrand";
  output Real y "integral of u from the start";
  Blocks.Continuous.Integrator integral "y = ∫u";
equation
  connect(u, integral.u);
  connect(integral.y, y);
  annotation(experiment(Tolerance = 1e-9));
end Accumulator;

// The FMI 3.0 Reference FMU StateSpace (tests/data/fmus/reference-fmus-3; A = B = C =
// D = I, so y = u·e^t) as a Co-Simulation block between native blocks with vector
// ports: its array input u[3] driven by a Mux, its array output y[3] read by a
// MatrixGain (the identity, so y passes unchanged). Test: tests/fmu_import3.rs.
model StateSpaceCs "the 3.0 StateSpace FMU as a Co-Simulation block, vector connections both sides"
  Blocks.Sources.Constant u1(k = 0.5) "first input";
  Blocks.Sources.Constant u2(k = -2) "second input";
  Blocks.Sources.Constant u3(k = 3) "third input";
  Blocks.Routing.Mux mux(n = {1, 1, 1}) "the input vector";
  Fmi.CoSimulation ss(fmu = "StateSpace.fmu", communicationStep = 0.05) "the FMU";
  Blocks.Math.MatrixGain gain(K = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}) "the output vector, unchanged";
  output Real y[3] "the FMU's outputs";
equation
  connect(u1.y, mux.u1);
  connect(u2.y, mux.u2);
  connect(u3.y, mux.u3);
  connect(mux.y, ss.u);
  connect(ss.y, gain.u);
  connect(gain.y, y);
  annotation(experiment(StopTime = 1, Interval = 0.05));
end StateSpaceCs;

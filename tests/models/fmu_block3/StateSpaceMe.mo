// The FMI 3.0 Reference FMU StateSpace as a Model Exchange block (its three states
// integrated with the netlist's), wired as in StateSpaceCs.mo. Test: tests/fmu_import3.rs.
model StateSpaceMe "the 3.0 StateSpace FMU as a Model Exchange block, vector connections both sides"
  Blocks.Sources.Constant u1(k = 0.5) "first input";
  Blocks.Sources.Constant u2(k = -2) "second input";
  Blocks.Sources.Constant u3(k = 3) "third input";
  Blocks.Routing.Mux mux(n = {1, 1, 1}) "the input vector";
  Fmi.ModelExchange ss(fmu = "StateSpace.fmu") "the FMU";
  Blocks.Math.MatrixGain gain(K = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}) "the output vector, unchanged";
  output Real y[3] "the FMU's outputs";
equation
  connect(u1.y, mux.u1);
  connect(u2.y, mux.u2);
  connect(u3.y, mux.u3);
  connect(mux.y, ss.u);
  connect(ss.y, gain.u);
  connect(gain.y, y);
  annotation(experiment(StopTime = 1, Interval = 0.05, Tolerance = 1e-8));
end StateSpaceMe;

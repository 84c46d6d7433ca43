// A two-element vector connected to the StateSpace FMU's three-element array input:
// refused with the sizes, at the connection. Test: tests/fmu_import3.rs.
model StateSpaceSizes "a vector of the wrong size into the 3.0 StateSpace FMU"
  Blocks.Sources.Constant u1(k = 0.5) "first input";
  Blocks.Sources.Constant u2(k = -2) "second input";
  Blocks.Routing.Mux mux(n = {1, 1}) "a vector of two";
  Fmi.CoSimulation ss(fmu = "StateSpace.fmu", communicationStep = 0.05) "the FMU";
equation
  connect(u1.y, mux.u1);
  connect(u2.y, mux.u2);
  connect(mux.y, ss.u);
  annotation(experiment(StopTime = 1, Interval = 0.05));
end StateSpaceSizes;

// Three instances of the Ramp FMU of tests/models/fmu_block/Ramp.mo, element i given
// the slope k = i by the split modifier: y[i] = i·t at the communication points.
model RampArray "three ramp FMUs of slopes 1, 2 and 3"
  Fmi.CoSimulation ramp[3](fmu = "Ramp.fmu", communicationStep = 0.1, k = {1, 2, 3}) "the ramps";
  output Real y[3] "their outputs";
equation
  for i in 1:3 loop
    connect(ramp[i].y, y[i]);
  end for;
  annotation(experiment(StopTime = 1, Interval = 0.1, Tolerance = 1e-9));
end RampArray;

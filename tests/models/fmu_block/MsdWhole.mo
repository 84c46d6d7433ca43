// models/mass_spring_damper.mo (a step force inside, no input) exported as
// MassSpringDamper.fmu (next to this file) and imported back as the only block.
model MsdWhole "the exported mass-spring-damper as a Co-Simulation block"
  parameter Real h = 0.01 "communication step (s)";
  Fmi.CoSimulation msd(fmu = "MassSpringDamper.fmu", communicationStep = h) "the FMU";
  output Real x "position (m)";
  output Real v "velocity (m/s)";
equation
  connect(msd.x, x);
  connect(msd.v, v);
  annotation(experiment(StopTime = 10, Interval = 0.01, Tolerance = 1e-8));
end MsdWhole;

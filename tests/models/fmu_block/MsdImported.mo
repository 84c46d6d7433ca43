// The round trip: DrivenMsd exported as DrivenMsd.fmu (next to this file) and imported as
// a Co-Simulation block, its mass set by name, driven by the same native sine.
model MsdImported "sine-driven mass-spring-damper FMU"
  parameter Real h = 1e-3 "communication step (s)";
  Blocks.Sources.Sine force(amplitude = 2, f = 0.5) "applied force";
  Fmi.CoSimulation plant(fmu = "DrivenMsd.fmu", communicationStep = h, m = 2) "the plant FMU";
  output Real x(unit = "m") "position (m)";
equation
  connect(force.y, plant.F);
  connect(plant.x, x);
  annotation(experiment(StopTime = 4, Interval = 0.01, Tolerance = 1e-9));
end MsdImported;

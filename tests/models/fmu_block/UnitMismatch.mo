// An FMU output in m connected to an output declared in rad/s: a located unit error.
model UnitMismatch "wrong unit on an FMU port"
  Blocks.Sources.Constant force(k = 1) "applied force";
  Fmi.CoSimulation plant(fmu = "DrivenMsd.fmu", communicationStep = 1e-3) "the plant FMU";
  output Real w(unit = "rad/s") "not a position";
equation
  connect(force.y, plant.F);
  connect(plant.x, w);
end UnitMismatch;

// The closed loop with the controller exported as Controller.fmu (next to this file) and
// imported in place of the native one.
model LoopImported "native plant, imported PI controller"
  parameter Real h = 1e-3 "communication step (s)";
  Blocks.Sources.Step setpoint(height = 0.1, startTime = 0.2) "position setpoint (m)";
  DrivenMsd plant(m = 2) "the plant";
  Fmi.CoSimulation ctrl(fmu = "Controller.fmu", communicationStep = h) "the controller FMU";
  output Real x(unit = "m") "position (m)";
equation
  connect(setpoint.y, ctrl.xRef);
  connect(plant.x, ctrl.x);
  connect(ctrl.F, plant.F);
  connect(plant.x, x);
  annotation(experiment(StopTime = 3, Interval = 0.01, Tolerance = 1e-9));
end LoopImported;

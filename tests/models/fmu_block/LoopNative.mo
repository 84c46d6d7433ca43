// The closed loop's reference: native plant and native controller.
model LoopNative "native plant, native PI controller"
  Blocks.Sources.Step setpoint(height = 0.1, startTime = 0.2) "position setpoint (m)";
  DrivenMsd plant(m = 2) "the plant";
  Controller ctrl "the controller";
  output Real x(unit = "m") "position (m)";
equation
  connect(setpoint.y, ctrl.xRef);
  connect(plant.x, ctrl.x);
  connect(ctrl.F, plant.F);
  connect(plant.x, x);
  annotation(experiment(StopTime = 3, Interval = 0.01, Tolerance = 1e-9));
end LoopNative;

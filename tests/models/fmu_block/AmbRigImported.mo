// The rig with its controller exported as AmbRigController.fmu (next to this file) and
// imported in place of the native one; the plant stays native.
model AmbRigImported "the rig, native plant, imported controller"
  parameter Real h = 1e-5 "communication step (s)";
  parameter Real extrapolation = 0 "0: outputs held between points, 1: linear";
  Blocks.Sources.Constant speed(k = 30000*rpm2radps) "spin speed (rad/s)";
  AmbRigPlant plant "rotor, bearings, sensors, amplifiers";
  Fmi.CoSimulation ctrl(fmu = "AmbRigController.fmu", communicationStep = h,
    extrapolation = extrapolation) "the controller FMU";
  output Real sensorPosition[4](unit = "m") "rotor displacement at the sensors";
equation
  connect(speed.y, plant.omega);
  connect(speed.y, ctrl.omega);
  for k in 1:4 loop
    connect(plant.sensorVoltage[k], ctrl.sensorVoltage[k]);
    connect(ctrl.command[k], plant.command[k]);
    connect(plant.sensorPosition[k], sensorPosition[k]);
  end for;
  annotation(experiment(StopTime = 0.02, Interval = 1e-4, Tolerance = 1e-8));
end AmbRigImported;

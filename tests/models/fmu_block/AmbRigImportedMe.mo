// The rig with its controller exported as AmbRigController.fmu (next to this file) and
// imported as Model Exchange in place of the native one; the plant stays native.
model AmbRigImportedMe "the rig, native plant, the controller imported as Model Exchange"
  Blocks.Sources.Constant speed(k = 30000*rpm2radps) "spin speed (rad/s)";
  AmbRigPlant plant "rotor, bearings, sensors, amplifiers";
  Fmi.ModelExchange ctrl(fmu = "AmbRigController.fmu") "the controller FMU, its states in the DAE";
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
end AmbRigImportedMe;

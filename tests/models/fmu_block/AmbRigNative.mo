// models/amb_rig.mo at its defaults (30,000 rpm) rebuilt from AmbRigPlant and
// AmbRigController: the all-native reference of the controller round trip.
model AmbRigNative "the rig, plant and controller native"
  Blocks.Sources.Constant speed(k = 30000*rpm2radps) "spin speed (rad/s)";
  AmbRigPlant plant "rotor, bearings, sensors, amplifiers";
  AmbRigController ctrl "the controller";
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
end AmbRigNative;

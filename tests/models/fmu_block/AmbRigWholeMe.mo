// models/amb_rig.mo exported whole as AmbRig.fmu (next to this file) and imported back as
// the only block, as Model Exchange; its spin-speed input keeps its start value (30,000 rpm).
model AmbRigWholeMe "the exported rig as a Model Exchange block"
  Fmi.ModelExchange rig(fmu = "AmbRig.fmu") "the rig FMU, its states in the DAE";
  output Real sensorPosition[4](unit = "m") "rotor displacement at the sensors";
equation
  for k in 1:4 loop
    connect(rig.sensorPosition[k], sensorPosition[k]);
  end for;
  annotation(experiment(StopTime = 0.02, Interval = 1e-4, Tolerance = 1e-8));
end AmbRigWholeMe;

// models/amb_rig.mo exported whole as AmbRig.fmu (next to this file) and imported back as
// the only block; its spin-speed input keeps its start value (30,000 rpm).
model AmbRigWhole "the exported rig as a Co-Simulation block"
  parameter Real h = 1e-4 "communication step (s)";
  Fmi.CoSimulation rig(fmu = "AmbRig.fmu", communicationStep = h) "the rig FMU";
  output Real sensorPosition[4](unit = "m") "rotor displacement at the sensors";
equation
  for k in 1:4 loop
    connect(rig.sensorPosition[k], sensorPosition[k]);
  end for;
  annotation(experiment(StopTime = 0.02, Interval = 1e-4, Tolerance = 1e-8));
end AmbRigWhole;

// tests/models/rigid_rotor4_driven.mo with the rotor replaced by its FMI 3.0 export
// (`spindle export --fmi 3 --block Rotors.RigidRotor4 -p e=2e-5 -p y0=1e-4 -p
// thetaY0=1e-3 -o Rotor4.fmu`) as a Model Exchange block: the force vector of the Mux
// into the FMU's array input fBearing[4], its array outputs read as vectors.
// Test: tests/fmu_import3.rs.
model Rotor4Imported "the driven free rotor, the rotor an imported FMI 3.0 FMU"
  Blocks.Sources.Constant speed(k = 1000) "spin speed (rad/s)";
  Blocks.Sources.Constant fyA(k = 20) "force at bearing A along Y (N)";
  Blocks.Sources.Constant fyB(k = -10) "force at bearing B along Y (N)";
  Blocks.Sources.Constant fzA(k = 5) "force at bearing A along Z (N)";
  Blocks.Sources.Constant fzB(k = 15) "force at bearing B along Z (N)";
  Blocks.Routing.Mux forces(n = {1, 1, 1, 1}) "the bearing forces [yA, yB, zA, zB]";
  Fmi.ModelExchange rotor(fmu = "Rotor4.fmu") "the rotor, its FMI 3.0 export";
  output Real bearingPosition[4](unit = "m") "rotor displacement at the bearings";
  output Real sensorVelocity[4](unit = "m/s") "rotor velocity at the sensors";
  output Real cgAngle[2](unit = "rad") "tilt angles";
  output Real phi(unit = "rad") "spin angle";
equation
  connect(fyA.y, forces.u1);
  connect(fyB.y, forces.u2);
  connect(fzA.y, forces.u3);
  connect(fzB.y, forces.u4);
  connect(forces.y, rotor.fBearing);
  connect(speed.y, rotor.omega);
  connect(rotor.bearingPosition, bearingPosition);
  connect(rotor.sensorVelocity, sensorVelocity);
  connect(rotor.cgAngle, cgAngle);
  connect(rotor.phi, phi);
  annotation(experiment(StartTime = 0, StopTime = 1, Interval = 0.001, Tolerance = 1e-6));
end Rotor4Imported;

// The library rotor Rotors.RigidRotor4 on its own, driven by constant inputs: the native
// counterpart of its FMI 3.0 export (`spindle export --fmi 3 --block Rotors.RigidRotor4`)
// run by fmpy with the same input and parameter values (tests/fmu_export3.rs). A free
// rotor spinning at 1000 rad/s, tilted at the start and unbalanced, pushed by four
// constant bearing forces: gyroscopic nutation and precession, and the drift of the net
// force.
model RigidRotor4Driven "a spinning, unbalanced free rotor pushed by constant bearing forces"
  Blocks.Sources.Constant speed(k = 1000) "spin speed (rad/s)";
  Blocks.Sources.Constant fyA(k = 20) "force at bearing A along Y (N)";
  Blocks.Sources.Constant fyB(k = -10) "force at bearing B along Y (N)";
  Blocks.Sources.Constant fzA(k = 5) "force at bearing A along Z (N)";
  Blocks.Sources.Constant fzB(k = 15) "force at bearing B along Z (N)";
  Blocks.Routing.Mux forces(n = {1, 1, 1, 1}) "the bearing forces [yA, yB, zA, zB]";
  Rotors.RigidRotor4 rotor(e = 2e-5, thetaY0 = 1e-3, y0 = 1e-4) "the rotor";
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
end RigidRotor4Driven;

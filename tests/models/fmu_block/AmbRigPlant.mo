// The plant of models/amb_rig.mo (rigid rotor, magnetic bearings, eddy-current sensors,
// PWM amplifiers) with the rig's default parameters, driven by coil command voltages:
// the native side of the controller round trip (AmbRigNative.mo, AmbRigImported.mo).
model AmbRigPlant "the rig's rotor, bearings, sensors and amplifiers"
  input Real command[4](unit = "V") "coil command voltages [yA, yB, zA, zB]";
  input Real omega(unit = "rad/s") "spin speed (rad/s)";
  output Real sensorVoltage[4](unit = "V") "sensor output voltages [yA, yB, zA, zB]";
  output Real sensorPosition[4](unit = "m") "true rotor displacement at the sensors";
  output Real coilCurrent[4](unit = "A") "coil control currents";
  Rotors.RigidRotor4 rotor(m = 19.6*lb, Ip = 64.8*lb*inch^2, It = 189.9*lb*inch^2,
    LmA = 3.644*inch, LmB = 3.166*inch, LsA = 5.274*inch, LsB = 5.086*inch,
    LuA = 2.375*inch, LuB = 1.625*inch, e = 0.000019*inch)
    "rigid rotor, 4 DOF at the c.g.";
  Bearings.MagneticBearing bearing[4](Ki = {9.3, 8.8, 9.3, 8.8}*lbf/A,
    Ks = {6900, 6160, 6900, 6160}*lbf/inch) "bearing force per control axis";
  Sensors.EddyCurrent sensor[4](each gain = 200*V/inch, each fCut = 3000*Hz,
    axisPhase = {0, 0, -pi/2, -pi/2}) "eddy-current sensors";
  Electrical.PwmAmplifier amp[4](each L = 5*mH, each R = 1*Ohm, each fBandwidth = 2000*Hz,
    each kDC = 1*A/V, each vMax = 150*V, each iMax = 10*A) "PWM amplifiers and coils";
equation
  connect(omega, rotor.omega);
  for k in 1:4 loop
    connect(rotor.sensorPosition[k], sensor[k].u);
    connect(rotor.phi, sensor[k].phi);
    connect(command[k], amp[k].u);
    connect(amp[k].i, bearing[k].i);
    connect(rotor.bearingPosition[k], bearing[k].x);
    connect(bearing[k].f, rotor.fBearing[k]);
    connect(sensor[k].y, sensorVoltage[k]);
    connect(rotor.sensorPosition[k], sensorPosition[k]);
    connect(amp[k].i, coilCurrent[k]);
  end for;
end AmbRigPlant;

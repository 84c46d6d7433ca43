// Rotor drop of the Preuss PLM rig into its catcher bearings: the levitated rig of
// models/amb_rig.mo (rotor, bearings, sensors, amplifiers, MIMO PD + lead controller;
// netlist repeated as in amb_rig_runup.mo) spinning freely at `rpm` (drive off, spin
// speed a state, Rotors.SpinInertia), with a catcher bearing (Bearings.CatcherBearing,
// radial clearance 0.009 in) at each magnetic bearing. At `faultTime` the amplifier
// commands are cut (the amplifiers then drive their coil currents to zero within their
// 2 kHz bandwidth); the bias flux alone, whose negative stiffness Ks pulls the rotor
// off centre, throws the rotor into the catchers, where it bounces, then whirls
// backward, mostly in the conical mode (journals nearly in antiphase; about 0.65 × the
// spin speed with these parameters), and runs down against the catcher friction. There
// is no gravity in the rotor model: the drop is driven by the negative stiffness
// (277 N at bearing A at the clearance).
//
// Outputs: the journal orbits at the catchers (orbitA, orbitB, to be plotted in the
// clearance circle), contact forces, penetrations, race speeds, friction and contact
// damping power, and the spin speed.
//
// USE:
//   spindle simulate models/amb_rig_drop.mo --vars 'orbit*,contactForce*,raceSpeed*,speed' \
//       --out drop.csv --plot drop.svg
model AmbRigDrop "Preuss PLM rig: levitated at speed, amplifiers off at faultTime, the rotor drops into catcher bearings of 0.009 in radial clearance (linear contact with damping, Coulomb friction spinning up the races) and runs down"

  // ---- fault and catcher bearings --------------------------------------------------------
  parameter Real rpm = 15000 "spin speed at the fault, in rpm";
  parameter Real faultTime = 10*ms "time at which the amplifier commands are cut";
  parameter Real clearance = 0.009*inch "radial clearance of the catcher bearings (thesis)";
  parameter Real kContact = 1e8 "catcher contact stiffness (N/m, assumed)";
  parameter Real dContact = 2000 "catcher contact damping (N.s/m, assumed)";
  parameter Real muCatcher = 0.1 "friction coefficient journal - inner race (assumed)";
  parameter Real windage = 1e-9 "windage drag coefficient (N.m.s2/rad2, assumed)";
  parameter Real y0 = 1*um "initial c.g. displacement along Y: without gravity the centred rotor is an unstable equilibrium of the unpowered bearings, and this sets the direction of the fall";

  // ---- rotor (thesis table 3.2) ----------------------------------------------------------
  parameter Real mass = 19.6*lb "rotor mass";
  parameter Real Ip = 64.8*lb*inch^2 "polar moment of inertia";
  parameter Real It = 189.9*lb*inch^2 "transverse moment of inertia about the c.g.";
  parameter Real LmA = 3.644*inch "c.g. to bearing A (A at +X)";
  parameter Real LmB = 3.166*inch "c.g. to bearing B (B at -X)";
  parameter Real LsA = 5.274*inch "c.g. to sensor A";
  parameter Real LsB = 5.086*inch "c.g. to sensor B";
  parameter Real LuA = 2.375*inch "c.g. to balance plane A";
  parameter Real LuB = 1.625*inch "c.g. to balance plane B";
  parameter Real eResidual = 0.000019*inch "residual mass eccentricity, ISO 1940 G2.5 at 50,000 rpm";

  // ---- bearings, sensors, amplifiers (as in amb_rig.mo) ------------------------------------
  parameter Real KiA = 9.3*lbf/A "current stiffness of bearing A";
  parameter Real KiB = 8.8*lbf/A "current stiffness of bearing B";
  parameter Real KsA = 6900*lbf/inch "negative position stiffness of bearing A";
  parameter Real KsB = 6160*lbf/inch "negative position stiffness of bearing B";
  parameter Real zetaS = 200*V/inch "sensor gain";
  parameter Real fs = 3000*Hz "sensor cutoff frequency";
  parameter Real fpa = 2000*Hz "amplifier current-loop bandwidth";

  // ---- controller (gains of amb_rig.mo) ------------------------------------------------------
  parameter Real fc = 3000*Hz "controller roll-off frequency";
  parameter Real kpTrans = 1.776952e5 "proportional gain, translational axes (V/m)";
  parameter Real kdTrans = 46.5826 "derivative gain, translational axes (V.s/m)";
  parameter Real kpTilt = 1792.184 "proportional gain, tilt axes (V.m/rad)";
  parameter Real kdTilt = 0.424578 "derivative gain, tilt axes (V.m.s/rad)";
  parameter Real fLeadZero = 1000*Hz "lead compensator zero";
  parameter Real fLeadPole = 3000*Hz "lead compensator pole";
  parameter Real zs = zetaS/(V/m) "sensor gain as a plain number (V/m)";
  parameter Real lsA = LsA/m "LsA as a plain number (m)";
  parameter Real lsB = LsB/m "LsB as a plain number (m)";
  parameter Real lmA = LmA/m "LmA as a plain number (m)";
  parameter Real lmB = LmB/m "LmB as a plain number (m)";

  // ---- interface -----------------------------------------------------------------------------
  output Real speed(unit = "rad/s") "spin speed Ω";
  output Real orbitA[2](unit = "m") "journal centre at catcher A [y, z]";
  output Real orbitB[2](unit = "m") "journal centre at catcher B [y, z]";
  output Real contactForce[2](unit = "N") "normal contact force [A, B]";
  output Real penetration[2](unit = "m") "penetration into the race [A, B]";
  output Real raceSpeed[2](unit = "rad/s") "inner-race speed [A, B]";
  output Real frictionPower[2](unit = "W") "friction power [A, B]";
  output Real dampingPower[2](unit = "W") "contact damping power [A, B]";
  output Real coilCurrent[4](unit = "A") "coil control currents [yA, yB, zA, zB]";

  // ---- fault, spin and catchers ---------------------------------------------------------------
  Blocks.Sources.Step healthy(height = -1, offset = 1, startTime = faultTime)
    "1 while the amplifiers work, 0 after the fault";
  Blocks.Math.Product cut[4] "amplifier commands times the healthy signal";
  Rotors.SpinInertia spin(Ip = Ip, cQuadratic = windage, w0 = rpm*rpm2radps)
    "spin dynamics of the rotor, drive off";
  Bearings.CatcherBearing catcher[2](each clearance = clearance, each k = kContact,
    each d = dContact, each mu = muCatcher) "catcher bearings at the bearing stations [A, B]";
  Blocks.Math.Add addForce[4] "magnetic plus catcher force per station [yA, yB, zA, zB]";
  Blocks.Math.Add frictionTorque "friction torque of both catchers against the spin";

  // ---- plant and AMB loop (amb_rig.mo) -----------------------------------------------------------
  Rotors.RigidRotor4 rotor(m = mass, Ip = Ip, It = It, LmA = LmA, LmB = LmB, LsA = LsA,
    LsB = LsB, LuA = LuA, LuB = LuB, e = eResidual, y0 = y0) "rigid rotor, 4 DOF at the c.g.";
  Bearings.MagneticBearing bearing[4](Ki = {KiA, KiB, KiA, KiB}, Ks = {KsA, KsB, KsA, KsB})
    "bearing force per control axis [yA, yB, zA, zB]";
  Sensors.EddyCurrent sensor[4](each gain = zetaS, each fCut = fs, axisPhase = {0, 0, -pi/2, -pi/2})
    "eddy-current sensors [yA, yB, zA, zB]";
  Electrical.PwmAmplifier amp[4](each fBandwidth = fpa) "PWM power amplifiers and coils";
  Blocks.Math.MatrixGain toCg(K = [
      -lsB/(zs*(lsA + lsB)), -lsA/(zs*(lsA + lsB)), 0, 0;
      0, 0, -lsB/(zs*(lsA + lsB)), -lsA/(zs*(lsA + lsB));
      0, 0, 1/(zs*(lsA + lsB)), -1/(zs*(lsA + lsB));
      -1/(zs*(lsA + lsB)), 1/(zs*(lsA + lsB)), 0, 0])
    "sensor voltages -> c.g. errors [Y, Z, θy, θz], with the restoring minus sign";
  Blocks.Continuous.PDRollOff pd[4](kp = {kpTrans, kpTrans, kpTilt, kpTilt},
    kd = {kdTrans, kdTrans, kdTilt, kdTilt}, each T = 1/(2*pi*fc))
    "P and D stages with roll-off per c.g. axis";
  Blocks.Continuous.LeadLag lead[4](each k = fLeadPole/fLeadZero, each z = -2*pi*fLeadZero,
    each p = -2*pi*fLeadPole) "lead compensator, unit DC gain";
  Blocks.Math.MatrixGain toCoil(K = [
      lmB/(lmA + lmB), 0, 0, 1/(lmA + lmB);
      lmA/(lmA + lmB), 0, 0, -1/(lmA + lmB);
      0, lmB/(lmA + lmB), -1/(lmA + lmB), 0;
      0, lmA/(lmA + lmB), 1/(lmA + lmB), 0])
    "c.g. commands -> coil command voltages";

equation
  connect(spin.w, rotor.omega);
  for k in 1:2 loop
    // station k (A, B): y at index k, z at index k + 2
    connect(rotor.bearingPosition[k], catcher[k].x[1]);
    connect(rotor.bearingPosition[k + 2], catcher[k].x[2]);
    connect(rotor.bearingVelocity[k], catcher[k].v[1]);
    connect(rotor.bearingVelocity[k + 2], catcher[k].v[2]);
    connect(spin.w, catcher[k].w);
    connect(catcher[k].f[1], addForce[k].u2);
    connect(catcher[k].f[2], addForce[k + 2].u2);
    connect(catcher[k].fContact, contactForce[k]);
    connect(catcher[k].penetration, penetration[k]);
    connect(catcher[k].raceSpeed, raceSpeed[k]);
    connect(catcher[k].powerFriction, frictionPower[k]);
    connect(catcher[k].powerDamping, dampingPower[k]);
  end for;
  connect(rotor.bearingPosition[1], orbitA[1]);
  connect(rotor.bearingPosition[3], orbitA[2]);
  connect(rotor.bearingPosition[2], orbitB[1]);
  connect(rotor.bearingPosition[4], orbitB[2]);
  connect(catcher[1].tauFriction, frictionTorque.u1);
  connect(catcher[2].tauFriction, frictionTorque.u2);
  connect(frictionTorque.y, spin.tauLoad);
  for k in 1:4 loop
    connect(rotor.sensorPosition[k], sensor[k].u);
    connect(rotor.phi, sensor[k].phi);
    connect(sensor[k].y, toCg.u[k]);
    connect(toCg.y[k], pd[k].u);
    connect(pd[k].y, lead[k].u);
    connect(lead[k].y, toCoil.u[k]);
    connect(toCoil.y[k], cut[k].u1);
    connect(healthy.y, cut[k].u2);
    connect(cut[k].y, amp[k].u);
    connect(amp[k].i, bearing[k].i);
    connect(rotor.bearingPosition[k], bearing[k].x);
    connect(bearing[k].f, addForce[k].u1);
    connect(addForce[k].y, rotor.fBearing[k]);
    connect(amp[k].i, coilCurrent[k]);
  end for;
  connect(spin.w, speed);
  annotation(experiment(StartTime = 0, StopTime = 0.2, Interval = 1e-5, Tolerance = 1e-6));
end AmbRigDrop;

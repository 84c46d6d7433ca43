// The Preuss PLM rig of models/amb_rig.mo with its rotor flexible: the reconstructed
// PLM rotor of models/plm_rotor.mo (Timoshenko finite elements, instantiated as
// `PlmRotor`) in the same magnetic-bearing loop: bearings, sensors, amplifiers and the
// MIMO PD + lead controller with amb_rig.mo's parameters and gains (derivation there).
// Sensors and bearings act at their stations on the flexible shaft (sensor A at
// 15.160 in, bearing A 13.530, bearing B 6.720, sensor B 4.800 in from the motor end);
// the controller's c.g. transformations keep table 3.2's distances. The preload-loss
// eccentricity, runout, noise and run-up variants of amb_rig.mo are left out; the
// residual unbalance is split over the two balance planes as there.
//
//   rotor.sensorPosition ─► sensor[k] ─► toCg ─► pd[k] ─► notch[k] ─► lead[k] ─► toCoil
//        ▲                                                                          │
//        └── rotor.fBearing ◄── bearing[k] ◄── amp[k] (coil current) ◄──────────────┘
//
// USE:
//   spindle campbell models/amb_rig_flexible.mo --speed rpm=0:70000:500 --plot campbell.svg
//   spindle simulate models/amb_rig_flexible.mo -p rpm=50000 --stop 0.1 --out flex.csv
//   cargo run --release --example flexible_amb_bench     (full and reduced rotor vs rigid)
//
// STABILITY. With the rotor undamped (beta = 0, the thesis' assumption) the loop is
// unstable at every speed from 0 to 50,000 rpm in the second bending mode (1.36 kHz at
// rest, whirling 1.22 kHz backward / 1.51 kHz forward at 50,000 rpm; damping ratio
// -0.2 ... -0.35 %; so, feebly, is a mode far above the controller's bandwidth, near
// 19 kHz in the reduced basis): the sensors and bearings see it with the same sign at both ends,
// and above about 1.2 kHz the controller chain lags the displacement (PD roll-off, sensor,
// amplifier and lead together: about -8 deg at 1.36 kHz), so its force feeds the mode
// energy. Fixed notches do not cure it (tried: centre 0.9 ... 1.36 kHz, Q 1 ... 5, full
// depth): a notch at the mode leaves the split whirl frequencies at its flanks, one
// below it adds lag to the first bending mode (578 Hz) and makes that one unstable
// instead. What a built rotor has is structural damping (shrink-fit sleeves, bonded
// laminations, epoxied magnet, press-fit flywheel: ζ of 0.5 to 2 % is usual); the
// default beta = 2e-6 s (0.36 % at 578 Hz, 0.86 % at 1.36 kHz) makes every eigenvalue
// of the loop lie in the left half-plane from 0 to 50,000 rpm (beta = 1e-6 s is just
// stable, 5e-7 s not). tests/plm_rotor.rs checks both.
//
// nModes = 8 (default) keeps the lowest 8 free-free modes per plane (the two rigid-body
// modes and six bending modes, up to 5.4 kHz) plus a static-correction shape per bearing
// and balance plane; nModes = 0 keeps every finite-element mode (669 states instead of
// 77; the critical speeds agree within 0.1 %).
model AmbRigFlexible "Preuss PLM rig with the flexible PLM rotor (Timoshenko finite elements, models/plm_rotor.mo) in the magnetic-bearing loop of amb_rig.mo: same bearings, sensors, amplifiers, MIMO PD + lead controller and gains"

  // ---- operating point -------------------------------------------------------------
  parameter Real rpm = 30000 "spin speed of the default run and the analyses, in rpm (start value of the input omega)";

  // ---- rotor -------------------------------------------------------------------------
  parameter Real mass = 19.6*lb "rotor mass (table 3.2; the controller does not use it, the unbalance does)";
  parameter Real LmA = 3.644*inch "c.g. to bearing A (table 3.2)";
  parameter Real LmB = 3.166*inch "c.g. to bearing B (table 3.2)";
  parameter Real LsA = 5.274*inch "c.g. to sensor A (table 3.2)";
  parameter Real LsB = 5.086*inch "c.g. to sensor B (table 3.2)";
  parameter Real eResidual = 0.000019*inch "residual mass eccentricity, ISO 1940 G2.5 at 50,000 rpm (split equally over the balance planes)";
  parameter Real nModes = 8 "flexible-rotor modes kept per plane plus static correction (0: every finite-element mode)";
  parameter Real beta = 2e-6*s "stiffness-proportional structural damping of the rotor, C = beta*K (assumed: damping ratio beta*w/2 = 0.36 % in the first, 0.86 % in the second bending mode; 0 is the thesis' undamped rotor, unstable in this loop, see the header)";

  // ---- bearings (table 3.2; lb/A and lb/in there are pound-force) ------------------
  parameter Real KiA = 9.3*lbf/A "current stiffness of bearing A";
  parameter Real KiB = 8.8*lbf/A "current stiffness of bearing B";
  parameter Real KsA = 6900*lbf/inch "negative position stiffness of bearing A";
  parameter Real KsB = 6160*lbf/inch "negative position stiffness of bearing B";

  // ---- sensors -----------------------------------------------------------------------
  parameter Real zetaS = 200*V/inch "sensor gain";
  parameter Real fs = 3000*Hz "sensor cutoff frequency";

  // ---- power amplifiers (as amb_rig.mo: L, R, kDC, limits not given in the thesis) -----
  parameter Real fpa = 2000*Hz "amplifier current-loop bandwidth";
  parameter Real Lcoil = 5*mH "coil inductance (assumed)";
  parameter Real Rcoil = 1*Ohm "coil resistance (assumed)";
  parameter Real kDC = 1*A/V "amplifier DC transconductance (assumed)";
  parameter Real vSupply = 150*V "amplifier output-voltage limit (assumed supply)";
  parameter Real iLimit = 10*A "amplifier current-command limit (assumed)";

  // ---- controller (amb_rig.mo's gains) -------------------------------------------------
  parameter Real fc = 3000*Hz "controller roll-off frequency (P and D stages)";
  parameter Real kpTrans = 1.776952e5 "proportional gain, translational axes Y and Z (V/m; plain number)";
  parameter Real kdTrans = 46.5826 "derivative gain, translational axes (V.s/m)";
  parameter Real kpTilt = 1792.184 "proportional gain, tilt axes θy and θz (V.m/rad)";
  parameter Real kdTilt = 0.424578 "derivative gain, tilt axes (V.m.s/rad)";
  parameter Real fLeadZero = 1000*Hz "lead compensator zero (not given in the thesis)";
  parameter Real fLeadPole = 3000*Hz "lead compensator pole (not given in the thesis)";
  parameter Boolean useNotch = false "synchronous notch at the spin speed in every c.g. axis";
  parameter Real notchQ = 20 "notch quality factor (not given in the thesis)";

  // ---- plain-number geometry for the transformation matrices ---------------------------
  parameter Real zs = zetaS/(V/m) "sensor gain as a plain number (V/m)";
  parameter Real lsA = LsA/m "LsA as a plain number (m)";
  parameter Real lsB = LsB/m "LsB as a plain number (m)";
  parameter Real lmA = LmA/m "LmA as a plain number (m)";
  parameter Real lmB = LmB/m "LmB as a plain number (m)";

  // ---- interface -----------------------------------------------------------------------
  input Real omega(unit = "rad/s", start = rpm*rpm2radps) "spin speed Ω (rad/s); drives the gyroscopics, the unbalance and the notch";
  output Real sensorVoltage[4](unit = "V") "sensor output voltages [yA, yB, zA, zB]";
  output Real sensorPosition[4](unit = "m") "true rotor displacement at the sensors [yA, yB, zA, zB]";
  output Real coilCurrent[4](unit = "A") "coil control currents [yA, yB, zA, zB]";

  // ---- plant ---------------------------------------------------------------------------
  PlmRotor rotor(nModes = nModes, beta = beta,
    unbalanceA = mass/kg*eResidual/m/2, unbalanceB = mass/kg*eResidual/m/2)
    "flexible PLM rotor (models/plm_rotor.mo), residual unbalance half at each balance plane";
  Bearings.MagneticBearing bearing[4](Ki = {KiA, KiB, KiA, KiB}, Ks = {KsA, KsB, KsA, KsB})
    "bearing force per control axis [yA, yB, zA, zB]";
  Sensors.EddyCurrent sensor[4](each gain = zetaS, each fCut = fs,
    axisPhase = {0, 0, -pi/2, -pi/2})
    "eddy-current sensors [yA, yB, zA, zB]";
  Electrical.PwmAmplifier amp[4](each L = Lcoil, each R = Rcoil, each fBandwidth = fpa,
    each kDC = kDC, each vMax = vSupply, each iMax = iLimit)
    "PWM power amplifiers and coils [yA, yB, zA, zB]";

  // ---- controller: amb_rig.mo's ----------------------------------------------------------
  Blocks.Math.MatrixGain toCg(K = [
      -lsB/(zs*(lsA + lsB)), -lsA/(zs*(lsA + lsB)), 0, 0;
      0, 0, -lsB/(zs*(lsA + lsB)), -lsA/(zs*(lsA + lsB));
      0, 0, 1/(zs*(lsA + lsB)), -1/(zs*(lsA + lsB));
      -1/(zs*(lsA + lsB)), 1/(zs*(lsA + lsB)), 0, 0])
    "sensor voltages -> c.g. errors [Y, Z, θy, θz], with the restoring minus sign";
  Blocks.Continuous.PDRollOff pd[4](kp = {kpTrans, kpTrans, kpTilt, kpTilt},
    kd = {kdTrans, kdTrans, kdTilt, kdTilt}, each T = 1/(2*pi*fc))
    "P and D stages with roll-off per c.g. axis [Y, Z, θy, θz]";
  Blocks.Continuous.Notch notch[4](each Q = notchQ, each depth = if useNotch then 0 else 1)
    "synchronous notch at the spin speed (depth 1 = transparent when useNotch = false)";
  Blocks.Continuous.LeadLag lead[4](each k = fLeadPole/fLeadZero, each z = -2*pi*fLeadZero,
    each p = -2*pi*fLeadPole)
    "lead compensator, unit DC gain";
  Blocks.Math.MatrixGain toCoil(K = [
      lmB/(lmA + lmB), 0, 0, 1/(lmA + lmB);
      lmA/(lmA + lmB), 0, 0, -1/(lmA + lmB);
      0, lmB/(lmA + lmB), -1/(lmA + lmB), 0;
      0, lmA/(lmA + lmB), 1/(lmA + lmB), 0])
    "c.g. commands -> coil command voltages";

equation
  connect(omega, rotor.omega);
  for k in 1:4 loop
    connect(rotor.sensorPosition[k], sensor[k].u);
    connect(rotor.phi, sensor[k].phi);
    connect(sensor[k].y, toCg.u[k]);
    connect(toCg.y[k], pd[k].u);
    connect(pd[k].y, notch[k].u);
    connect(omega, notch[k].omega);
    connect(notch[k].y, lead[k].u);
    connect(lead[k].y, toCoil.u[k]);
    connect(toCoil.y[k], amp[k].u);
    connect(amp[k].i, bearing[k].i);
    connect(rotor.bearingPosition[k], bearing[k].x);
    connect(bearing[k].f, rotor.fBearing[k]);
    connect(sensor[k].y, sensorVoltage[k]);
    connect(rotor.sensorPosition[k], sensorPosition[k]);
    connect(amp[k].i, coilCurrent[k]);
  end for;
  annotation(experiment(StartTime = 0, StopTime = 0.1, Interval = 1e-5, Tolerance = 1e-6));
end AmbRigFlexible;

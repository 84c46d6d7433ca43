// Run-up of the Preuss PLM rig on its own drive: the levitated rig of models/amb_rig.mo
// (same rotor, bearings, sensors, amplifiers and MIMO PD + lead controller, gains and
// derivation there; notch, runout, noise and preload-loss variants left out) with the
// spin speed a state: a brushless DC motor (Electrical.BldcMotor, the Koford rating
// 55 oz-in at 51,000 rpm) drives the spin inertia (Rotors.SpinInertia, windage drag),
// and a PI speed controller with anti-windup (Blocks.Continuous.LimPI) sets the PWM
// duty. The model language finds a sub-model by its file name, and models/amb_rig.mo
// holds `AmbRig`, so the rig's netlist is repeated here rather than instantiated.
//
//   command ─► speedController ─► motor.duty      motor.tau ─► spin ─► Ω
//                    ▲                              ▲                 │
//                    └──────────────── Ω ───────────┴── motor.w ◄─────┤
//                                                   rotor.omega ◄─────┘
//
// The motor is torque-limited: at full duty the run-up time is
// ∫ Ip dΩ / (T_motor(Ω) − T_drag(Ω)) with T_motor = Kt·(vBus − Ke·Ω)/(2R) (the steady
// torque-speed line; the current settles in L/R = 0.4 ms): 6.4 s to 7,127 rpm, 11.4 s
// to 12,056 rpm and 90 s to 50,000 rpm with the defaults (the rated 55 oz-in at
// 51,000 rpm is a small torque for this 0.019 kg·m² rotor). Behind the default 60 s
// command ramp the rotor follows the ramp up to about 17,900 rpm (21.5 s; through the
// critical speeds at 8.6 and 14.5 s), where the motor torque falls below what the ramp
// asks, and the controller then stays at full duty to the target.
//
// USE:
//   spindle simulate models/amb_rig_runup.mo --stop 12 --vars 'speed,torque,phaseCurrent*,sensorPosition*' \
//       --out runup.csv --plot runup.svg
//   cargo run --release --example amb_rig_runup_bench      (steps, events, wall time)
model AmbRigRunup "Preuss PLM rig run-up from rest on its brushless DC motor: spin speed as a state driven by the motor torque against windage, PI speed control with anti-windup, MIMO PD magnetic-bearing loop of amb_rig.mo"

  // ---- drive and speed control ---------------------------------------------------------
  parameter Real rpmTarget = 50000 "commanded final spin speed, in rpm";
  parameter Real rampTime = 60*s "duration of the speed-command ramp from rest to rpmTarget";
  parameter Real kSpeed = 0.05 "speed controller gain (duty per rad/s)";
  parameter Real TiSpeed = 1*s "speed controller integral time";
  parameter Real vBus = 48*V "DC bus voltage of the motor inverter (assumed)";
  parameter Real windage = 1e-9 "windage drag coefficient (N.m.s2/rad2, assumed)";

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
  output Real torque(unit = "N.m") "motor electromagnetic torque";
  output Real drag(unit = "N.m") "drag torque";
  output Real duty(unit = "1") "PWM duty from the speed controller";
  output Real phaseCurrent[3](unit = "A") "motor phase currents [a, b, c]";
  output Real busPower(unit = "W") "electrical power from the DC bus";
  output Real sensorPosition[4](unit = "m") "rotor displacement at the sensors [yA, yB, zA, zB]";
  output Real coilCurrent[4](unit = "A") "coil control currents [yA, yB, zA, zB]";

  // ---- drive -----------------------------------------------------------------------------------
  Blocks.Sources.Ramp command(height = rpmTarget*rpm2radps, duration = rampTime)
    "speed command (rad/s), rest to rpmTarget";
  Blocks.Continuous.LimPI speedController(k = kSpeed, Ti = TiSpeed, yMin = 0, yMax = 1)
    "PI speed controller, duty limited to [0, 1], back-calculation anti-windup";
  Electrical.BldcMotor motor(vBus = vBus) "Koford brushless DC motor and its PWM inverter";
  Rotors.SpinInertia spin(Ip = Ip, cQuadratic = windage) "spin dynamics of the rotor";

  // ---- plant and AMB loop (amb_rig.mo) -----------------------------------------------------------
  Rotors.RigidRotor4 rotor(m = mass, Ip = Ip, It = It, LmA = LmA, LmB = LmB, LsA = LsA,
    LsB = LsB, LuA = LuA, LuB = LuB, e = eResidual) "rigid rotor, 4 DOF at the c.g.";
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
  connect(command.y, speedController.u_s);
  connect(spin.w, speedController.u_m);
  connect(speedController.y, motor.duty);
  connect(spin.w, motor.w);
  connect(motor.tau, spin.tau);
  connect(spin.w, rotor.omega);
  for k in 1:4 loop
    connect(rotor.sensorPosition[k], sensor[k].u);
    connect(rotor.phi, sensor[k].phi);
    connect(sensor[k].y, toCg.u[k]);
    connect(toCg.y[k], pd[k].u);
    connect(pd[k].y, lead[k].u);
    connect(lead[k].y, toCoil.u[k]);
    connect(toCoil.y[k], amp[k].u);
    connect(amp[k].i, bearing[k].i);
    connect(rotor.bearingPosition[k], bearing[k].x);
    connect(bearing[k].f, rotor.fBearing[k]);
    connect(rotor.sensorPosition[k], sensorPosition[k]);
    connect(amp[k].i, coilCurrent[k]);
  end for;
  connect(spin.w, speed);
  connect(motor.tau, torque);
  connect(spin.tauDrag, drag);
  connect(speedController.y, duty);
  connect(motor.i, phaseCurrent);
  connect(motor.power, busPower);
  annotation(experiment(StartTime = 0, StopTime = 12, Interval = 1e-3, Tolerance = 1e-6));
end AmbRigRunup;

// Run-up of the Preuss PLM rig on its own drive: the levitated rig `AmbRig` of
// models/amb_rig.mo as a component (rotor, bearings, sensors, amplifiers and MIMO PD +
// lead controller, gains and derivation there; its variants at their defaults, the
// notch off) with the spin speed a state driving its input omega: a brushless DC motor
// (Electrical.BldcMotor, the Koford rating 55 oz-in at 51,000 rpm) drives the spin
// inertia (Rotors.SpinInertia, windage drag), and a PI speed controller with
// anti-windup (Blocks.Continuous.LimPI) sets the PWM duty.
//
//   command ─► speedController ─► motor.duty      motor.tau ─► spin ─► Ω
//                    ▲                              ▲                 │
//                    └──────────────── Ω ───────────┴── motor.w ◄─────┤
//                                                   rig.omega ◄───────┘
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

  // ---- rotor -----------------------------------------------------------------------------
  parameter Real Ip = 64.8*lb*inch^2 "polar moment of inertia (thesis table 3.2), of the spin and of the rig's rotor";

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

  // ---- plant and AMB loop ---------------------------------------------------------------------
  AmbRig rig(rpm = 0, Ip = Ip) "the levitated rig of amb_rig.mo, its spin speed from the drive";

equation
  connect(command.y, speedController.u_s);
  connect(spin.w, speedController.u_m);
  connect(speedController.y, motor.duty);
  connect(spin.w, motor.w);
  connect(motor.tau, spin.tau);
  connect(spin.w, rig.omega);
  connect(rig.sensorPosition, sensorPosition);
  connect(rig.coilCurrent, coilCurrent);
  connect(spin.w, speed);
  connect(motor.tau, torque);
  connect(spin.tauDrag, drag);
  connect(speedController.y, duty);
  connect(motor.i, phaseCurrent);
  connect(motor.power, busPower);
  annotation(experiment(StartTime = 0, StopTime = 12, Interval = 1e-3, Tolerance = 1e-6));
end AmbRigRunup;

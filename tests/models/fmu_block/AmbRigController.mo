// The controller of models/amb_rig.mo (sensor voltages -> c.g. errors -> PD with roll-off
// -> notch -> lead -> coil command voltages) with the rig's default parameters, as a
// model of its own: exported as an FMU and imported in place of the native controller
// by AmbRigImported.mo, used natively by AmbRigNative.mo (tests/fmu_block.rs).
model AmbRigController "the rig's MIMO PD + notch + lead controller"
  parameter Real zs = 200*V/inch/(V/m) "sensor gain as a plain number (V/m)";
  parameter Real lsA = 5.274*inch/m "c.g. to sensor A, plain number (m)";
  parameter Real lsB = 5.086*inch/m "c.g. to sensor B, plain number (m)";
  parameter Real lmA = 3.644*inch/m "c.g. to bearing A, plain number (m)";
  parameter Real lmB = 3.166*inch/m "c.g. to bearing B, plain number (m)";
  parameter Real fc = 3000*Hz "controller roll-off frequency (P and D stages)";
  parameter Real kpTrans = 1.776952e5 "proportional gain, translational axes (V/m)";
  parameter Real kdTrans = 46.5826 "derivative gain, translational axes (V.s/m)";
  parameter Real kpTilt = 1792.184 "proportional gain, tilt axes (V.m/rad)";
  parameter Real kdTilt = 0.424578 "derivative gain, tilt axes (V.m.s/rad)";
  parameter Real fLeadZero = 1000*Hz "lead compensator zero";
  parameter Real fLeadPole = 3000*Hz "lead compensator pole";
  input Real sensorVoltage[4](unit = "V") "sensor output voltages [yA, yB, zA, zB]";
  input Real omega(unit = "rad/s", start = 30000*rpm2radps) "spin speed (rad/s), for the notch";
  output Real command[4](unit = "V") "coil command voltages [yA, yB, zA, zB]";
  Blocks.Math.MatrixGain toCg(K = [
      -lsB/(zs*(lsA + lsB)), -lsA/(zs*(lsA + lsB)), 0, 0;
      0, 0, -lsB/(zs*(lsA + lsB)), -lsA/(zs*(lsA + lsB));
      0, 0, 1/(zs*(lsA + lsB)), -1/(zs*(lsA + lsB));
      -1/(zs*(lsA + lsB)), 1/(zs*(lsA + lsB)), 0, 0])
    "sensor voltages -> c.g. errors [Y, Z, θy, θz], with the restoring minus sign";
  Blocks.Continuous.PDRollOff pd[4](kp = {kpTrans, kpTrans, kpTilt, kpTilt},
    kd = {kdTrans, kdTrans, kdTilt, kdTilt}, each T = 1/(2*pi*fc))
    "P and D stages with roll-off per c.g. axis";
  Blocks.Continuous.Notch notch[4](each Q = 20, each depth = 1)
    "synchronous notch (depth 1: transparent, as the rig's default)";
  Blocks.Continuous.LeadLag lead[4](each k = fLeadPole/fLeadZero, each z = -2*pi*fLeadZero,
    each p = -2*pi*fLeadPole) "lead compensator, unit DC gain";
  Blocks.Math.MatrixGain toCoil(K = [
      lmB/(lmA + lmB), 0, 0, 1/(lmA + lmB);
      lmA/(lmA + lmB), 0, 0, -1/(lmA + lmB);
      0, lmB/(lmA + lmB), -1/(lmA + lmB), 0;
      0, lmA/(lmA + lmB), 1/(lmA + lmB), 0])
    "c.g. commands -> coil command voltages";
equation
  for k in 1:4 loop
    connect(sensorVoltage[k], toCg.u[k]);
    connect(toCg.y[k], pd[k].u);
    connect(pd[k].y, notch[k].u);
    connect(omega, notch[k].omega);
    connect(notch[k].y, lead[k].u);
    connect(lead[k].y, toCoil.u[k]);
    connect(toCoil.y[k], command[k]);
  end for;
  annotation(experiment(Tolerance = 1e-9));
end AmbRigController;

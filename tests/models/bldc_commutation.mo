// Test model for Model Exchange export (tests/fmu_export_me.rs): a brushless DC motor at
// a constant shaft speed and PWM duty. Its hall commutation is a zero crossing whose
// event handler moves the motor's states (the held sector steps on, the electrical angle
// is placed on the edge), six times per electrical revolution: at 300 rad/s and one
// pole pair, a hall edge every 3.5 ms.
model BldcCommutation "brushless DC motor at a constant shaft speed and duty"
  Blocks.Sources.Constant duty(k = 0.6) "PWM duty";
  Blocks.Sources.Constant speed(k = 300) "shaft speed (rad/s)";
  Electrical.BldcMotor motor "motor and inverter";
  output Real tau "motor torque (N.m)";
  output Real current "DC bus current (A)";
equation
  connect(duty.y, motor.duty);
  connect(speed.y, motor.w);
  connect(motor.tau, tau);
  connect(motor.iBus, current);
  annotation(experiment(StopTime = 0.05, Interval = 1e-4, Tolerance = 1e-8));
end BldcCommutation;

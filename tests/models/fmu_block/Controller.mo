// A PI position controller with a setpoint input, exported as an FMU for the closed-loop
// test (tests/fmu_block.rs) and used natively as a sub-model for the reference run.
model Controller "PI position controller"
  input Real xRef(unit = "m") "position setpoint (m)";
  input Real x(unit = "m") "measured position (m)";
  output Real F(unit = "N") "force command (N)";
  Blocks.Continuous.LimPI pi(k = 20, Ti = 0.5, yMax = 50, yMin = -50) "PI with anti-windup";
equation
  connect(xRef, pi.u_s);
  connect(x, pi.u_m);
  connect(pi.y, F);
end Controller;

// A mass-spring-damper driven by an input force, m*x'' + c*x' + k*x = F(t), exported as
// an FMU and imported back as an `Fmi.CoSimulation` block by the tests of
// tests/fmu_block.rs (and used natively as a sub-model for the reference run).
model DrivenMsd "mass on a spring with viscous damping, force input"
  parameter Real m = 1 "mass (kg)";
  parameter Real k = 4 "spring stiffness (N/m)";
  parameter Real c = 0.8 "damping coefficient (N.s/m)";
  input Real F(unit = "N") "applied force (N)";
  output Real x(unit = "m") "position (m)";
  output Real v(unit = "m/s") "velocity (m/s)";
  Blocks.Math.Feedback net "force minus spring and damper forces";
  Blocks.Math.Add springDamper(k1 = k, k2 = c) "k*x + c*v";
  Blocks.Math.Gain invMass(k = 1/m) "acceleration = net force / m";
  Blocks.Continuous.Integrator velocity "v = integral of a";
  Blocks.Continuous.Integrator position "x = integral of v";
equation
  connect(F, net.u1);
  connect(springDamper.y, net.u2);
  connect(net.y, invMass.u);
  connect(invMass.y, velocity.u);
  connect(velocity.y, position.u);
  connect(position.y, springDamper.u1);
  connect(velocity.y, springDamper.u2);
  connect(position.y, x);
  connect(velocity.y, v);
end DrivenMsd;

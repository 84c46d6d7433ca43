// A mass-spring-damper  m*x'' + c*x' + k*x = F(t)  built from signal blocks:
// a = (F - k*x - c*v)/m, v = ∫a, x = ∫v. The signal blocks are dimensionless, so the
// physical constants are given as plain numbers (taken as SI: kg, N/m, N.s/m, N).
// Analytic step response (zeta < 1):
//   x(t) = F/k*(1 - exp(-zeta*wn*t)*(cos(wd*t) + zeta/sqrt(1 - zeta^2)*sin(wd*t)))
//   with wn = sqrt(k/m), zeta = c/(2*sqrt(k*m)), wd = wn*sqrt(1 - zeta^2).
model MassSpringDamper "mass on a spring with viscous damping, step force"
  parameter Real m = 1 "mass (kg)";
  parameter Real k = 4 "spring stiffness (N/m)";
  parameter Real c = 0.8 "damping coefficient (N.s/m)";
  parameter Real F = 2 "step force (N)";
  Blocks.Sources.Step force(height = F) "applied force";
  Blocks.Math.Feedback net "force minus spring and damper forces";
  Blocks.Math.Add springDamper(k1 = k, k2 = c) "k*x + c*v";
  Blocks.Math.Gain invMass(k = 1/m) "acceleration = net force / m";
  Blocks.Continuous.Integrator velocity "v = integral of a";
  Blocks.Continuous.Integrator position "x = integral of v";
  output Real x "position (m)";
  output Real v "velocity (m/s)";
equation
  connect(force.y, net.u1);
  connect(springDamper.y, net.u2);
  connect(net.y, invMass.u);
  connect(invMass.y, velocity.u);
  connect(velocity.y, position.u);
  connect(position.y, springDamper.u1);
  connect(velocity.y, springDamper.u2);
  connect(position.y, x);
  connect(velocity.y, v);
  annotation(experiment(StopTime = 10, Interval = 0.01, Tolerance = 1e-8));
end MassSpringDamper;

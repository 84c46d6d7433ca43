// The Reference FMUs' BouncingBall: states h, v and one event indicator; restitution e
// set by name.
model BouncingBall "bouncing ball as a Model Exchange FMU block"
  Fmi.ModelExchange ball(fmu = "BouncingBall.fmu", e = 0.7) "the FMU";
  output Real h(unit = "m") "height";
  output Real v(unit = "m/s") "velocity";
equation
  connect(ball.h, h);
  connect(ball.v, v);
  annotation(experiment(StopTime = 3, Interval = 0.01, Tolerance = 1e-9));
end BouncingBall;

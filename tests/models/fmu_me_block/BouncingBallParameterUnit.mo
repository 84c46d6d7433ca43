// The ball's gravity parameter g is an acceleration (its declared type); a length given
// for it is a located error. The model is otherwise the plain ball.
model BouncingBallParameterUnit "a parameter value in the wrong unit"
  Fmi.ModelExchange ball(fmu = "BouncingBall.fmu", g = -9.81*mm) "the FMU";
  output Real h(unit = "m") "height";
equation
  connect(ball.h, h);
end BouncingBallParameterUnit;

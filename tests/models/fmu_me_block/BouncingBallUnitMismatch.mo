// The ball's height, in m through its declared type Position, connected to an output
// declared in rad/s: a located unit error.
model BouncingBallUnitMismatch "wrong unit on a port whose unit comes from a declared type"
  Fmi.ModelExchange ball(fmu = "BouncingBall.fmu") "the FMU";
  output Real w(unit = "rad/s") "not a height";
equation
  connect(ball.h, w);
end BouncingBallUnitMismatch;

// A gain in a unity-feedback loop: y = K*(r - y) has direct feedthrough all around the
// loop (Feedback and Gain), an algebraic loop the DAE solver solves implicitly.
// The reference r is a lagged step, so y(t) = K/(1 + K)*(1 - exp(-t/T)).
model AlgebraicLoop "proportional gain in unity feedback (algebraic loop)"
  parameter Real K = 4 "loop gain";
  parameter Real T = 0.25*s "time constant of the reference filter";
  Blocks.Sources.Step step "unit step at t = 0";
  Blocks.Continuous.FirstOrder filter(T = T) "reference filter";
  Blocks.Math.Feedback error "r - y";
  Blocks.Math.Gain gain(k = K) "proportional gain";
  output Real y "controlled output";
equation
  connect(step.y, filter.u);
  connect(filter.y, error.u1);
  connect(error.y, gain.u);
  connect(gain.y, error.u2);
  connect(gain.y, y);
  annotation(experiment(StopTime = 2, Interval = 0.01, Tolerance = 1e-8));
end AlgebraicLoop;

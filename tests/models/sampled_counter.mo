// A model written in equations with an Integer parameter and a discrete Integer
// variable: `increment` is added to the count n at every sample (t = 0, 0.25, 0.5, …),
// so y(t) = t + increment·(⌊4t⌋ + 1). Its FMI 3.0 export has `increment` as an Int32
// parameter (tests/fmu_export3.rs).
model SampledCounter "a ramp plus a count raised by an integer step at every sample"
  parameter Integer increment = 2 "added to the count at every sample";
  Real x(start = 0, fixed = true, unit = "1") "a ramp";
  Integer n(start = 0) "the count";
  output Real y(unit = "1") "the ramp plus the count";
equation
  der(x) = 1;
  when sample(0, 0.25) then
    n = pre(n) + increment;
  end when;
  y = x + n;
  annotation(experiment(StopTime = 2, Interval = 0.01, Tolerance = 1e-8));
end SampledCounter;

// A model written in equations with an Integer parameter and a when-counter on a
// relation: n counts the upward zero crossings of a sine (t = 0.5/(2π) + k, one per
// second), and the output count is n plus the Integer offset. Its exports have offset
// as an Integer/Int32 parameter and the compiler's internal state of the relation under
// a quoted name (`CrossingCounter.'$event1'`); tests/fmu_export3.rs.
model CrossingCounter "counts the upward zero crossings of a sine, plus an integer offset"
  parameter Integer offset = 3 "the count at the start";
  Real x(start = 0, fixed = true, unit = "1") "the sine's phase";
  Integer n(start = 0) "upward zero crossings so far";
  output Real s(unit = "1") "the sine";
  output Real count(unit = "1") "the crossings plus the offset";
equation
  der(x) = 6.283185307179586;
  s = sin(x - 0.5);
  when s > 0 then
    n = pre(n) + 1;
  end when;
  count = n + offset;
  annotation(experiment(StopTime = 3, Interval = 0.01, Tolerance = 1e-8));
end CrossingCounter;

// The reference of the round trip: DrivenMsd as a native sub-model, driven by a sine.
model MsdNative "native sine-driven mass-spring-damper"
  Blocks.Sources.Sine force(amplitude = 2, f = 0.5) "applied force";
  DrivenMsd plant(m = 2) "the plant";
  output Real x(unit = "m") "position (m)";
equation
  connect(force.y, plant.F);
  connect(plant.x, x);
  annotation(experiment(StopTime = 4, Interval = 0.01, Tolerance = 1e-9));
end MsdNative;

// The Reference FMUs' Stair: no continuous states, an Integer output counting the
// seconds through time events (nextEventTime); it asks to terminate at 9 s.
model Stair "time events of a Model Exchange FMU block"
  Fmi.ModelExchange stair(fmu = "Stair.fmu") "the FMU";
  output Real counter "seconds counted";
equation
  connect(stair.counter, counter);
  annotation(experiment(StopTime = 8.5, Interval = 0.25));
end Stair;

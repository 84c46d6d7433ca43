// A netlist with a whole-number model parameter: exported, n is an Integer (FMI 2.0) or
// Int32 (FMI 3.0) parameter, and the gain's k is computed from it (tests/fmu_export3.rs).
model IntegerGain "a gain set by an Integer parameter"
  parameter Integer n = 3 "the gain, a whole number";
  input Real u(start = 1) "the input";
  output Real y "n times the input";
  Blocks.Math.Gain g(k = n) "the gain";
equation
  connect(u, g.u);
  connect(g.y, y);
end IntegerGain;

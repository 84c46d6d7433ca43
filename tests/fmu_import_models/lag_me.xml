<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="LagMe" guid="{5a0c9f7e-2b1d-4c36-9e7a-6f3d81b2c400}" description="first-order lag with feedthrough" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="lag_me"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="local" variability="continuous" initial="calculated" description="lagged position"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous" initial="calculated"><Real derivative="1" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous" description="target position"><Real start="0" unit="m"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output" variability="continuous" initial="calculated" description="lagged position"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="4" causality="output" variability="continuous" initial="calculated" description="target minus lagged position"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="T" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="time constant"><Real start="0.5" unit="s"/></ScalarVariable>
    <ScalarVariable name="uMax" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="largest accepted input"><Real start="1e6" unit="m"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="4" dependencies="1"/><Unknown index="5" dependencies="1 3"/></Outputs>
    <Derivatives><Unknown index="2" dependencies="1 3"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>

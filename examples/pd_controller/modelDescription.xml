<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="pd_controller" guid="{6f3c1e2a-8d4b-4f1e-9a7c-2b5d8e0f4a11}"
    description="Joint PD controller with feed-forward (hand-written FMI 2.0 example)" generationTool="hand-written"
    numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="pd_controller" canHandleVariableCommunicationStepSize="true">
    <SourceFiles><File name="pd_controller.c"/></SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m/rad"><BaseUnit kg="1" m="2" s="-2" rad="-1"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="kp" valueReference="0" causality="parameter" variability="fixed" initial="exact"><Real start="200" unit="N.m/rad"/></ScalarVariable>
    <ScalarVariable name="kd" valueReference="1" causality="parameter" variability="fixed" initial="exact"><Real start="10" unit="N.m.s/rad"/></ScalarVariable>
    <ScalarVariable name="tau_ff" valueReference="2" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N.m"/></ScalarVariable>
    <ScalarVariable name="angle" valueReference="3" causality="input" variability="continuous"><Real start="0" unit="rad"/></ScalarVariable>
    <ScalarVariable name="rate" valueReference="4" causality="input" variability="continuous"><Real start="0" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="q_ref" valueReference="5" causality="input" variability="continuous"><Real start="0" unit="rad"/></ScalarVariable>
    <ScalarVariable name="qdot_ref" valueReference="6" causality="input" variability="continuous"><Real start="0" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="torque" valueReference="7" causality="output" variability="continuous" initial="calculated"><Real unit="N.m"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="8"/></Outputs>
    <InitialUnknowns><Unknown index="8"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="HssvManeuver" guid="{7e0124ca-e690-85e6-a1a2-442924e6949b}" description="The rate references p_ref, q_ref, r_ref and the thrust and sigma schedules of a closed-loop scenario (resources/scenario.toml, interpreted as hssv fly does) as outputs: the source of the closed loop&apos;s SSP" version="0.1.0" generationTool="hssv 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="HssvManeuver" canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logFmiCall" description="Every FMI function call with its arguments"/>
    <Category name="logEvents" description="Model events: planing onset and end, clamping of inputs"/>
    <Category name="logStatusWarning" description="Messages that accompany fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages that accompany fmi2Discard (model left its validity domain)"/>
    <Category name="logStatusError" description="Messages that accompany fmi2Error (illegal calls, bad arguments, faults)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="2.5" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="thrust0" valueReference="1" description="Thrust output while the scenario has no thrust schedule; default: the plant&apos;s trim thrust at its default 75 m/s and sigma 0.03 (the plant&apos;s thrust start value, COMPUTED)" causality="parameter" variability="fixed">
      <Real unit="N" min="0.0" start="2722.4518998277"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="sigma0" valueReference="2" description="Cavitation-number output while the scenario has no sigma schedule; default 0.03, the plant&apos;s sigma start value" causality="parameter" variability="fixed">
      <Real unit="1" min="0.0" start="0.03"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="p_ref" valueReference="10" description="Roll-rate reference, body x axis (c.g.), right wing down positive; connect to the controller&apos;s p_ref" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="q_ref" valueReference="11" description="Pitch-rate reference, body y axis (c.g.), nose up positive; connect to the controller&apos;s q_ref" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="r_ref" valueReference="12" description="Yaw-rate reference, body z axis (c.g.), nose right positive; connect to the controller&apos;s r_ref" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="thrust" valueReference="13" description="Thrust along body x at the c.g. (the scenario&apos;s schedule, else thrust0); connect to the plant&apos;s thrust" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="sigma" valueReference="14" description="Cavitation number (the scenario&apos;s schedule, else sigma0); connect to the plant&apos;s and the controller&apos;s sigma" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="2 3"/>
      <Unknown index="5" dependencies="2 3"/>
      <Unknown index="6" dependencies="2 3"/>
      <Unknown index="7" dependencies="2 3"/>
      <Unknown index="8" dependencies="2 3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

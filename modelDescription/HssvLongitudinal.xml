<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="HssvLongitudinal" guid="{3d8a6fe6-6557-8b61-bf8e-50862bb3eb70}" description="Longitudinal (pitch-plane) Dzielski-Kurdila benchmark of a supercavitating vehicle at constant speed, reference point the cavitator (nose), with planing at the transom and optional cavity memory (delay L/V). Open-loop unstable: the DefaultExperiment starts at the trim with w0 = 0.1 m/s and shows the divergence into tail-slap." version="0.1.0" generationTool="hssv 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="HssvLongitudinal" canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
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
  <DefaultExperiment startTime="0.0" stopTime="0.6" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="delta_f" valueReference="1" description="Fin deflection at the transom (x = L aft of the nose), body frame; positive like a positive angle of attack (fin force upward, -z). Start value: the level trim at the default parameters (docs/model.md 1.7)" causality="input" variability="continuous">
      <Real unit="rad" min="-1.5707963267948966" max="1.5707963267948966" start="0.09932647116454141"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="delta_c" valueReference="2" description="Cavitator deflection at the nose, body frame; positive like a positive angle of attack (cavitator force upward, -z). Start value: the level trim at the default parameters (docs/model.md 1.7)" causality="input" variability="continuous">
      <Real unit="rad" min="-1.5707963267948966" max="1.5707963267948966" start="0.032135034788528104"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="z" valueReference="10" description="Depth of the cavitator (nose), Earth frame, down positive" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="theta" valueReference="11" description="Pitch angle of the body axis, nose up positive" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="w" valueReference="12" description="Vertical velocity of the cavitator (nose), body z axis, down positive" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="q" valueReference="13" description="Pitch rate, body frame, nose up positive" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="alpha" valueReference="14" description="Angle of attack at the cavitator (nose), w/V, body frame" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="planing_force" valueReference="15" description="Planing force at the transom (x = L aft of the nose), body z axis, down positive: rho*pi*R^2*F_planing (docs/model.md 1.5/1.6); zero inside the cavity" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="immersion" valueReference="16" description="Immersion of the transom into the cavity wall (radial, m); zero inside the cavity" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="cavity_radius_transom" valueReference="17" description="Cavity radius at the transom (x = L aft of the cavitator), Logvinovich profile (docs/model.md 1.4)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="V" valueReference="20" description="Forward speed, constant (body x). RECONSTRUCTED (docs/model.md 1.2)" causality="parameter" variability="fixed">
      <Real unit="m/s" start="75.0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="sigma" valueReference="21" description="Cavitation number. RECONSTRUCTED (docs/model.md 1.2). Valid below about 0.0369 (cavity must clear the body at the transom, docs/model.md 1.4)" causality="parameter" variability="fixed">
      <Real unit="1" start="0.03"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="L" valueReference="22" description="Body length, cavitator (nose) to transom. RECONSTRUCTED (docs/model.md 1.2)" causality="parameter" variability="fixed">
      <Real unit="m" start="1.8"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="R" valueReference="23" description="Body (cylinder) radius. RECONSTRUCTED (docs/model.md 1.2)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0508"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="R_n" valueReference="24" description="Cavitator (disk) radius, at the nose. RECONSTRUCTED (docs/model.md 1.2)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0191"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="n" valueReference="25" description="Fin effectiveness: fin lift over cavitator lift coefficient. RECONSTRUCTED (docs/model.md 1.2)" causality="parameter" variability="fixed">
      <Real unit="1" start="0.5"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="density_ratio" valueReference="26" description="Body density over water density (uniform cone + cylinder body). RECONSTRUCTED (docs/model.md 1.2)" causality="parameter" variability="fixed">
      <Real unit="1" start="2.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="C_x0" valueReference="27" description="Disk drag coefficient at sigma = 0; C_x = C_x0 (1 + sigma). RECONSTRUCTED for the benchmark (value VERIFIED in third-party code, docs/model.md 1.2)" causality="parameter" variability="fixed">
      <Real unit="1" start="0.82"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="rho" valueReference="28" description="Water density, for the dimensional planing force only (cancels from the normalised equations). Project decision (docs/model.md 1.2)" causality="parameter" variability="fixed">
      <Real unit="kg/m3" start="1000.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="g" valueReference="29" description="Gravitational acceleration, acting at the c.g. (17/28 L aft of the nose), Earth z down. RECONSTRUCTED (docs/model.md 1.2)" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="z0" valueReference="30" description="Initial depth of the cavitator (nose), Earth frame, down positive" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="theta0" valueReference="31" description="Initial pitch angle, nose up positive" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="w0" valueReference="32" description="Initial vertical velocity of the cavitator (nose), body z, down positive. Default 0.1: a perturbation of the trim that shows the open-loop divergence (docs/model.md 1.7, V11)" causality="parameter" variability="fixed">
      <Real unit="m/s" start="0.1"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="q0" valueReference="33" description="Initial pitch rate, body frame, nose up positive" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="internal_step" valueReference="34" description="Fixed internal RK4 step; 0 &lt; internal_step &lt;= L/(2V). Default 1e-5 s as in the spec&apos;s reference simulation (docs/model.md 1.7)" causality="parameter" variability="fixed">
      <Real unit="s" start="1e-5"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="planing_coefficient" valueReference="35" description="Leading coefficient of the planing force (multiplies rho*pi*R^2*V^2). Default 1. RECONSTRUCTED (docs/model.md 1.5: the pi and 1/2 factors are uncertain)" causality="parameter" variability="fixed">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="cavity_variant" valueReference="100" description="Cavity profile at the transom: 1 = K1 = 1 - x/L_c (recommended default), 2 = K1 = 1 - (x - 2 R_n)/L_c (Semenenko offset). The variant is RECONSTRUCTED (docs/model.md 1.4)" causality="parameter" variability="fixed">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="memory_effect" valueReference="200" description="Planing immersion against the cavity section formed L/V earlier, centred on the nose&apos;s past depth (docs/model.md 1.6); false: the memoryless benchmark form (1.5). RECONSTRUCTED" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="cavity_buoyancy" valueReference="201" description="With memory_effect: the cavity section formed L/V earlier has risen by g (L/V)^2/2 (buoyant drift, about 2.8 mm at the defaults; docs/model.md 1.6, optional term). RECONSTRUCTED" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30"/>
      <Unknown index="5" dependencies="12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30"/>
      <Unknown index="6" dependencies="12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30"/>
      <Unknown index="7" dependencies="12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30"/>
      <Unknown index="8" dependencies="12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30"/>
      <Unknown index="9" dependencies="12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30"/>
      <Unknown index="10" dependencies="12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30"/>
      <Unknown index="11" dependencies="12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

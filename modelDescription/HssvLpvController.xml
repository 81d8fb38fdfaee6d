<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="HssvLpvController" guid="{18150ac8-139f-8ac2-a7eb-603ebbfb4cf7}" description="Gridded LPV angle-rate controller of the supercavitating vehicle (induced-L2 design scheduled on V and sigma), read from resources/controller.json and discretized exactly (zero-order hold) at the communication step. Outputs absolute deflection commands = u_trim + mixer * controller output, limited, with anti-windup." version="0.1.0" generationTool="hssv 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="HssvLpvController" canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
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
  <DefaultExperiment startTime="0.0" stopTime="1.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="p_ref" valueReference="1" description="Roll-rate reference, body x axis (c.g.), right wing down positive" causality="input" variability="continuous">
      <Real unit="rad/s" min="-100.0" max="100.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="q_ref" valueReference="2" description="Pitch-rate reference, body y axis (c.g.), nose up positive" causality="input" variability="continuous">
      <Real unit="rad/s" min="-100.0" max="100.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="r_ref" valueReference="3" description="Yaw-rate reference, body z axis (c.g.), nose right positive" causality="input" variability="continuous">
      <Real unit="rad/s" min="-100.0" max="100.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="p" valueReference="4" description="Measured roll rate, body x axis (rigid body, c.g.); connect to the plant&apos;s p" causality="input" variability="continuous">
      <Real unit="rad/s" min="-100.0" max="100.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="q" valueReference="5" description="Measured pitch rate, body y axis (rigid body, c.g.); connect to the plant&apos;s q" causality="input" variability="continuous">
      <Real unit="rad/s" min="-100.0" max="100.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="r" valueReference="6" description="Measured yaw rate, body z axis (rigid body, c.g.); connect to the plant&apos;s r" causality="input" variability="continuous">
      <Real unit="rad/s" min="-100.0" max="100.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="V" valueReference="7" description="Scheduling: speed of the c.g. relative to the water (plant output V); clamped to the gridded envelope of the data file" causality="input" variability="continuous">
      <Real unit="m/s" min="0.0" max="1500.0" start="75.0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="sigma" valueReference="8" description="Scheduling: cavitation number (the plant&apos;s sigma input); clamped to the gridded envelope" causality="input" variability="continuous">
      <Real unit="1" min="0.001" max="0.25" start="0.03"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="V_dot" valueReference="9" description="Rate of V (plant output V_dot); used only when the data file has AK_rho_dot, then clamped to the synthesis rate bound" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="sigma_dot" valueReference="10" description="Rate of sigma; used only when the data file has AK_rho_dot, then clamped to the synthesis rate bound" causality="input" variability="continuous">
      <Real unit="1/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="alpha" valueReference="11" description="Measured angle of attack atan2(w, u) at the c.g. (the vehicle&apos;s incidence estimate); connect to the plant&apos;s alpha. Used only when the data file lists it among its inputs" causality="input" variability="continuous">
      <Real unit="rad" min="-3.141592653589793" max="3.141592653589793" start="0.0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="beta" valueReference="12" description="Measured sideslip angle atan2(v, u) at the c.g. (the vehicle&apos;s incidence estimate); connect to the plant&apos;s beta. Used only when the data file lists it among its inputs" causality="input" variability="continuous">
      <Real unit="rad" min="-3.141592653589793" max="3.141592653589793" start="0.0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="delta_c_pitch" valueReference="20" description="Commanded cavitator pitch deflection (absolute: trim + feedback), body frame, conventions of docs/model.md 2.3; limited to the data file&apos;s limit" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="delta_c_yaw" valueReference="21" description="Commanded cavitator yaw deflection (absolute), body frame, conventions of docs/model.md 2.3; limited to the data file&apos;s limit" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="delta_f1" valueReference="22" description="Commanded deflection of fin 1 (absolute), conventions of docs/model.md 2.4; limited" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="delta_f2" valueReference="23" description="Commanded deflection of fin 2 (absolute), conventions of docs/model.md 2.4; limited" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="delta_f3" valueReference="24" description="Commanded deflection of fin 3 (absolute), conventions of docs/model.md 2.4; limited" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="delta_f4" valueReference="25" description="Commanded deflection of fin 4 (absolute), conventions of docs/model.md 2.4; limited" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="exact_zoh" valueReference="1" description="Discretize exactly (zero-order hold, one matrix exponential) at every scheduling point; false (default): exact at the corners of a sub-cell of the grid (64 per cell and parameter) and blended multilinearly, within 1e-6 of the exact closed loop" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="14" dependencies="2 3 4 8 9"/>
      <Unknown index="15" dependencies="2 3 4 8 9"/>
      <Unknown index="16" dependencies="2 3 4 8 9"/>
      <Unknown index="17" dependencies="2 3 4 8 9"/>
      <Unknown index="18" dependencies="2 3 4 8 9"/>
      <Unknown index="19" dependencies="2 3 4 8 9"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="14" dependencies="2 3 4 8 9 20"/>
      <Unknown index="15" dependencies="2 3 4 8 9 20"/>
      <Unknown index="16" dependencies="2 3 4 8 9 20"/>
      <Unknown index="17" dependencies="2 3 4 8 9 20"/>
      <Unknown index="18" dependencies="2 3 4 8 9 20"/>
      <Unknown index="19" dependencies="2 3 4 8 9 20"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

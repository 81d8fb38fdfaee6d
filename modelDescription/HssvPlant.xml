<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="HssvPlant" guid="{761a7965-0c46-8c27-aa2e-39c663481bd4}" description="6-DOF high-speed supercavitating vehicle (Vanek et al. CEP 2010 style) with the Logvinovich cavity memory model, fins with immersion, planing, actuator lags" version="0.1.0" generationTool="hssv 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="HssvPlant" canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="1/rad">
      <BaseUnit rad="-1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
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
  <DefaultExperiment startTime="0.0" stopTime="0.5" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="delta_c_pitch" valueReference="1" description="Commanded cavitator pitch deflection (positive: cavitator force up, body -z); docs/model.md 2.3" causality="input" variability="continuous">
      <Real unit="rad" min="-1.5707963267948966" max="1.5707963267948966" start="0.03213503478860452"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="delta_c_yaw" valueReference="2" description="Commanded cavitator yaw deflection (positive: cavitator force toward body -y); docs/model.md 2.3" causality="input" variability="continuous">
      <Real unit="rad" min="-1.5707963267948966" max="1.5707963267948966" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="delta_f1" valueReference="3" description="Commanded deflection of fin 1 (starboard, roll angle 0); alpha = delta + v_f.n/|v_f|; docs/model.md 2.4" causality="input" variability="continuous">
      <Real unit="rad" min="-1.5707963267948966" max="1.5707963267948966" start="0.09932647116477755"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="delta_f2" valueReference="4" description="Commanded deflection of fin 2 (bottom, roll angle 90 deg); docs/model.md 2.4" causality="input" variability="continuous">
      <Real unit="rad" min="-1.5707963267948966" max="1.5707963267948966" start="0.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="delta_f3" valueReference="5" description="Commanded deflection of fin 3 (port, roll angle 180 deg); docs/model.md 2.4" causality="input" variability="continuous">
      <Real unit="rad" min="-1.5707963267948966" max="1.5707963267948966" start="-0.09932647116477755"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="delta_f4" valueReference="6" description="Commanded deflection of fin 4 (top, roll angle 270 deg); docs/model.md 2.4" causality="input" variability="continuous">
      <Real unit="rad" min="-1.5707963267948966" max="1.5707963267948966" start="0.0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="thrust" valueReference="7" description="Thrust along body +x through the c.g." causality="input" variability="continuous">
      <Real unit="N" min="0.0" max="100000.0" start="2722.4518998277"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="sigma" valueReference="8" description="Cavitation number of the cavity being formed at the cavitator (sections keep their formation sigma)" causality="input" variability="continuous">
      <Real unit="1" min="0.001" max="0.25" start="0.03"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="u" valueReference="10" description="Velocity of the c.g. relative to the water, body x" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="v" valueReference="11" description="Velocity of the c.g. relative to the water, body y (starboard)" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="w" valueReference="12" description="Velocity of the c.g. relative to the water, body z (down)" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="p" valueReference="13" description="Roll rate, body x" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="q" valueReference="14" description="Pitch rate, body y" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="r" valueReference="15" description="Yaw rate, body z" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="x_n" valueReference="16" description="Position of the c.g., Earth North" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="y_e" valueReference="17" description="Position of the c.g., Earth East" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="z_d" valueReference="18" description="Position of the c.g., Earth Down (depth change)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="phi" valueReference="19" description="Roll angle, 3-2-1 Euler, body relative to Earth" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="theta" valueReference="20" description="Pitch angle, 3-2-1 Euler (nose up positive)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="psi" valueReference="21" description="Heading, 3-2-1 Euler" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="alpha" valueReference="22" description="Angle of attack atan2(w, u) at the c.g." causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="beta" valueReference="23" description="Sideslip atan2(v, u) at the c.g." causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="V" valueReference="24" description="Speed |v_B| of the c.g. relative to the water" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="V_dot" valueReference="25" description="Rate of change of V, from the state derivatives" causality="output" variability="continuous">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="planing_force" valueReference="26" description="Magnitude of the radial planing force at the transom (body y-z plane); 0 inside the cavity" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="fin_immersion1" valueReference="27" description="Relative wetted span of fin 1 (starboard)" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="fin_immersion2" valueReference="28" description="Relative wetted span of fin 2 (bottom)" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="fin_immersion3" valueReference="29" description="Relative wetted span of fin 3 (port)" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="fin_immersion4" valueReference="30" description="Relative wetted span of fin 4 (top)" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="cavity_radius_transom" valueReference="31" description="Radius of the cavity section at the transom (L aft of the cavitator), formation sigma" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="transom_offset" valueReference="32" description="Distance |d_t| from the body axis at the transom to the cavity-section centre (body y-z plane)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="delta_c_pitch_act" valueReference="33" description="Applied cavitator pitch deflection (lag and limit)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="delta_c_yaw_act" valueReference="34" description="Applied cavitator yaw deflection (lag and limit)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="delta_f1_act" valueReference="35" description="Applied deflection of fin 1 (lag and limit)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="delta_f2_act" valueReference="36" description="Applied deflection of fin 2 (lag and limit)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="delta_f3_act" valueReference="37" description="Applied deflection of fin 3 (lag and limit)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="delta_f4_act" valueReference="38" description="Applied deflection of fin 4 (lag and limit)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="rho" valueReference="100" description="Water density; project decision (the benchmark is normalised)" causality="parameter" variability="fixed">
      <Real unit="kg/m3" start="1000.0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="g" valueReference="101" description="Gravity; RECONSTRUCTED (benchmark)" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="L" valueReference="102" description="Body length, cavitator to transom; RECONSTRUCTED (benchmark)" causality="parameter" variability="fixed">
      <Real unit="m" start="1.8"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="R" valueReference="103" description="Body (cylinder) radius; RECONSTRUCTED (benchmark)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0508"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="R_n" valueReference="104" description="Cavitator disk radius; RECONSTRUCTED (benchmark)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0191"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="span" valueReference="105" description="Fin span from the body surface; NOT RECOVERED, arbitrary default 2R" causality="parameter" variability="fixed">
      <Real unit="m" start="0.1016"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="chord" valueReference="106" description="Fin chord; NOT RECOVERED, arbitrary default R (absorbed by the lift-slope calibration)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0508"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="density_ratio" valueReference="107" description="Body density over water density; RECONSTRUCTED (benchmark)" causality="parameter" variability="fixed">
      <Real unit="1" start="2.0"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="calibration_sigma" valueReference="108" description="Cavitation number of the fin lift-slope calibration (docs/model.md 2.4); the sigma input never changes it" causality="parameter" variability="fixed">
      <Real unit="1" start="0.03"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="mass_scale" valueReference="109" description="Multiplier on the cone+cylinder mass" causality="parameter" variability="fixed">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="inertia_scale" valueReference="110" description="Multiplier on the cone+cylinder moments of inertia" causality="parameter" variability="fixed">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="C_x0" valueReference="111" description="Disk drag coefficient at sigma = 0; RECONSTRUCTED (benchmark)" causality="parameter" variability="fixed">
      <Real unit="1" start="0.82"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="fin_effectiveness" valueReference="112" description="Benchmark fin effectiveness n from which the fin lift slope is calibrated; RECONSTRUCTED" causality="parameter" variability="fixed">
      <Real unit="1" start="0.5"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="sweep" valueReference="113" description="Fin sweepback angle; NOT RECOVERED (the calibration absorbs cos sweep)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="C_D0_f" valueReference="114" description="Fin profile drag coefficient; NOT RECOVERED, default 0 (non-zero breaks the benchmark collapse)" causality="parameter" variability="fixed">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="planing_coefficient" valueReference="115" description="Leading coefficient of the planing force rho pi R^2 V^2 [..]; RECONSTRUCTED" causality="parameter" variability="fixed">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="tau_act" valueReference="116" description="Time constant of every actuator&apos;s first-order lag" causality="parameter" variability="fixed">
      <Real unit="s" start="0.01"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="delta_max" valueReference="117" description="Position limit of every deflection (symmetric)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.35"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="history_span" valueReference="118" description="Length of the cavitator path kept for the cavity memory" causality="parameter" variability="fixed">
      <Real unit="s" start="0.1"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="V0" valueReference="119" description="Initial speed of the trimmed start (start_trimmed)" causality="parameter" variability="fixed">
      <Real unit="m/s" start="75.0"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="internal_step" valueReference="120" description="Upper bound of the internal integration step (integrator 1); the fixed RK4 step and cavity history sampling step (integrator 2)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.001"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="tolerance" valueReference="121" description="Relative tolerance of the adaptive integrator&apos;s local error estimate (integrator 1)" causality="parameter" variability="fixed">
      <Real unit="1" min="1e-14" max="0.01" start="1e-9"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="history_step" valueReference="122" description="Spacing of the cavity-history samples, independent of the integration step (integrator 1)" causality="parameter" variability="fixed">
      <Real unit="s" min="1e-6" max="0.005" start="0.00025"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="u_0" valueReference="150" description="Initial body x velocity of the c.g. (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="m/s" start="75.0"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="v_0" valueReference="151" description="Initial body y velocity of the c.g. (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="w_0" valueReference="152" description="Initial body z velocity of the c.g. (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="p_0" valueReference="153" description="Initial roll rate (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="q_0" valueReference="154" description="Initial pitch rate (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="r_0" valueReference="155" description="Initial yaw rate (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="x_n_0" valueReference="156" description="Initial North position of the c.g. (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="y_e_0" valueReference="157" description="Initial East position of the c.g. (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="z_d_0" valueReference="158" description="Initial Down position of the c.g. (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="phi_0" valueReference="159" description="Initial roll angle (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="theta_0" valueReference="160" description="Initial pitch angle (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="psi_0" valueReference="161" description="Initial heading (start_trimmed = false)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="mass" valueReference="200" description="Mass of the cone+cylinder body times mass_scale" causality="calculatedParameter" variability="fixed">
      <Real unit="kg"/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="x_g" valueReference="201" description="Centre of gravity aft of the cavitator, (17/28) L" causality="calculatedParameter" variability="fixed">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable name="I_xx" valueReference="202" description="Roll moment of inertia about the c.g." causality="calculatedParameter" variability="fixed">
      <Real unit="kg.m2"/>
    </ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable name="I_cg" valueReference="203" description="Pitch = yaw moment of inertia about the c.g." causality="calculatedParameter" variability="fixed">
      <Real unit="kg.m2"/>
    </ScalarVariable>
    <!-- index 78 -->
    <ScalarVariable name="fin_lift_slope" valueReference="204" description="Calibrated fin lift slope C_La,f cos(sweep) (docs/model.md 2.4)" causality="calculatedParameter" variability="fixed">
      <Real unit="1/rad"/>
    </ScalarVariable>
    <!-- index 79 -->
    <ScalarVariable name="cavity_variant" valueReference="1" description="Cavity profile K1 form: 1 = 1 - x/L_c (default), 2 = 1 - (x - 2 R_n)/L_c; docs/model.md 1.4, RECONSTRUCTED" causality="parameter" variability="fixed">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <!-- index 80 -->
    <ScalarVariable name="cavitator_model" valueReference="2" description="Cavitator force model: 1 benchmark_lift (default), 2 disk_normal; docs/model.md 2.3" causality="parameter" variability="fixed">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <!-- index 81 -->
    <ScalarVariable name="integrator" valueReference="3" description="Plant integrator: 1 adaptive Dormand-Prince 5(4) with located kinks (default), 2 fixed-step RK4 at internal_step" causality="parameter" variability="fixed">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <!-- index 82 -->
    <ScalarVariable name="memory_effect" valueReference="1" description="Cavity memory on (sections centred where the cavitator passed) or a straight tube along -v_c" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 83 -->
    <ScalarVariable name="start_trimmed" valueReference="2" description="Start at the zero-incidence level trim at V0 and the start sigma (else from the *_0 parameters)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 84 -->
    <ScalarVariable name="planing_drag" valueReference="3" description="Optional planing drag along body -x at the transom; RECONSTRUCTED, default off" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 85 -->
    <ScalarVariable name="buoyant_drift" valueReference="4" description="Optional buoyant rise g tau^2/2 of the cavity sections; RECONSTRUCTED, default off" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies="8 9"/>
      <Unknown index="26" dependencies="9"/>
      <Unknown index="27" dependencies="9"/>
      <Unknown index="28" dependencies="9"/>
      <Unknown index="29" dependencies="9"/>
      <Unknown index="30" dependencies="9"/>
      <Unknown index="31" dependencies="9"/>
      <Unknown index="32" dependencies="9"/>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="10" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="11" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="12" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="13" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="14" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="15" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="16" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="17" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="18" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="19" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="20" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="21" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="22" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="23" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="24" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="25" dependencies="2 3 4 5 6 7 8 9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="26" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="27" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="28" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="29" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="30" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="31" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="32" dependencies="9 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="33" dependencies="2 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="34" dependencies="3 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="35" dependencies="4 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="36" dependencies="5 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="37" dependencies="6 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="38" dependencies="7 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="74" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="75" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="76" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="77" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
      <Unknown index="78" dependencies="39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 79 80 81 82 83 84 85"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

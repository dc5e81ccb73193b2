<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="LocoDrive"
  guid="@GUID@"
  description="One driven axle of a locomotive around GearMesh's gear pair: traction motor (torque-speed characteristic, tractive-effort or speed control), elastic damped motor shaft to the pinion, elastic damped quill shaft from the wheel to the wheelset, Polach creep force on the rail, the train's mass share with a Davis running resistance. Takes the pinion and wheel motion (phi1, w1, phi2, w2), returns the shaft torques T1, T2."
  author="GearMesh developers"
  version="0.1.0"
  license="MIT OR Apache-2.0"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="LocoDrive"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="true"
    maxOutputDerivativeOrder="1"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/><DisplayUnit name="rpm" factor="9.549296585513721"/><DisplayUnit name="Hz" factor="0.15915494309189535"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/><DisplayUnit name="kN.m" factor="0.001"/></Unit>
    <Unit name="N.m/rad"><BaseUnit kg="1" m="2" s="-2" rad="-1"/><DisplayUnit name="kN.m/rad" factor="0.001"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
    <Unit name="N.m.s/m"><BaseUnit kg="1" m="1" s="-1"/></Unit>
    <Unit name="N.m/m"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/><DisplayUnit name="kN" factor="0.001"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N.s2/m2"><BaseUnit kg="1" m="-1"/></Unit>
    <Unit name="W"><BaseUnit kg="1" m="2" s="-3"/><DisplayUnit name="kW" factor="0.001"/></Unit>
    <Unit name="J"><BaseUnit kg="1" m="2" s="-2"/><DisplayUnit name="kJ" factor="0.001"/></Unit>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/><DisplayUnit name="km" factor="0.001"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="km/h" factor="3.6"/></Unit>
    <Unit name="s/m"><BaseUnit m="-1" s="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/><DisplayUnit name="ms" factor="1000"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/><DisplayUnit name="t" factor="0.001"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="errors: invalid parameters, calls in the wrong state, failed steps"/>
    <Category name="logStatusWarning" description="warnings: communication steps too large for the shafts"/>
    <Category name="logEvents" description="initialization results"/>
    <Category name="logAll" description="everything"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.0005"/>

  <ModelVariables>
    <ScalarVariable name="phi1" valueReference="1" causality="input" variability="continuous" description="pinion angle (GearMesh output phi1); between settings it is advanced with w1"><Real unit="rad" displayUnit="deg" start="0"/></ScalarVariable>
    <ScalarVariable name="w1" valueReference="2" causality="input" variability="continuous" description="pinion speed (GearMesh output w1)"><Real unit="rad/s" displayUnit="rpm" start="0"/></ScalarVariable>
    <ScalarVariable name="phi2" valueReference="3" causality="input" variability="continuous" description="wheel angle (GearMesh output phi2); between settings it is advanced with w2"><Real unit="rad" displayUnit="deg" start="0"/></ScalarVariable>
    <ScalarVariable name="w2" valueReference="4" causality="input" variability="continuous" description="wheel speed (GearMesh output w2)"><Real unit="rad/s" displayUnit="rpm" start="0"/></ScalarVariable>
    <ScalarVariable name="T1" valueReference="10" causality="output" variability="continuous" initial="calculated" description="motor-shaft torque driving the pinion k_ms (phi_m - phi1) + d_ms (w_m - w1) (GearMesh input T1)"><Real unit="N.m" displayUnit="kN.m"/></ScalarVariable>
    <ScalarVariable name="T2" valueReference="11" causality="output" variability="continuous" initial="calculated" description="quill-shaft torque loading the wheel k_q (phi2 - phi_w) + d_q (w2 - w_w), positive against its rotation (GearMesh input T2)"><Real unit="N.m" displayUnit="kN.m"/></ScalarVariable>
    <ScalarVariable name="w_m" valueReference="12" causality="output" variability="continuous" initial="calculated" description="motor speed"><Real unit="rad/s" displayUnit="rpm"/></ScalarVariable>
    <ScalarVariable name="w_w" valueReference="13" causality="output" variability="continuous" initial="calculated" description="wheelset speed"><Real unit="rad/s" displayUnit="rpm"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="14" causality="output" variability="continuous" initial="calculated" description="train speed"><Real unit="m/s" displayUnit="km/h"/></ScalarVariable>
    <ScalarVariable name="F_x" valueReference="15" causality="output" variability="continuous" initial="calculated" description="creep force of the wheelset on the rail (both wheels), positive driving the train"><Real unit="N" displayUnit="kN"/></ScalarVariable>
    <ScalarVariable name="T_m" valueReference="16" causality="output" variability="continuous" initial="calculated" description="motor air-gap torque"><Real unit="N.m" displayUnit="kN.m"/></ScalarVariable>
    <ScalarVariable name="E_motor" valueReference="17" causality="output" variability="continuous" initial="calculated" description="work of the motor torque, integral of T_m w_m"><Real unit="J" displayUnit="kJ"/></ScalarVariable>
    <ScalarVariable name="E_kin" valueReference="18" causality="output" variability="continuous" initial="calculated" description="kinetic energy of motor, wheelset and this axle's share of the train mass"><Real unit="J" displayUnit="kJ"/></ScalarVariable>
    <ScalarVariable name="E_strain" valueReference="19" causality="output" variability="continuous" initial="calculated" description="strain energy of the motor shaft and the quill shaft"><Real unit="J" displayUnit="kJ"/></ScalarVariable>
    <ScalarVariable name="E_damp" valueReference="20" causality="output" variability="continuous" initial="calculated" description="energy dissipated in the two shaft dampers"><Real unit="J" displayUnit="kJ"/></ScalarVariable>
    <ScalarVariable name="E_creep" valueReference="21" causality="output" variability="continuous" initial="calculated" description="energy dissipated by creep in the wheel-rail contact"><Real unit="J" displayUnit="kJ"/></ScalarVariable>
    <ScalarVariable name="E_resist" valueReference="22" causality="output" variability="continuous" initial="calculated" description="work against this axle's share of the running resistance"><Real unit="J" displayUnit="kJ"/></ScalarVariable>
    <ScalarVariable name="twist_ms" valueReference="23" causality="output" variability="continuous" initial="calculated" description="twist of the motor shaft phi_m - phi1"><Real unit="rad" displayUnit="deg"/></ScalarVariable>
    <ScalarVariable name="twist_q" valueReference="24" causality="output" variability="continuous" initial="calculated" description="twist of the quill shaft phi2 - phi_w"><Real unit="rad" displayUnit="deg"/></ScalarVariable>
    <ScalarVariable name="creepage" valueReference="25" causality="output" variability="continuous" initial="calculated" description="longitudinal creepage (w_w r_w - v) / max(|v|, v_creep_min)"><Real/></ScalarVariable>
    <ScalarVariable name="x" valueReference="26" causality="output" variability="continuous" initial="calculated" description="distance travelled by the train"><Real unit="m" displayUnit="km"/></ScalarVariable>
    <ScalarVariable name="j_m" valueReference="100" causality="parameter" variability="fixed" description="rotor inertia of the traction motor"><Real unit="kg.m2" start="10.0" min="1e-06" max="1000000.0"/></ScalarVariable>
    <ScalarVariable name="t_max" valueReference="101" causality="parameter" variability="fixed" description="largest motor torque (constant-torque range)"><Real unit="N.m" displayUnit="kN.m" start="15000.0" min="1.0" max="10000000.0"/></ScalarVariable>
    <ScalarVariable name="p_max" valueReference="102" causality="parameter" variability="fixed" description="largest motor power (constant-power range above the base speed p_max / t_max)"><Real unit="W" displayUnit="kW" start="1000000.0" min="1.0" max="1000000000.0"/></ScalarVariable>
    <ScalarVariable name="k_ms" valueReference="103" causality="parameter" variability="fixed" description="torsional stiffness of the motor shaft (motor to pinion)"><Real unit="N.m/rad" displayUnit="kN.m/rad" start="2000000.0" min="1.0" max="1000000000000.0"/></ScalarVariable>
    <ScalarVariable name="d_ms" valueReference="104" causality="parameter" variability="fixed" description="torsional damping of the motor shaft"><Real unit="N.m.s/rad" start="330.0" min="0" max="1000000000.0"/></ScalarVariable>
    <ScalarVariable name="k_q" valueReference="105" causality="parameter" variability="fixed" description="torsional stiffness of the quill shaft (gear wheel to wheelset)"><Real unit="N.m/rad" displayUnit="kN.m/rad" start="1000000.0" min="1.0" max="1000000000000.0"/></ScalarVariable>
    <ScalarVariable name="d_q" valueReference="106" causality="parameter" variability="fixed" description="torsional damping of the quill shaft"><Real unit="N.m.s/rad" start="510.0" min="0" max="1000000000.0"/></ScalarVariable>
    <ScalarVariable name="j_w" valueReference="107" causality="parameter" variability="fixed" description="wheelset inertia about its axle (without the gear wheel)"><Real unit="kg.m2" start="500.0" min="1e-06" max="1000000.0"/></ScalarVariable>
    <ScalarVariable name="r_w" valueReference="108" causality="parameter" variability="fixed" description="wheel rolling radius"><Real unit="m" displayUnit="mm" start="0.625" min="0.1" max="2.0"/></ScalarVariable>
    <ScalarVariable name="axle_load" valueReference="109" causality="parameter" variability="fixed" description="static axle load (both wheels)"><Real unit="N" displayUnit="kN" start="196133.0" min="1.0" max="10000000.0"/></ScalarVariable>
    <ScalarVariable name="f11" valueReference="110" causality="parameter" variability="fixed" description="Kalker's linear creep coefficient G a b c11 of one wheel"><Real unit="N" displayUnit="kN" start="11865600.0" min="1.0" max="10000000000.0"/></ScalarVariable>
    <ScalarVariable name="polach_ka" valueReference="111" causality="parameter" variability="fixed" description="Polach's reduction factor in the area of adhesion k_A (dry rail: 1.00)"><Real start="1.0" min="0.001" max="10"/></ScalarVariable>
    <ScalarVariable name="polach_ks" valueReference="112" causality="parameter" variability="fixed" description="Polach's reduction factor in the area of slip k_S (dry rail: 0.40)"><Real start="0.4" min="0.001" max="10"/></ScalarVariable>
    <ScalarVariable name="mu0" valueReference="113" causality="parameter" variability="fixed" description="friction coefficient at zero slip velocity (dry rail: 0.55)"><Real start="0.55" min="0.001" max="2"/></ScalarVariable>
    <ScalarVariable name="polach_a" valueReference="114" causality="parameter" variability="fixed" description="Polach's ratio A of the friction at infinite slip velocity to mu0 (0.40)"><Real start="0.4" min="0.001" max="1"/></ScalarVariable>
    <ScalarVariable name="polach_b" valueReference="115" causality="parameter" variability="fixed" description="Polach's exponential decrease B of the friction with the slip velocity (dry rail: 0.60 s/m)"><Real unit="s/m" start="0.6" min="0" max="100"/></ScalarVariable>
    <ScalarVariable name="v_creep_min" valueReference="116" causality="parameter" variability="fixed" description="smallest rolling speed in the creepage's denominator (numerical)"><Real unit="m/s" displayUnit="km/h" start="1.0" min="0.001" max="100"/></ScalarVariable>
    <ScalarVariable name="m_train" valueReference="117" causality="parameter" variability="fixed" description="mass of the whole train (locomotive and trailing load)"><Real unit="kg" displayUnit="t" start="600000.0" min="1.0" max="100000000.0"/></ScalarVariable>
    <ScalarVariable name="davis_a" valueReference="119" causality="parameter" variability="fixed" description="Davis constant term of the whole train's running resistance"><Real unit="N" displayUnit="kN" start="8825.984999999999" min="0" max="10000000.0"/></ScalarVariable>
    <ScalarVariable name="davis_b" valueReference="120" causality="parameter" variability="fixed" description="Davis linear term"><Real unit="N.s/m" start="60.0" min="0" max="1000000.0"/></ScalarVariable>
    <ScalarVariable name="davis_c" valueReference="121" causality="parameter" variability="fixed" description="Davis quadratic term"><Real unit="N.s2/m2" start="8.0" min="0" max="100000.0"/></ScalarVariable>
    <ScalarVariable name="v_eps" valueReference="122" causality="parameter" variability="fixed" description="speed below which the Davis constant term fades out (numerical)"><Real unit="m/s" displayUnit="km/h" start="0.01" min="1e-06" max="10"/></ScalarVariable>
    <ScalarVariable name="kp" valueReference="125" causality="parameter" variability="fixed" description="proportional gain of the speed controller (control = 2)"><Real unit="N.m.s/m" start="20000.0" min="0" max="1000000000.0"/></ScalarVariable>
    <ScalarVariable name="ki" valueReference="126" causality="parameter" variability="fixed" description="integral gain of the speed controller (control = 2)"><Real unit="N.m/m" start="10000.0" min="0" max="1000000000.0"/></ScalarVariable>
    <ScalarVariable name="n_axles" valueReference="1" causality="parameter" variability="fixed" description="number of driven axles sharing the train (all alike); the train mass and resistance per axle are 1/n_axles"><Integer start="6" min="1" max="64"/></ScalarVariable>
    <ScalarVariable name="control" valueReference="2" causality="parameter" variability="fixed" description="controller: 1 = tractive effort (demand = command x torque limit), 2 = speed (PI on v to v_set, anti-windup)"><Integer start="1" min="1" max="2"/></ScalarVariable>
    <ScalarVariable name="command" valueReference="123" causality="parameter" variability="tunable" description="tractive-effort command, fraction of the available motor torque (control = 1)"><Real start="1.0" min="-1.0" max="1.0"/></ScalarVariable>
    <ScalarVariable name="v_set" valueReference="124" causality="parameter" variability="tunable" description="set speed of the speed controller (control = 2)"><Real unit="m/s" displayUnit="km/h" start="22.22222222222222" min="-150.0" max="150.0"/></ScalarVariable>
    <ScalarVariable name="omega_ms" valueReference="200" causality="calculatedParameter" variability="fixed" initial="calculated" description="natural frequency of the motor shaft against the motor inertia, pinion held: sqrt(k_ms / j_m)"><Real unit="rad/s" displayUnit="Hz"/></ScalarVariable>
    <ScalarVariable name="omega_q" valueReference="201" causality="calculatedParameter" variability="fixed" initial="calculated" description="natural frequency of the quill shaft against the wheelset inertia, wheel held: sqrt(k_q / j_w)"><Real unit="rad/s" displayUnit="Hz"/></ScalarVariable>
    <ScalarVariable name="h_max" valueReference="202" causality="calculatedParameter" variability="fixed" initial="calculated" description="recommended largest communication step: 1/50 of the period of the stiffer shaft (larger omega_ms, omega_q); doStep warns above 1/20 of it"><Real unit="s" displayUnit="ms"/></ScalarVariable>
    <ScalarVariable name="h_warn" valueReference="203" causality="calculatedParameter" variability="fixed" initial="calculated" description="communication step above which doStep warns: 1/20 of the period of the stiffer shaft"><Real unit="s" displayUnit="ms"/></ScalarVariable>
    <ScalarVariable name="w_base" valueReference="204" causality="calculatedParameter" variability="fixed" initial="calculated" description="base speed of the motor p_max / t_max (corner of constant torque and constant power)"><Real unit="rad/s" displayUnit="rpm"/></ScalarVariable>
    <ScalarVariable name="F_adhesion" valueReference="205" causality="calculatedParameter" variability="fixed" initial="calculated" description="largest creep force of the wheelset, mu0 x axle_load (at zero slip velocity)"><Real unit="N" displayUnit="kN"/></ScalarVariable>
    <ScalarVariable name="blow_up_factor" valueReference="300" causality="local" variability="constant" description="a shaft torque this many times the largest static torque the shaft can carry (t_max for the motor shaft, mu0 x axle_load x r_w for the quill shaft) fails the step as a blow-up of the coupling"><Real start="100.0"/></ScalarVariable>
    <ScalarVariable name="step_warn_fraction" valueReference="301" causality="local" variability="constant" description="fraction of the period of the stiffer shaft above which doStep warns of the communication step (h_warn = step_warn_fraction x period)"><Real start="0.05"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="1 2" dependenciesKind="dependent dependent"/>
      <Unknown index="6" dependencies="3 4" dependenciesKind="dependent dependent"/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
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
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="54"/>
      <Unknown index="55"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

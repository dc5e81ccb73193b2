<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="GearMesh"
  guid="@GUID@"
  description="Spur gear mesh with involute tip relief: two rotating masses coupled by the real tooth mesh (load-dependent contact, damping, flank separation). Inputs are the torques; outputs the angles, speeds, mesh force and the dynamic factor V_Sigma."
  author="GearMesh developers"
  version="0.1.0"
  license="MIT OR Apache-2.0"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="GearMesh"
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
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/><DisplayUnit name="rpm" factor="9.549296585513721"/></Unit>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/><DisplayUnit name="µm" factor="1000000"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/><DisplayUnit name="kN" factor="0.001"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/><DisplayUnit name="N/mm" factor="0.001"/></Unit>
    <Unit name="N/m2"><BaseUnit kg="1" m="-1" s="-2"/><DisplayUnit name="N/(mm·µm)" factor="1e-09"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/><DisplayUnit name="N/mm2" factor="1e-06"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="StiffnessModel" description="Single tooth pair stiffness model">
      <Enumeration>
        <Item name="constant" value="1" description="constant single-pair stiffness c' (ISO 6336-1)"/>
        <Item name="wb_linear" value="2" description="Weber-Banaschek, linear (paper: WBlin)"/>
        <Item name="wb_nonlinear" value="3" description="Weber-Banaschek with non-linear Hertzian flattening (paper: WBHKp)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="ReliefStart" description="Where the tip relief starts">
      <Enumeration>
        <Item name="long" value="1" description="at the single contact point (pinion: D, wheel: B)"/>
        <Item name="short" value="2" description="at half of the double contact zone"/>
        <Item name="diameter" value="3" description="at the start diameter d_Ca1 / d_Ca2"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="ReliefShape" description="Shape of the tip relief in roll length">
      <Enumeration>
        <Item name="linear" value="1" description="linear from the start to the tip"/>
        <Item name="parabolic" value="2" description="parabolic (quadratic) from the start to the tip"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="DampingModel" description="How the pair damping coefficient is set">
      <Enumeration>
        <Item name="stiffness_proportional" value="1" description="K_j = 2 zeta k_j / omega_s"/>
        <Item name="constant" value="2" description="one constant coefficient K_pair per pair"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="errors: invalid parameters, calls in the wrong state, failed steps"/>
    <Category name="logStatusWarning" description="warnings"/>
    <Category name="logEvents" description="initialization results and step statistics"/>
    <Category name="logAll" description="everything"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="0.1" stepSize="0.0001"/>

  <ModelVariables>
    <ScalarVariable name="T1" valueReference="1" causality="input" variability="continuous" description="driving torque on the pinion"><Real unit="N.m" start="0"/></ScalarVariable>
    <ScalarVariable name="T2" valueReference="2" causality="input" variability="continuous" description="load torque on the wheel"><Real unit="N.m" start="0"/></ScalarVariable>
    <ScalarVariable name="phi1" valueReference="10" causality="output" variability="continuous" initial="calculated" description="pinion angle (0: pair 0 at the pitch point)"><Real unit="rad" displayUnit="deg"/></ScalarVariable>
    <ScalarVariable name="phi2" valueReference="11" causality="output" variability="continuous" initial="calculated" description="wheel angle, positive in its direction of motion"><Real unit="rad" displayUnit="deg"/></ScalarVariable>
    <ScalarVariable name="w1" valueReference="12" causality="output" variability="continuous" initial="calculated" description="pinion speed"><Real unit="rad/s" displayUnit="rpm"/></ScalarVariable>
    <ScalarVariable name="w2" valueReference="13" causality="output" variability="continuous" initial="calculated" description="wheel speed"><Real unit="rad/s" displayUnit="rpm"/></ScalarVariable>
    <ScalarVariable name="dsigma" valueReference="14" causality="output" variability="continuous" initial="calculated" description="travel error r_b1 phi1 - r_b2 phi2 on the line of action (positive compresses the drive flanks)"><Real unit="m" displayUnit="µm"/></ScalarVariable>
    <ScalarVariable name="F_mesh" valueReference="15" causality="output" variability="continuous" initial="calculated" description="total normal mesh force F_N"><Real unit="N" displayUnit="kN"/></ScalarVariable>
    <ScalarVariable name="V_Sigma" valueReference="16" causality="output" variability="continuous" initial="calculated" description="dynamic factor F_N / F_nom (0 when F_nom = 0)"><Real/></ScalarVariable>
    <ScalarVariable name="V_Sigma_max" valueReference="17" causality="output" variability="continuous" initial="calculated" description="maximum of V_Sigma over the last completed mesh cycle"><Real/></ScalarVariable>
    <ScalarVariable name="n_contact" valueReference="10" causality="output" variability="discrete" initial="calculated" description="tooth pairs in contact"><Integer/></ScalarVariable>
    <ScalarVariable name="z1" valueReference="1" causality="parameter" variability="fixed" description="tooth number of the pinion"><Integer start="53" min="6" max="1000"/></ScalarVariable>
    <ScalarVariable name="z2" valueReference="2" causality="parameter" variability="fixed" description="tooth number of the wheel"><Integer start="65" min="6" max="10000"/></ScalarVariable>
    <ScalarVariable name="m_n" valueReference="100" causality="parameter" variability="fixed" description="normal module"><Real unit="m" displayUnit="mm" start="0.012" min="0.0001" max="0.2"/></ScalarVariable>
    <ScalarVariable name="alpha_n" valueReference="101" causality="parameter" variability="fixed" description="normal pressure angle"><Real unit="rad" displayUnit="deg" start="0.3490658503988659" min="0.17453292519943295" max="0.6108652381980153"/></ScalarVariable>
    <ScalarVariable name="x1" valueReference="102" causality="parameter" variability="fixed" description="profile shift coefficient of the pinion"><Real start="0" min="-1" max="1.5"/></ScalarVariable>
    <ScalarVariable name="x2" valueReference="103" causality="parameter" variability="fixed" description="profile shift coefficient of the wheel"><Real start="0" min="-1" max="1.5"/></ScalarVariable>
    <ScalarVariable name="b" valueReference="104" causality="parameter" variability="fixed" description="face width"><Real unit="m" displayUnit="mm" start="0.15" min="0.0001" max="2"/></ScalarVariable>
    <ScalarVariable name="E" valueReference="105" causality="parameter" variability="fixed" description="Young's modulus of both gears"><Real unit="Pa" displayUnit="N/mm2" start="206000000000" min="1000000000" max="1000000000000"/></ScalarVariable>
    <ScalarVariable name="nu" valueReference="106" causality="parameter" variability="fixed" description="Poisson's ratio of both gears"><Real start="0.3" min="0" max="0.49"/></ScalarVariable>
    <ScalarVariable name="J1" valueReference="107" causality="parameter" variability="fixed" description="moment of inertia of the pinion side"><Real unit="kg.m2" start="12.1" min="1e-09" max="1000000"/></ScalarVariable>
    <ScalarVariable name="J2" valueReference="108" causality="parameter" variability="fixed" description="moment of inertia of the wheel side"><Real unit="kg.m2" start="27.39" min="1e-09" max="1000000"/></ScalarVariable>
    <ScalarVariable name="C_a1" valueReference="109" causality="parameter" variability="fixed" description="tip relief amount of the pinion (at its tip, along the line of action)"><Real unit="m" displayUnit="µm" start="5e-05" min="0" max="0.001"/></ScalarVariable>
    <ScalarVariable name="C_a2" valueReference="110" causality="parameter" variability="fixed" description="tip relief amount of the wheel (at its tip, along the line of action)"><Real unit="m" displayUnit="µm" start="5e-05" min="0" max="0.001"/></ScalarVariable>
    <ScalarVariable name="stiffness_model" valueReference="3" causality="parameter" variability="fixed" description="single tooth pair stiffness model"><Enumeration declaredType="StiffnessModel" start="2"/></ScalarVariable>
    <ScalarVariable name="zeta" valueReference="111" causality="parameter" variability="fixed" description="mesh damping ratio of the stiffness-proportional damping K_j = 2 zeta k_j / omega_s"><Real start="0.05" min="0" max="1"/></ScalarVariable>
    <ScalarVariable name="w1_start" valueReference="112" causality="parameter" variability="fixed" description="initial pinion speed (the wheel starts at the kinematic speed)"><Real unit="rad/s" displayUnit="rpm" start="0" min="-10000" max="10000"/></ScalarVariable>
    <ScalarVariable name="c_prime" valueReference="113" causality="parameter" variability="fixed" description="single-pair stiffness per face width of the constant model (0: ISO 6336-1 c')"><Real unit="N/m2" displayUnit="N/(mm·µm)" start="0" min="0" max="1000000000000"/></ScalarVariable>
    <ScalarVariable name="b_s" valueReference="114" causality="parameter" variability="fixed" description="web thickness of a built-up wheel (0: solid gear), enters C_R"><Real unit="m" displayUnit="mm" start="0" min="0" max="2"/></ScalarVariable>
    <ScalarVariable name="s_R" valueReference="115" causality="parameter" variability="fixed" description="rim thickness of a built-up wheel (0: solid gear), enters C_R"><Real unit="m" displayUnit="mm" start="0" min="0" max="1"/></ScalarVariable>
    <ScalarVariable name="h_aP" valueReference="116" causality="parameter" variability="fixed" description="addendum of the basic rack per m_n"><Real start="1" min="0.5" max="1.5"/></ScalarVariable>
    <ScalarVariable name="h_fP" valueReference="117" causality="parameter" variability="fixed" description="dedendum of the basic rack per m_n"><Real start="1.25" min="0.8" max="2"/></ScalarVariable>
    <ScalarVariable name="rho_fP" valueReference="118" causality="parameter" variability="fixed" description="root radius of the basic rack per m_n"><Real start="0.38" min="0" max="0.6"/></ScalarVariable>
    <ScalarVariable name="d_a1" valueReference="119" causality="parameter" variability="fixed" description="tip diameter of the pinion (0: standard d + 2 m_n (h_aP + x1))"><Real unit="m" displayUnit="mm" start="0" min="0" max="20"/></ScalarVariable>
    <ScalarVariable name="d_a2" valueReference="120" causality="parameter" variability="fixed" description="tip diameter of the wheel (0: standard d + 2 m_n (h_aP + x2))"><Real unit="m" displayUnit="mm" start="0" min="0" max="20"/></ScalarVariable>
    <ScalarVariable name="a_w" valueReference="121" causality="parameter" variability="fixed" description="working centre distance (0: from x1 + x2)"><Real unit="m" displayUnit="mm" start="0" min="0" max="20"/></ScalarVariable>
    <ScalarVariable name="tol" valueReference="122" causality="parameter" variability="fixed" description="relative tolerance of the integrator (absolute: tol x 1 um on dsigma)"><Real start="1e-08" min="1e-13" max="0.001"/></ScalarVariable>
    <ScalarVariable name="F_nom" valueReference="123" causality="parameter" variability="fixed" description="fixed nominal force for V_Sigma (0: T2 / r_b2)"><Real unit="N" displayUnit="kN" start="0" min="0" max="1000000000"/></ScalarVariable>
    <ScalarVariable name="eps_alpha" valueReference="200" causality="calculatedParameter" variability="fixed" initial="calculated" description="transverse contact ratio"><Real/></ScalarVariable>
    <ScalarVariable name="p_b" valueReference="201" causality="calculatedParameter" variability="fixed" initial="calculated" description="base pitch"><Real unit="m" displayUnit="mm"/></ScalarVariable>
    <ScalarVariable name="r_b1" valueReference="202" causality="calculatedParameter" variability="fixed" initial="calculated" description="base radius of the pinion"><Real unit="m" displayUnit="mm"/></ScalarVariable>
    <ScalarVariable name="r_b2" valueReference="203" causality="calculatedParameter" variability="fixed" initial="calculated" description="base radius of the wheel"><Real unit="m" displayUnit="mm"/></ScalarVariable>
    <ScalarVariable name="c_single_max" valueReference="204" causality="calculatedParameter" variability="fixed" initial="calculated" description="maximum single-pair stiffness per face width"><Real unit="N/m2" displayUnit="N/(mm·µm)"/></ScalarVariable>
    <ScalarVariable name="c_gamma" valueReference="205" causality="calculatedParameter" variability="fixed" initial="calculated" description="gear engagement stiffness per face width at the nominal load (mean mesh stiffness)"><Real unit="N/m2" displayUnit="N/(mm·µm)"/></ScalarVariable>
    <ScalarVariable name="m_red" valueReference="206" causality="calculatedParameter" variability="fixed" initial="calculated" description="reduced mass on the line of action J1 J2 / (J1 r_b2^2 + J2 r_b1^2)"><Real unit="kg"/></ScalarVariable>
    <ScalarVariable name="omega_s" valueReference="207" causality="calculatedParameter" variability="fixed" initial="calculated" description="mesh eigenfrequency sqrt(c_gamma b / m_red)"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="n_E1" valueReference="208" causality="calculatedParameter" variability="fixed" initial="calculated" description="pinion speed of the main resonance omega_s / z1"><Real unit="rad/s" displayUnit="rpm"/></ScalarVariable>
    <ScalarVariable name="g_alpha" valueReference="209" causality="calculatedParameter" variability="fixed" initial="calculated" description="length of the path of contact AE"><Real unit="m" displayUnit="mm"/></ScalarVariable>
    <ScalarVariable name="relief_start1" valueReference="4" causality="parameter" variability="fixed" description="start of the pinion's tip relief"><Enumeration declaredType="ReliefStart" start="1"/></ScalarVariable>
    <ScalarVariable name="relief_start2" valueReference="5" causality="parameter" variability="fixed" description="start of the wheel's tip relief"><Enumeration declaredType="ReliefStart" start="1"/></ScalarVariable>
    <ScalarVariable name="d_Ca1" valueReference="124" causality="parameter" variability="fixed" description="start diameter of the pinion's relief (used with relief_start1 = diameter)"><Real unit="m" displayUnit="mm" start="0" min="0" max="20"/></ScalarVariable>
    <ScalarVariable name="d_Ca2" valueReference="125" causality="parameter" variability="fixed" description="start diameter of the wheel's relief (used with relief_start2 = diameter)"><Real unit="m" displayUnit="mm" start="0" min="0" max="20"/></ScalarVariable>
    <ScalarVariable name="relief_shape1" valueReference="6" causality="parameter" variability="fixed" description="shape of the pinion's tip relief"><Enumeration declaredType="ReliefShape" start="1"/></ScalarVariable>
    <ScalarVariable name="relief_shape2" valueReference="7" causality="parameter" variability="fixed" description="shape of the wheel's tip relief"><Enumeration declaredType="ReliefShape" start="1"/></ScalarVariable>
    <ScalarVariable name="corner_contact" valueReference="1" causality="parameter" variability="fixed" description="tip corners may touch before A and after E (false: contact on A..E only, the classic model)"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="p_ref" valueReference="126" causality="parameter" variability="fixed" description="specific load at which wb_linear linearizes the Hertzian flattening"><Real unit="N/m" displayUnit="N/mm" start="300000" min="1000" max="10000000"/></ScalarVariable>
    <ScalarVariable name="C_M" valueReference="127" causality="parameter" variability="fixed" description="ratio of real to theoretical Weber-Banaschek stiffness (ISO 6336-1 C_M; 1 = theoretical)"><Real start="0.8" min="0.1" max="1"/></ScalarVariable>
    <ScalarVariable name="damping_model" valueReference="8" causality="parameter" variability="fixed" description="pair damping: stiffness-proportional (zeta) or constant (K_pair)"><Enumeration declaredType="DampingModel" start="1"/></ScalarVariable>
    <ScalarVariable name="K_pair" valueReference="128" causality="parameter" variability="fixed" description="constant damping coefficient per pair (damping_model = constant)"><Real unit="N.s/m" start="30000" min="0" max="1000000000"/></ScalarVariable>
    <ScalarVariable name="j_bn" valueReference="129" causality="parameter" variability="fixed" description="normal backlash; 0.01 m or more switches the back flanks off"><Real unit="m" displayUnit="mm" start="0.0004" min="0" max="1"/></ScalarVariable>
    <ScalarVariable name="phi1_start" valueReference="130" causality="parameter" variability="fixed" description="initial pinion angle (0: tooth pair 0 at the pitch point)"><Real unit="rad" displayUnit="deg" start="0" min="-1000" max="1000"/></ScalarVariable>
    <ScalarVariable name="F_pair_1" valueReference="18" causality="output" variability="continuous" initial="calculated" description="drive-flank force of the pair that entered last"><Real unit="N" displayUnit="kN"/></ScalarVariable>
    <ScalarVariable name="F_pair_2" valueReference="19" causality="output" variability="continuous" initial="calculated" description="drive-flank force of the pair before it"><Real unit="N" displayUnit="kN"/></ScalarVariable>
    <ScalarVariable name="F_pair_3" valueReference="20" causality="output" variability="continuous" initial="calculated" description="drive-flank force of the third pair"><Real unit="N" displayUnit="kN"/></ScalarVariable>
    <ScalarVariable name="tooth_1" valueReference="11" causality="output" variability="discrete" initial="calculated" description="pinion tooth number (0..z1-1) of the pair in slot 1; -1 when no drive pair touches"><Integer/></ScalarVariable>
    <ScalarVariable name="F_mean" valueReference="21" causality="output" variability="continuous" initial="calculated" description="mean mesh force over the last completed mesh cycle"><Real unit="N" displayUnit="kN"/></ScalarVariable>
    <ScalarVariable name="separated" valueReference="2" causality="output" variability="discrete" initial="calculated" description="no tooth pair carries force (flank separation)"><Boolean/></ScalarVariable>
    <ScalarVariable name="c_mesh" valueReference="22" causality="output" variability="continuous" initial="calculated" description="realised mesh stiffness per face width: tangent stiffness of the pairs carrying force, over b (0 when separated)"><Real unit="N/m2" displayUnit="N/(mm·µm)"/></ScalarVariable>
    <ScalarVariable name="r_k1" valueReference="131" causality="parameter" variability="fixed" description="tip edge radius of the pinion (0: sharp corner), at most 0.25 m_n"><Real unit="m" displayUnit="mm" start="0" min="0" max="0.05"/></ScalarVariable>
    <ScalarVariable name="r_k2" valueReference="132" causality="parameter" variability="fixed" description="tip edge radius of the wheel (0: sharp corner), at most 0.25 m_n"><Real unit="m" displayUnit="mm" start="0" min="0" max="0.05"/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies="2" dependenciesKind="dependent"/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="62" dependencies=""/>
      <Unknown index="63" dependencies=""/>
      <Unknown index="64" dependencies=""/>
      <Unknown index="65" dependencies=""/>
      <Unknown index="66" dependencies=""/>
      <Unknown index="67" dependencies=""/>
      <Unknown index="68" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>

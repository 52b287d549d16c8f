<?xml version="1.0" ?>
<fmiModelDescription fmiVersion="2.0" modelName="WheelController" guid="354a2df6-faf5-11f1-a902-02fc00000001" generationTool="PythonFMU 0.7.0" generationDateAndTime="2026-12-18T15:10:49+00:00" variableNamingConvention="flat" description="Wheel dynamics controller of Wang et al. 2021: parameter controller = eso-asmc | smc | ratsmc; nominal robot parameters; outputs the commanded torque (unsaturated), f_hat, s, e1, e2. Any communication step: the command holds over it and the observer and integrals advance in forward-Euler sub-steps of at most max_substep (default 0.1 s; the ESO is unstable above 0.134 s)" author="mwmr-fmi developers" license="MIT" version="0.1.0">
  
	
  <CoSimulation needsExecutionTool="true" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUstate="true" canSerializeFMUstate="true" modelIdentifier="WheelController" canNotUseMemoryManagementFunctions="true"/>
  
	
  <UnitDefinitions>
    <Unit name="1"/>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="1/s2">
      <BaseUnit s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit rad="1" s="-1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
      <DisplayUnit name="rpm" factor="9.549296585513721"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit rad="1" s="-2"/>
      <DisplayUnit name="deg/s2" factor="57.29577951308232"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    
		
    <Category name="logStatusWarning" description="Log messages with fmi2Warning status."/>
    
		
    <Category name="logStatusDiscard" description="Log messages with fmi2Discard status."/>
    
		
    <Category name="logStatusError" description="Log messages with fmi2Error status."/>
    
		
    <Category name="logStatusFatal" description="Log messages with fmi2Fatal status."/>
    
		
    <Category name="logAll" description="Log all messages."/>
    
	
  </LogCategories>
  
	
  <DefaultExperiment startTime="0.0" stopTime="80.0" stepSize="0.01"/>
  <ModelVariables>
    
		
    <ScalarVariable name="controller" valueReference="0" description="control law [controller, Section 4-5]" causality="parameter" variability="fixed">
      
			
      <String start="eso-asmc"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_hat0_1" valueReference="1" description="initial ESO speed estimate (adopted: w(0)) [w_hat(0), (32)], component 1" causality="parameter" variability="fixed">
      
			
      <Real start="0.25" unit="rad/s" displayUnit="deg/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_hat0_2" valueReference="2" description="initial ESO speed estimate (adopted: w(0)) [w_hat(0), (32)], component 2" causality="parameter" variability="fixed">
      
			
      <Real start="1.5" unit="rad/s" displayUnit="deg/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_hat0_3" valueReference="3" description="initial ESO speed estimate (adopted: w(0)) [w_hat(0), (32)], component 3" causality="parameter" variability="fixed">
      
			
      <Real start="1.5" unit="rad/s" displayUnit="deg/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_hat0_4" valueReference="4" description="initial ESO speed estimate (adopted: w(0)) [w_hat(0), (32)], component 4" causality="parameter" variability="fixed">
      
			
      <Real start="0.25" unit="rad/s" displayUnit="deg/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="max_substep" valueReference="5" description="longest forward-Euler step of the observer and the laws' integrals: a communication step is cut into equal sub-steps no longer than this (adopted: 0.1 s, the longest step of the paper's scenarios, whose Euler run reproduces Table 2; Euler on the ESO (33) is unstable above about 0.134 s with Kz1 = 20, Kz2 = 150) [max_substep, (32)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.1" unit="s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="eso_kz1" valueReference="6" description="observer gain on the speed error (adopted sign) [K_z1, (32)]" causality="parameter" variability="fixed">
      
			
      <Real start="20" unit="1/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="eso_kz2" valueReference="7" description="observer gain of the disturbance estimate (adopted sign) [K_z2, (32)]" causality="parameter" variability="fixed">
      
			
      <Real start="150" unit="1/s2" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="asmc_K1" valueReference="8" description="sliding surface gain, K_1 = k I [K_1, (38)]" causality="parameter" variability="fixed">
      
			
      <Real start="2" unit="1/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="asmc_upsilon" valueReference="9" description="adaptation rate of k_2i [Upsilon_i, (40)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.2" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="asmc_zeta" valueReference="10" description="adaptation rate of k_3i [zeta_i, (40)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.1" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="asmc_chi" valueReference="11" description="boundary-layer thickness (adopted) [chi, (39)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.01" unit="rad/s" displayUnit="deg/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="asmc_k2_0" valueReference="12" description="initial switching gain (adopted) [k_2i(0), (40)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.1" unit="rad/s2" displayUnit="deg/s2" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="asmc_k3_0" valueReference="13" description="initial linear gain (adopted) [k_3i(0), (40)]" causality="parameter" variability="fixed">
      
			
      <Real start="1" unit="1/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="smc_K1" valueReference="14" description="sliding surface gain [K_1, (45)]" causality="parameter" variability="fixed">
      
			
      <Real start="2" unit="1/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="smc_K2" valueReference="15" description="switching gain [K_2, (45)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.1" unit="rad/s2" displayUnit="deg/s2" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="smc_K3" valueReference="16" description="linear reaching gain [K_3, (45)]" causality="parameter" variability="fixed">
      
			
      <Real start="1" unit="1/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="ratsmc_K2" valueReference="17" description="terminal reaching gain [K_2c, (46)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.1" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="ratsmc_K3" valueReference="18" description="linear reaching gain [K_3c, (46)]" causality="parameter" variability="fixed">
      
			
      <Real start="5" unit="1/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="ratsmc_c1" valueReference="19" description="gain of sig^sigma1(e1) [c_1, (46)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.01" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="ratsmc_c2" valueReference="20" description="gain of sig^sigma2(e1) [c_2, (46)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.01" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="ratsmc_sigma1" valueReference="21" description="exponent sigma_1 [sigma_1, (46)]" causality="parameter" variability="fixed">
      
			
      <Real start="2" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="ratsmc_sigma2" valueReference="22" description="exponent sigma_2 [sigma_2, (46)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.6" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="ratsmc_nu" valueReference="23" description="exponent of |s| [nu, (46)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.5" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="ratsmc_varsigma1" valueReference="24" description="adaptation rate f_hat_dot = varsigma_1 s [varsigma_1, (46)]" causality="parameter" variability="fixed">
      
			
      <Real start="-25" unit="1" max="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="m" valueReference="25" description="robot mass [m, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="300" unit="kg" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="Iz" valueReference="26" description="yaw inertia of the robot [I_z, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="200" unit="kg.m2" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="Iw" valueReference="27" description="wheel inertia [I_w, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="5" unit="kg.m2" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="R" valueReference="28" description="wheel radius [R, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.05" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="L" valueReference="29" description="longitudinal wheel distance to centre [L, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.8" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="l" valueReference="30" description="lateral wheel distance to centre [l, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.5" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="lam" valueReference="31" description="viscous friction per wheel (H_n = diag(lambda)) [lambda_i, (9)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.5" unit="N.m.s/rad" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau_max" valueReference="32" description="torque saturation, sat clips to [-tau_max, tau_max] (adopted: Figs. 8, 11, 13) [tau_max, (30)]" causality="parameter" variability="fixed">
      
			
      <Real start="50" unit="N.m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d1" valueReference="33" description="desired wheel speed w_d = J+ (v_l + u), wheel 1 (front-left)" causality="input" variability="continuous">
      
			
      <Real start="0.25" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d2" valueReference="34" description="desired wheel speed w_d = J+ (v_l + u), wheel 2 (front-right)" causality="input" variability="continuous">
      
			
      <Real start="1.5" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d3" valueReference="35" description="desired wheel speed w_d = J+ (v_l + u), wheel 3 (rear-left)" causality="input" variability="continuous">
      
			
      <Real start="1.5" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d4" valueReference="36" description="desired wheel speed w_d = J+ (v_l + u), wheel 4 (rear-right)" causality="input" variability="continuous">
      
			
      <Real start="0.25" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d_dot1" valueReference="37" description="desired wheel acceleration (backward difference over Ts), wheel 1 (front-left)" causality="input" variability="continuous">
      
			
      <Real start="0" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d_dot2" valueReference="38" description="desired wheel acceleration (backward difference over Ts), wheel 2 (front-right)" causality="input" variability="continuous">
      
			
      <Real start="0" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d_dot3" valueReference="39" description="desired wheel acceleration (backward difference over Ts), wheel 3 (rear-left)" causality="input" variability="continuous">
      
			
      <Real start="0" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d_dot4" valueReference="40" description="desired wheel acceleration (backward difference over Ts), wheel 4 (rear-right)" causality="input" variability="continuous">
      
			
      <Real start="0" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w1" valueReference="41" description="wheel speed, wheel 1 (front-left)" causality="input" variability="continuous">
      
			
      <Real start="0.25" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w2" valueReference="42" description="wheel speed, wheel 2 (front-right)" causality="input" variability="continuous">
      
			
      <Real start="1.5" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w3" valueReference="43" description="wheel speed, wheel 3 (rear-left)" causality="input" variability="continuous">
      
			
      <Real start="1.5" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w4" valueReference="44" description="wheel speed, wheel 4 (rear-right)" causality="input" variability="continuous">
      
			
      <Real start="0.25" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau1" valueReference="45" description="commanded wheel torque (the plant saturates it), Eqs. (42), (45), (46), wheel 1 (front-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="N.m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau2" valueReference="46" description="commanded wheel torque (the plant saturates it), Eqs. (42), (45), (46), wheel 2 (front-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="N.m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau3" valueReference="47" description="commanded wheel torque (the plant saturates it), Eqs. (42), (45), (46), wheel 3 (rear-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="N.m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau4" valueReference="48" description="commanded wheel torque (the plant saturates it), Eqs. (42), (45), (46), wheel 4 (rear-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="N.m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="f_hat1" valueReference="49" description="disturbance estimate, Eqs. (32), (46), wheel 1 (front-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="f_hat2" valueReference="50" description="disturbance estimate, Eqs. (32), (46), wheel 2 (front-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="f_hat3" valueReference="51" description="disturbance estimate, Eqs. (32), (46), wheel 3 (rear-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="f_hat4" valueReference="52" description="disturbance estimate, Eqs. (32), (46), wheel 4 (rear-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="s1" valueReference="53" description="sliding variable, Eqs. (38), (46), wheel 1 (front-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="s2" valueReference="54" description="sliding variable, Eqs. (38), (46), wheel 2 (front-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="s3" valueReference="55" description="sliding variable, Eqs. (38), (46), wheel 3 (rear-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="s4" valueReference="56" description="sliding variable, Eqs. (38), (46), wheel 4 (rear-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="e1_1" valueReference="57" description="velocity error e1 = w_d - w, Eq. (37), wheel 1 (front-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="e1_2" valueReference="58" description="velocity error e1 = w_d - w, Eq. (37), wheel 2 (front-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="e1_3" valueReference="59" description="velocity error e1 = w_d - w, Eq. (37), wheel 3 (rear-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="e1_4" valueReference="60" description="velocity error e1 = w_d - w, Eq. (37), wheel 4 (rear-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="e2_1" valueReference="61" description="angle error e2 = int e1, Eq. (37), wheel 1 (front-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="e2_2" valueReference="62" description="angle error e2 = int e1, Eq. (37), wheel 2 (front-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="e2_3" valueReference="63" description="angle error e2 = int e1, Eq. (37), wheel 3 (rear-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="e2_4" valueReference="64" description="angle error e2 = int e1, Eq. (37), wheel 4 (rear-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
	
  </ModelVariables>
  
	
  <ModelStructure>
    
		
    <Outputs>
      <Unknown index="46" dependencies=""/>
      <Unknown index="47" dependencies=""/>
      <Unknown index="48" dependencies=""/>
      <Unknown index="49" dependencies=""/>
      <Unknown index="50" dependencies=""/>
      <Unknown index="51" dependencies=""/>
      <Unknown index="52" dependencies=""/>
      <Unknown index="53" dependencies=""/>
      <Unknown index="54" dependencies=""/>
      <Unknown index="55" dependencies=""/>
      <Unknown index="56" dependencies=""/>
      <Unknown index="57" dependencies=""/>
      <Unknown index="58" dependencies=""/>
      <Unknown index="59" dependencies=""/>
      <Unknown index="60" dependencies=""/>
      <Unknown index="61" dependencies=""/>
      <Unknown index="62" dependencies=""/>
      <Unknown index="63" dependencies=""/>
      <Unknown index="64" dependencies=""/>
      <Unknown index="65" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="54"/>
      <Unknown index="55"/>
      <Unknown index="56"/>
      <Unknown index="57"/>
      <Unknown index="58"/>
      <Unknown index="59"/>
      <Unknown index="60"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
    </InitialUnknowns>
  </ModelStructure>
  

</fmiModelDescription>

<?xml version="1.0" ?>
<fmiModelDescription fmiVersion="2.0" modelName="MecanumPlant" guid="33f44126-faf5-11f1-a902-02fc00000001" generationTool="PythonFMU 0.7.0" generationDateAndTime="2026-12-18T15:10:47+00:00" variableNamingConvention="flat" description="Mecanum robot of Wang et al. 2021: wheel dynamics (29) with torque saturation (30), disturbance f_dis and world kinematics (4); true parameters may differ from nominal. Any communication step: integrated by method (euler / rk4) in substeps equal sub-steps" author="mwmr-fmi developers" license="MIT" version="0.1.0">
  
	
  <CoSimulation needsExecutionTool="true" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUstate="true" canSerializeFMUstate="true" modelIdentifier="MecanumPlant" canNotUseMemoryManagementFunctions="true"/>
  
	
  <UnitDefinitions>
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
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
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
    
		
    <ScalarVariable name="m" valueReference="0" description="robot mass [m, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="300" unit="kg" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="Iz" valueReference="1" description="yaw inertia of the robot [I_z, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="200" unit="kg.m2" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="Iw" valueReference="2" description="wheel inertia [I_w, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="5" unit="kg.m2" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="R" valueReference="3" description="wheel radius [R, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.05" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="L" valueReference="4" description="longitudinal wheel distance to centre [L, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.8" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="l" valueReference="5" description="lateral wheel distance to centre [l, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.5" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="lam" valueReference="6" description="viscous friction per wheel (H_n = diag(lambda)) [lambda_i, (9)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.5" unit="N.m.s/rad" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau_max" valueReference="7" description="torque saturation, sat clips to [-tau_max, tau_max] (adopted: Figs. 8, 11, 13) [tau_max, (30)]" causality="parameter" variability="fixed">
      
			
      <Real start="50" unit="N.m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="method" valueReference="8" description="fixed-step integrator" causality="parameter" variability="fixed">
      
			
      <String start="rk4"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="substeps" valueReference="9" description="integrator sub-steps per call" causality="parameter" variability="fixed">
      
			
      <Integer start="1" min="1" max="100000"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x0" valueReference="10" description="initial x position [x_f(0), Section 5]" causality="parameter" variability="fixed">
      
			
      <Real start="-0.2" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="y0" valueReference="11" description="initial y position [y_f(0), Section 5]" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="theta0" valueReference="12" description="initial heading [theta_f(0), Section 5]" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w0_1" valueReference="13" description="initial wheel speeds (adopted: the leader's w_l(0) from (47)) [q_dot(0), Section 5], component 1" causality="parameter" variability="fixed">
      
			
      <Real start="0.25" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w0_2" valueReference="14" description="initial wheel speeds (adopted: the leader's w_l(0) from (47)) [q_dot(0), Section 5], component 2" causality="parameter" variability="fixed">
      
			
      <Real start="1.5" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w0_3" valueReference="15" description="initial wheel speeds (adopted: the leader's w_l(0) from (47)) [q_dot(0), Section 5], component 3" causality="parameter" variability="fixed">
      
			
      <Real start="1.5" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w0_4" valueReference="16" description="initial wheel speeds (adopted: the leader's w_l(0) from (47)) [q_dot(0), Section 5], component 4" causality="parameter" variability="fixed">
      
			
      <Real start="0.25" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_kind" valueReference="17" description="disturbance profile [kind, Section 5]" causality="parameter" variability="fixed">
      
			
      <String start="paper"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_amplitude" valueReference="18" description="scale of the paper profile [amplitude, Section 5]" causality="parameter" variability="fixed">
      
			
      <Real start="1" unit="rad/s2" displayUnit="deg/s2" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_omega" valueReference="19" description="angular frequency of the profile [omega, Section 5]" causality="parameter" variability="fixed">
      
			
      <Real start="0.2" unit="rad/s" displayUnit="deg/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_amplitudes_1" valueReference="20" description="per-wheel amplitudes (sinusoid), component 1" causality="parameter" variability="fixed">
      
			
      <Real start="1" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_amplitudes_2" valueReference="21" description="per-wheel amplitudes (sinusoid), component 2" causality="parameter" variability="fixed">
      
			
      <Real start="1" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_amplitudes_3" valueReference="22" description="per-wheel amplitudes (sinusoid), component 3" causality="parameter" variability="fixed">
      
			
      <Real start="1" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_amplitudes_4" valueReference="23" description="per-wheel amplitudes (sinusoid), component 4" causality="parameter" variability="fixed">
      
			
      <Real start="1" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_phases_1" valueReference="24" description="per-wheel phases (sinusoid), component 1" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_phases_2" valueReference="25" description="per-wheel phases (sinusoid), component 2" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_phases_3" valueReference="26" description="per-wheel phases (sinusoid), component 3" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_phases_4" valueReference="27" description="per-wheel phases (sinusoid), component 4" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_offsets_1" valueReference="28" description="per-wheel constant offsets (sinusoid), component 1" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_offsets_2" valueReference="29" description="per-wheel constant offsets (sinusoid), component 2" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_offsets_3" valueReference="30" description="per-wheel constant offsets (sinusoid), component 3" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dist_offsets_4" valueReference="31" description="per-wheel constant offsets (sinusoid), component 4" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau1" valueReference="32" description="commanded wheel torque (the plant saturates it), Eqs. (42), (45), (46), wheel 1 (front-left)" causality="input" variability="continuous">
      
			
      <Real start="0" unit="N.m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau2" valueReference="33" description="commanded wheel torque (the plant saturates it), Eqs. (42), (45), (46), wheel 2 (front-right)" causality="input" variability="continuous">
      
			
      <Real start="0" unit="N.m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau3" valueReference="34" description="commanded wheel torque (the plant saturates it), Eqs. (42), (45), (46), wheel 3 (rear-left)" causality="input" variability="continuous">
      
			
      <Real start="0" unit="N.m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau4" valueReference="35" description="commanded wheel torque (the plant saturates it), Eqs. (42), (45), (46), wheel 4 (rear-right)" causality="input" variability="continuous">
      
			
      <Real start="0" unit="N.m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x" valueReference="36" description="x position in the world frame, Eq. (4)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="y" valueReference="37" description="y position in the world frame, Eq. (4)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="theta" valueReference="38" description="heading, Eq. (4)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="vx" valueReference="39" description="longitudinal body velocity, Eq. (1)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="vy" valueReference="40" description="lateral body velocity, Eq. (1)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="omega" valueReference="41" description="yaw rate, Eq. (1)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="deg/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w1" valueReference="42" description="wheel speed, wheel 1 (front-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w2" valueReference="43" description="wheel speed, wheel 2 (front-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w3" valueReference="44" description="wheel speed, wheel 3 (rear-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w4" valueReference="45" description="wheel speed, wheel 4 (rear-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="f1" valueReference="46" description="true total disturbance f_dis, Eq. (29), wheel 1 (front-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="f2" valueReference="47" description="true total disturbance f_dis, Eq. (29), wheel 2 (front-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="f3" valueReference="48" description="true total disturbance f_dis, Eq. (29), wheel 3 (rear-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="f4" valueReference="49" description="true total disturbance f_dis, Eq. (29), wheel 4 (rear-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau_sat1" valueReference="50" description="applied (saturated) torque over the last step, Eq. (30), wheel 1 (front-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="N.m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau_sat2" valueReference="51" description="applied (saturated) torque over the last step, Eq. (30), wheel 2 (front-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="N.m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau_sat3" valueReference="52" description="applied (saturated) torque over the last step, Eq. (30), wheel 3 (rear-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="N.m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="tau_sat4" valueReference="53" description="applied (saturated) torque over the last step, Eq. (30), wheel 4 (rear-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="N.m"/>
      
		
    </ScalarVariable>
    
	
  </ModelVariables>
  
	
  <ModelStructure>
    
		
    <Outputs>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies=""/>
      <Unknown index="39" dependencies=""/>
      <Unknown index="40" dependencies=""/>
      <Unknown index="41" dependencies=""/>
      <Unknown index="42" dependencies=""/>
      <Unknown index="43" dependencies=""/>
      <Unknown index="44" dependencies=""/>
      <Unknown index="45" dependencies=""/>
      <Unknown index="46" dependencies=""/>
      <Unknown index="47" dependencies=""/>
      <Unknown index="48" dependencies=""/>
      <Unknown index="49" dependencies=""/>
      <Unknown index="50" dependencies=""/>
      <Unknown index="51" dependencies=""/>
      <Unknown index="52" dependencies=""/>
      <Unknown index="53" dependencies=""/>
      <Unknown index="54" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="37"/>
      <Unknown index="38"/>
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
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="54"/>
    </InitialUnknowns>
  </ModelStructure>
  

</fmiModelDescription>

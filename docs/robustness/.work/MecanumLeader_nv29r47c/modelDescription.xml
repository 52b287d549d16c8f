<?xml version="1.0" ?>
<fmiModelDescription fmiVersion="2.0" modelName="MecanumLeader" guid="332fb6b2-faf5-11f1-a902-02fc00000001" generationTool="PythonFMU 0.7.0" generationDateAndTime="2026-12-18T15:10:45+00:00" variableNamingConvention="flat" description="Leader robot of Wang et al. 2021: wheel speeds (47) or a body-velocity profile; outputs pose, body velocity and wheel speeds. Any communication step: the pose (4) is integrated by method (euler / rk4) in substeps equal sub-steps" author="mwmr-fmi developers" license="MIT" version="0.1.0">
  
	
  <CoSimulation needsExecutionTool="true" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUstate="true" canSerializeFMUstate="true" modelIdentifier="MecanumLeader" canNotUseMemoryManagementFunctions="true"/>
  
	
  <UnitDefinitions>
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
    
		
    <ScalarVariable name="kind" valueReference="0" description="reference kind [kind, (47)]" causality="parameter" variability="fixed">
      
			
      <String start="paper"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="a" valueReference="1" description="mean wheel speed of (47) [a, (47)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.875" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="b" valueReference="2" description="wheel speed amplitude of (47) [b, (47)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.625" unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="omega_ref" valueReference="3" description="angular frequency of (47) [omega_ref, (47)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.1" unit="rad/s" displayUnit="deg/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="v0_1" valueReference="4" description="constant body velocity [v_l, (1)], component 1" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="v0_2" valueReference="5" description="constant body velocity [v_l, (1)], component 2" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="v0_3" valueReference="6" description="constant body velocity [v_l, (1)], component 3" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad/s" displayUnit="deg/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="v_amp_1" valueReference="7" description="body velocity amplitude, component 1" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="v_amp_2" valueReference="8" description="body velocity amplitude, component 2" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="v_amp_3" valueReference="9" description="body velocity amplitude, component 3" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad/s" displayUnit="deg/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="v_omega" valueReference="10" description="body velocity angular frequency" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad/s" displayUnit="deg/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="v_phase_1" valueReference="11" description="body velocity phases, component 1" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="v_phase_2" valueReference="12" description="body velocity phases, component 2" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="v_phase_3" valueReference="13" description="body velocity phases, component 3" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="method" valueReference="14" description="pose integrator" causality="parameter" variability="fixed">
      
			
      <String start="rk4"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="substeps" valueReference="15" description="integrator sub-steps per call" causality="parameter" variability="fixed">
      
			
      <Integer start="1" min="1" max="100000"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x0" valueReference="16" description="initial x position [x_l(0), Section 5]" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="y0" valueReference="17" description="initial y position [y_l(0), Section 5]" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="theta0" valueReference="18" description="initial heading [theta_l(0), Section 5]" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="R" valueReference="19" description="wheel radius [R, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.05" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="L" valueReference="20" description="longitudinal wheel distance to centre [L, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.8" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="l" valueReference="21" description="lateral wheel distance to centre [l, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.5" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x" valueReference="22" description="x position in the world frame, Eq. (4)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="y" valueReference="23" description="y position in the world frame, Eq. (4)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="theta" valueReference="24" description="heading, Eq. (4)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="vx" valueReference="25" description="longitudinal body velocity, Eq. (1)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="vy" valueReference="26" description="lateral body velocity, Eq. (1)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="omega" valueReference="27" description="yaw rate, Eq. (1)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="deg/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w1" valueReference="28" description="wheel speed, wheel 1 (front-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w2" valueReference="29" description="wheel speed, wheel 2 (front-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w3" valueReference="30" description="wheel speed, wheel 3 (rear-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w4" valueReference="31" description="wheel speed, wheel 4 (rear-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
	
  </ModelVariables>
  
	
  <ModelStructure>
    
		
    <Outputs>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
      <Unknown index="30" dependencies=""/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
    </InitialUnknowns>
  </ModelStructure>
  

</fmiModelDescription>

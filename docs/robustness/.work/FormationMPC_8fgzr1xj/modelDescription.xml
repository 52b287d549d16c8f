<?xml version="1.0" ?>
<fmiModelDescription fmiVersion="2.0" modelName="FormationMPC" guid="34a01564-faf5-11f1-a902-02fc00000001" generationTool="PythonFMU 0.7.0" generationDateAndTime="2026-12-18T15:10:48+00:00" variableNamingConvention="flat" description="Formation MPC of Wang et al. 2021 for one follower (the stacked problem (17) is separable): linear model (16)-(18), increments, bounds (20), QP (24) by osqp, the delayed projection network (25)-(28), cvxpy (the reference) or daqp (optional package) (parameter qp). Communication step: a fixed h with Ts / h a whole number (h = Ts, or h = Ts / r in a host that steps every FMU at one rate: it samples every Ts and holds its outputs in between); any other step is refused (fmi2Discard, with a message)" author="mwmr-fmi developers" license="MIT" version="0.1.0">
  
	
  <CoSimulation needsExecutionTool="true" canHandleVariableCommunicationStepSize="false" canInterpolateInputs="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUstate="true" canSerializeFMUstate="true" modelIdentifier="FormationMPC" canNotUseMemoryManagementFunctions="true"/>
  
	
  <UnitDefinitions>
    <Unit name="1"/>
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
  
	
  <DefaultExperiment startTime="0.0" stopTime="80.0" stepSize="0.1"/>
  <ModelVariables>
    
		
    <ScalarVariable name="Ts" valueReference="0" description="MPC sampling period [T_s, Table 1, (18)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.1" unit="s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="Np" valueReference="1" description="prediction horizon [N_p, (23)]" causality="parameter" variability="fixed">
      
			
      <Integer start="3" min="1" max="200"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="q" valueReference="2" description="state weight, Q = q I [Q, (23)]" causality="parameter" variability="fixed">
      
			
      <Real start="1200" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="p" valueReference="3" description="increment weight, P = p I [P, (23)]" causality="parameter" variability="fixed">
      
			
      <Real start="200" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="u_max_1" valueReference="4" description="|u_j| bound (adopted: Figs. 5-6) [u_max, (20)], component 1" causality="parameter" variability="fixed">
      
			
      <Real start="0.16" unit="m/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="u_max_2" valueReference="5" description="|u_j| bound (adopted: Figs. 5-6) [u_max, (20)], component 2" causality="parameter" variability="fixed">
      
			
      <Real start="0.16" unit="m/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="u_max_3" valueReference="6" description="|u_j| bound (adopted: Figs. 5-6) [u_max, (20)], component 3" causality="parameter" variability="fixed">
      
			
      <Real start="0.16" unit="rad/s" displayUnit="deg/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="du_max_1" valueReference="7" description="|du_j| bound per step (adopted: Figs. 5-6) [du_max, (20)], component 1" causality="parameter" variability="fixed">
      
			
      <Real start="0.02" unit="m/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="du_max_2" valueReference="8" description="|du_j| bound per step (adopted: Figs. 5-6) [du_max, (20)], component 2" causality="parameter" variability="fixed">
      
			
      <Real start="0.02" unit="m/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="du_max_3" valueReference="9" description="|du_j| bound per step (adopted: Figs. 5-6) [du_max, (20)], component 3" causality="parameter" variability="fixed">
      
			
      <Real start="0.02" unit="rad/s" displayUnit="deg/s" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x_min_1" valueReference="10" description="lower state bound (adopted: unbounded) [x_min, (20)], component 1" causality="parameter" variability="fixed">
      
			
      <Real start="-INF" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x_min_2" valueReference="11" description="lower state bound (adopted: unbounded) [x_min, (20)], component 2" causality="parameter" variability="fixed">
      
			
      <Real start="-INF" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x_min_3" valueReference="12" description="lower state bound (adopted: unbounded) [x_min, (20)], component 3" causality="parameter" variability="fixed">
      
			
      <Real start="-INF" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x_max_1" valueReference="13" description="upper state bound (adopted: unbounded) [x_max, (20)], component 1" causality="parameter" variability="fixed">
      
			
      <Real start="INF" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x_max_2" valueReference="14" description="upper state bound (adopted: unbounded) [x_max, (20)], component 2" causality="parameter" variability="fixed">
      
			
      <Real start="INF" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x_max_3" valueReference="15" description="upper state bound (adopted: unbounded) [x_max, (20)], component 3" causality="parameter" variability="fixed">
      
			
      <Real start="INF" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="offset_1" valueReference="16" description="desired formation offset (lx_d, ly_d, theta_e_d) (adopted: (0, 0.2, 0)) [x_d, (23)], component 1" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="offset_2" valueReference="17" description="desired formation offset (lx_d, ly_d, theta_e_d) (adopted: (0, 0.2, 0)) [x_d, (23)], component 2" causality="parameter" variability="fixed">
      
			
      <Real start="0.2" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="offset_3" valueReference="18" description="desired formation offset (lx_d, ly_d, theta_e_d) (adopted: (0, 0.2, 0)) [x_d, (23)], component 3" causality="parameter" variability="fixed">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="qp" valueReference="19" description="QP back end (the registry mwmr_blocks.qp.BACKENDS; daqp and cvxpy: optional packages) [qp, (24)]" causality="parameter" variability="fixed">
      
			
      <String start="osqp"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="wd_dot" valueReference="20" description="desired wheel acceleration: backward difference over Ts, or zero (adopted) [w_d_dot, (42)]" causality="parameter" variability="fixed">
      
			
      <String start="backward"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="wd_dot_first" valueReference="21" description="w_d_dot at the first sample: backward difference from w_d(-1) = J+ (v_l(t0) + u(-1)), u(-1) = 0 as the increment model (18) implies (adopted), or zero [w_d_dot(0), (18), (42); PAPER.md section 3]" causality="parameter" variability="fixed">
      
			
      <String start="backward"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="eps_abs" valueReference="22" description="OSQP absolute tolerance" causality="parameter" variability="fixed">
      
			
      <Real start="1e-10" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="eps_rel" valueReference="23" description="OSQP relative tolerance" causality="parameter" variability="fixed">
      
			
      <Real start="1e-10" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="max_iter" valueReference="24" description="OSQP iteration limit" causality="parameter" variability="fixed">
      
			
      <Integer start="20000" min="1"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="rho" valueReference="25" description="OSQP initial ADMM step, reset before every solve" causality="parameter" variability="fixed">
      
			
      <Real start="0.1" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dnn_step" valueReference="26" description="Euler step of the network in fictitious time (adopted; below 0.5) [dnn_step, (28)]" causality="parameter" variability="fixed">
      
			
      <Real start="0.4" unit="1" min="0.0" max="0.5"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dnn_delay" valueReference="27" description="delay epsilon in Euler steps of the network (adopted) [epsilon, (28)]" causality="parameter" variability="fixed">
      
			
      <Integer start="1" min="0" max="1000"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dnn_tol" valueReference="28" description="stop when |mu - P(mu - D(G mu + p))|_inf is below this (adopted) [dnn_tol, (25)]" causality="parameter" variability="fixed">
      
			
      <Real start="9.999999999999999e-12" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dnn_max_iter" valueReference="29" description="network iteration limit [dnn_max_iter, (28)]" causality="parameter" variability="fixed">
      
			
      <Integer start="200000" min="1"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="dnn_kappa_max" valueReference="30" description="upper bound of the multipliers (adopted) [kappa_max, (26)]" causality="parameter" variability="fixed">
      
			
      <Real start="100000000" unit="1" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="R" valueReference="31" description="wheel radius [R, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.05" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="L" valueReference="32" description="longitudinal wheel distance to centre [L, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.8" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="l" valueReference="33" description="lateral wheel distance to centre [l, Table 1]" causality="parameter" variability="fixed">
      
			
      <Real start="0.5" unit="m" min="0.0"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x_l" valueReference="34" description="leader x position" causality="input" variability="continuous">
      
			
      <Real start="0" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="y_l" valueReference="35" description="leader y position" causality="input" variability="continuous">
      
			
      <Real start="0" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="theta_l" valueReference="36" description="leader heading" causality="input" variability="continuous">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="vx_l" valueReference="37" description="leader longitudinal body velocity" causality="input" variability="continuous">
      
			
      <Real start="0" unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="vy_l" valueReference="38" description="leader lateral body velocity" causality="input" variability="continuous">
      
			
      <Real start="0" unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="omega_l" valueReference="39" description="leader yaw rate" causality="input" variability="continuous">
      
			
      <Real start="0" unit="rad/s" displayUnit="deg/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="x_f" valueReference="40" description="follower x position" causality="input" variability="continuous">
      
			
      <Real start="0" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="y_f" valueReference="41" description="follower y position" causality="input" variability="continuous">
      
			
      <Real start="0" unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="theta_f" valueReference="42" description="follower heading" causality="input" variability="continuous">
      
			
      <Real start="0" unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d1" valueReference="43" description="desired wheel speed w_d = J+ (v_l + u), wheel 1 (front-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d2" valueReference="44" description="desired wheel speed w_d = J+ (v_l + u), wheel 2 (front-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d3" valueReference="45" description="desired wheel speed w_d = J+ (v_l + u), wheel 3 (rear-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d4" valueReference="46" description="desired wheel speed w_d = J+ (v_l + u), wheel 4 (rear-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="rpm"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d_dot1" valueReference="47" description="desired wheel acceleration (backward difference over Ts), wheel 1 (front-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d_dot2" valueReference="48" description="desired wheel acceleration (backward difference over Ts), wheel 2 (front-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d_dot3" valueReference="49" description="desired wheel acceleration (backward difference over Ts), wheel 3 (rear-left)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="w_d_dot4" valueReference="50" description="desired wheel acceleration (backward difference over Ts), wheel 4 (rear-right)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s2" displayUnit="deg/s2"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="u1" valueReference="51" description="MPC input u = v_f - v_l, x component, Eq. (16)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="u2" valueReference="52" description="MPC input u = v_f - v_l, y component, Eq. (16)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="u3" valueReference="53" description="MPC input u = v_f - v_l, yaw component, Eq. (16)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="deg/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="du1" valueReference="54" description="MPC input increment du(k), x component, Eq. (18)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="du2" valueReference="55" description="MPC input increment du(k), y component, Eq. (18)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="du3" valueReference="56" description="MPC input increment du(k), yaw component, Eq. (18)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad/s" displayUnit="deg/s"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="lx" valueReference="57" description="formation state lx (follower x in the leader frame), Eq. (14)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="ly" valueReference="58" description="formation state ly (follower y in the leader frame), Eq. (14)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="m"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="theta_e" valueReference="59" description="formation heading error, Eq. (14)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="rad" displayUnit="deg"/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="qp_status" valueReference="60" description="QP status: 0 solved, 1 solved inaccurately (used), 2 failed (fallback du = 0)" causality="output" variability="discrete" initial="calculated">
      
			
      <Integer/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="qp_iterations" valueReference="61" description="QP solver iterations" causality="output" variability="discrete" initial="calculated">
      
			
      <Integer/>
      
		
    </ScalarVariable>
    
		
    <ScalarVariable name="qp_solve_time" valueReference="62" description="QP wall-clock solve time (not reproducible)" causality="output" variability="continuous" initial="calculated">
      
			
      <Real unit="s"/>
      
		
    </ScalarVariable>
    
	
  </ModelVariables>
  
	
  <ModelStructure>
    
		
    <Outputs>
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
      <Unknown index="55" dependencies=""/>
      <Unknown index="56" dependencies=""/>
      <Unknown index="57" dependencies=""/>
      <Unknown index="58" dependencies=""/>
      <Unknown index="59" dependencies=""/>
      <Unknown index="60" dependencies=""/>
      <Unknown index="61" dependencies=""/>
      <Unknown index="62" dependencies=""/>
      <Unknown index="63" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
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
      <Unknown index="55"/>
      <Unknown index="56"/>
      <Unknown index="57"/>
      <Unknown index="58"/>
      <Unknown index="59"/>
      <Unknown index="60"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
    </InitialUnknowns>
  </ModelStructure>
  

</fmiModelDescription>

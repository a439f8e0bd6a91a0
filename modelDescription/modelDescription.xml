<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ies" guid="{68ec6178-de3b-8bec-8982-d5116730e664}" description="Grid-connected integrated energy system plant (PV, SOFC, microturbine + absorption chiller, electric chiller, battery, cold water storage, building): 23 states, after Wu, Yin, Pan, Liu (distributed economic MPC of integrated energy systems)" generationTool="ies xtask fmu (fmu-plant 0.1.0)" version="0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="ies" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true" completedIntegratorStepNotNeeded="true"/>
  <CoSimulation modelIdentifier="ies" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"/>
  <UnitDefinitions>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="A.h">
      <BaseUnit s="1" A="1" factor="3600"/>
    </Unit>
    <Unit name="A/s">
      <BaseUnit s="-1" A="1"/>
    </Unit>
    <Unit name="K">
      <BaseUnit K="1"/>
    </Unit>
    <Unit name="K/s">
      <BaseUnit s="-1" K="1"/>
    </Unit>
    <Unit name="Ohm">
      <BaseUnit kg="1" m="2" s="-3" A="-2"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="V/s">
      <BaseUnit kg="1" m="2" s="-4" A="-1"/>
    </Unit>
    <Unit name="W/m2">
      <BaseUnit kg="1" s="-3"/>
    </Unit>
    <Unit name="atm">
      <BaseUnit kg="1" m="-1" s="-2" factor="101325"/>
    </Unit>
    <Unit name="atm/s">
      <BaseUnit kg="1" m="-1" s="-3" factor="101325"/>
    </Unit>
    <Unit name="degC">
      <BaseUnit K="1" offset="273.15"/>
    </Unit>
    <Unit name="kJ">
      <BaseUnit kg="1" m="2" s="-2" factor="1000"/>
    </Unit>
    <Unit name="kJ/K">
      <BaseUnit kg="1" m="2" s="-2" K="-1" factor="1000"/>
    </Unit>
    <Unit name="kJ/kg">
      <BaseUnit m="2" s="-2" factor="1000"/>
    </Unit>
    <Unit name="kW">
      <BaseUnit kg="1" m="2" s="-3" factor="1000"/>
    </Unit>
    <Unit name="kW/K">
      <BaseUnit kg="1" m="2" s="-3" K="-1" factor="1000"/>
    </Unit>
    <Unit name="kW/s">
      <BaseUnit kg="1" m="2" s="-4" factor="1000"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg/s">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m3">
      <BaseUnit m="3"/>
    </Unit>
    <Unit name="mol/s">
      <BaseUnit s="-1" mol="1"/>
    </Unit>
    <Unit name="mol/s2">
      <BaseUnit s="-2" mol="1"/>
    </Unit>
    <Unit name="rpm">
      <BaseUnit s="-1" rad="1" factor="0.10471975511965977"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Calls and events (only with debug logging on)"/>
    <Category name="logStatusWarning" description="Clamped inputs and other warnings"/>
    <Category name="logStatusError" description="Rejected calls and values, integration failures"/>
    <Category name="logStatusDiscard" description="Steps that could not be completed"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="86400" tolerance="1e-9" stepSize="5"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="G_ff" valueReference="0" description="Flow rate of feed natural gas in FC (operating range [0.00075, 0.0018])" causality="input" variability="continuous">
      <Real unit="kg/s" min="0" max="0.0018" start="0.001508589574"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="G_fm" valueReference="1" description="Flow rate of feed natural gas in MT (operating range [0.002857, 0.006857])" causality="input" variability="continuous">
      <Real unit="kg/s" min="0" max="0.006857" start="0.005714285714285713"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="G_ab" valueReference="2" description="Chilled water flow rate in AB (operating range [1.79, 4.31])" causality="input" variability="continuous">
      <Real unit="kg/s" min="0" max="4.31" start="3.5885167464114835"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="N_ec" valueReference="3" description="Compressor speed in EC (operating range [1450, 3600])" causality="input" variability="continuous">
      <Real unit="rpm" min="0" max="3600" start="2900"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="G_ec" valueReference="4" description="Chilled water flow rate in EC (operating range [1.2, 2.87])" causality="input" variability="continuous">
      <Real unit="kg/s" min="0" max="2.87" start="2.3923444976076556"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="G_stu" valueReference="5" description="Absolute value of the water flow rate in CS (operating range [0, 1])" causality="input" variability="continuous">
      <Real unit="kg/s" min="0" max="1" start="0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="P_bar" valueReference="6" description="Reference signal of output power in BA (positive discharges) (operating range [-40, 40])" causality="input" variability="continuous">
      <Real unit="kW" min="-40" max="40" start="0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="t_a" valueReference="7" description="Ambient temperature (disturbance; outside the physical range: fmi2Error)" causality="input" variability="continuous">
      <Real unit="degC" min="-70" max="60" start="30"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="S_ra" valueReference="8" description="Solar radiation (disturbance; outside the physical range: fmi2Error)" causality="input" variability="continuous">
      <Real unit="W/m2" min="0" max="1500" start="995.2"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="P_d" valueReference="9" description="Electric loads in microgrid (disturbance; outside the physical range: fmi2Error)" causality="input" variability="continuous">
      <Real unit="kW" min="0" max="2000" start="57.5"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="Q_o" valueReference="10" description="Other cooling loads (disturbance; outside the physical range: fmi2Error)" causality="input" variability="continuous">
      <Real unit="kW" min="0" max="2000" start="65"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="z_fc" valueReference="11" description="FC switched on (1) or off (0)" causality="input" variability="discrete">
      <Integer min="0" max="1" start="1"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="z_ma" valueReference="12" description="MT and AB switched on (1) or off (0)" causality="input" variability="discrete">
      <Integer min="0" max="1" start="1"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="z_ec" valueReference="13" description="EC switched on (1) or off (0)" causality="input" variability="discrete">
      <Integer min="0" max="1" start="1"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="z_st" valueReference="14" description="CS discharging (1) or charging (0)" causality="input" variability="discrete">
      <Integer min="0" max="1" start="1"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="I_f" valueReference="100" description="State x1: Inside current in FC" causality="output" variability="continuous" initial="exact">
      <Real unit="A" min="0" max="800" start="300.4656121987454"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="G_H2" valueReference="101" description="State x2: Molar flow rate of hydrogen in FC" causality="output" variability="continuous" initial="exact">
      <Real unit="mol/s" min="0" max="1" start="0.28210239493860245"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="p_O2" valueReference="102" description="State x3: Partial pressure of oxygen in FC" causality="output" variability="continuous" initial="exact">
      <Real unit="atm" min="0" max="10" start="0.1251543546340698"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="p_H2O" valueReference="103" description="State x4: Partial pressure of vapor in FC" causality="output" variability="continuous" initial="exact">
      <Real unit="atm" min="0" max="10" start="2.1277954824596716"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="p_H2" valueReference="104" description="State x5: Partial pressure of hydrogen in FC" causality="output" variability="continuous" initial="exact">
      <Real unit="atm" min="0" max="10" start="0.12516444014468664"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="P_mtf" valueReference="105" description="State x6: Electrical power increment due to fuel flow rate change in MT" causality="output" variability="continuous" initial="exact">
      <Real unit="kW" min="-200" max="200" start="0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="t_abf" valueReference="106" description="State x7: Chilled water temperature increment due to MT exhaust variation in AB" causality="output" variability="continuous" initial="exact">
      <Real unit="K" min="-50" max="50" start="1.8711587108124726e-31"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="t_abw" valueReference="107" description="State x8: Chilled water temperature increment due to return flow rate change in AB" causality="output" variability="continuous" initial="exact">
      <Real unit="K" min="-50" max="50" start="0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="t_abt" valueReference="108" description="State x9: Chilled water temperature increment due to return temperature change in AB" causality="output" variability="continuous" initial="exact">
      <Real unit="K" min="-50" max="50" start="-2.610393183824442e-10"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="t_c" valueReference="109" description="State x10: Condensing temperature in EC" causality="output" variability="continuous" initial="exact">
      <Real unit="degC" min="-60" max="150" start="37.086679426464"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="t_cs" valueReference="110" description="State x11: Condenser shell temperature in EC" causality="output" variability="continuous" initial="exact">
      <Real unit="degC" min="-60" max="150" start="35.00001275961281"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="t_cwm" valueReference="111" description="State x12: Mean temperature of cooling water in EC" causality="output" variability="continuous" initial="exact">
      <Real unit="degC" min="-60" max="150" start="32.49601275939138"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="t_e" valueReference="112" description="State x13: Evaporating temperature in EC (operating range [0.5, inf])" causality="output" variability="continuous" initial="exact">
      <Real unit="degC" min="-60" max="150" start="3.66666666589975"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="t_es" valueReference="113" description="State x14: Evaporator shell temperature in EC" causality="output" variability="continuous" initial="exact">
      <Real unit="degC" min="-60" max="150" start="6.166666666031936"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="t_ewm" valueReference="114" description="State x15: Mean temperature of chilled water in EC" causality="output" variability="continuous" initial="exact">
      <Real unit="degC" min="-60" max="150" start="9.499999999541515"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="v_cap" valueReference="115" description="State x16: Capacitor voltage in BA (RC branch, per cell)" causality="output" variability="continuous" initial="exact">
      <Real unit="V" min="-1" max="1" start="0"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="C_soc" valueReference="116" description="State x17: Capacity state in BA (state of charge) (operating range [0.2, 0.9])" causality="output" variability="continuous" initial="exact">
      <Real min="0" max="1" start="0.5"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="I_ba" valueReference="117" description="State x18: Through current in BA (positive when discharging)" causality="output" variability="continuous" initial="exact">
      <Real unit="A" min="-2000" max="2000" start="0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="C_sot" valueReference="118" description="State x19: Capacity state in CS (fraction of water in the cold tank) (operating range [0.1, 0.9])" causality="output" variability="continuous" initial="exact">
      <Real min="0" max="1" start="0.5"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="C_stc" valueReference="119" description="State x20: Heat capacity (enthalpy above 0 degC) of water in cold tank in CS" causality="output" variability="continuous" initial="exact">
      <Real unit="kJ" min="-4514400" max="11286000" start="263340"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="C_sth" valueReference="120" description="State x21: Heat capacity (enthalpy above 0 degC) of water in hot tank in CS" causality="output" variability="continuous" initial="exact">
      <Real unit="kJ" min="-4514400" max="11286000" start="451440"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="t_re" valueReference="121" description="State x22: Return water temperature in fan coil unit" causality="output" variability="continuous" initial="exact">
      <Real unit="degC" min="-60" max="150" start="11.999999999673701"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="t_br" valueReference="122" description="State x23: Building temperature (operating range [22, 26]) (also the controlled output y2)" causality="output" variability="continuous" initial="exact">
      <Real unit="degC" min="-60" max="150" start="23.99999999983352"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="P_sl" valueReference="200" description="Output y1: Electricity delivered to the utility grid (paper eq. 14)" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="-2500" max="500"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="P_pv" valueReference="300" description="PV array power at the maximum power point (paper eq. 1)" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="0" max="122.4"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="P_fc" valueReference="301" description="FC electrical power (paper eq. 2)" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="0" max="197.12"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="V_fc" valueReference="302" description="FC stack voltage" causality="output" variability="continuous" initial="calculated">
      <Real unit="V" min="0" max="246.4"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="P_mt" valueReference="303" description="MT electrical power (paper eq. 3)" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="-20" max="100"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="P_ba" valueReference="304" description="Battery power, positive when discharging (paper eq. 5)" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="-80" max="80"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="V_ba" valueReference="305" description="Battery bank voltage" causality="output" variability="continuous" initial="calculated">
      <Real unit="V" min="100" max="600"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="P_cp" valueReference="306" description="EC compressor power (paper eq. 6)" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="0" max="100.8"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="P_pmp" valueReference="307" description="Pump power (paper eq. 13)" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="0" max="20"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="Q_ab" valueReference="308" description="AB cooling power" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="-3800" max="3800"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="Q_ec" valueReference="309" description="EC cooling power" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="-5100" max="5100"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="Q_st" valueReference="310" description="CS cooling power, positive when discharging" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="-900" max="900"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="Q_sl" valueReference="311" description="Cooling power supplied to the building" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="-7200" max="7200"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="t_ab" valueReference="312" description="AB chilled water supply temperature (paper eq. 4)" causality="output" variability="continuous" initial="calculated">
      <Real unit="degC" min="-60" max="150"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="t_ec" valueReference="313" description="EC chilled water supply temperature (paper eq. 7)" causality="output" variability="continuous" initial="calculated">
      <Real unit="degC" min="-60" max="150"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="t_sl" valueReference="314" description="Supply water temperature to the building (paper eq. 9)" causality="output" variability="continuous" initial="calculated">
      <Real unit="degC" min="-60" max="150"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="t_cp" valueReference="315" description="Water temperature in the pipe to the cold tank" causality="output" variability="continuous" initial="calculated">
      <Real unit="degC" min="-60" max="150"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="t_hp" valueReference="316" description="Water temperature in the pipe to the hot tank" causality="output" variability="continuous" initial="calculated">
      <Real unit="degC" min="-60" max="150"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="t_rec" valueReference="317" description="Return water temperature on the chillers side (paper eq. 10)" causality="output" variability="continuous" initial="calculated">
      <Real unit="degC" min="-60" max="150"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="t_slc" valueReference="318" description="Chilled water temperature supplied by the chillers (paper eq. 11)" causality="output" variability="continuous" initial="calculated">
      <Real unit="degC" min="-60" max="150"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="t_stc" valueReference="319" description="Cold tank temperature" causality="output" variability="continuous" initial="calculated">
      <Real unit="degC" min="-60" max="150"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="t_sth" valueReference="320" description="Hot tank temperature" causality="output" variability="continuous" initial="calculated">
      <Real unit="degC" min="-60" max="150"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="G_st" valueReference="321" description="Signed CS flow, positive when discharging (after plant guards)" causality="output" variability="continuous" initial="calculated">
      <Real unit="kg/s" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="G_sl" valueReference="322" description="Supply water flow to the building" causality="output" variability="continuous" initial="calculated">
      <Real unit="kg/s" min="0" max="8.18"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="G_all" valueReference="323" description="Circulated water flow (paper eq. 12)" causality="output" variability="continuous" initial="calculated">
      <Real unit="kg/s" min="0" max="8.18"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="G_r" valueReference="324" description="EC refrigerant mass flow" causality="output" variability="continuous" initial="calculated">
      <Real unit="kg/s" min="0" max="1.4"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="eta_cp" valueReference="325" description="EC overall compressor efficiency" causality="output" variability="continuous" initial="calculated">
      <Real min="0" max="1"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="U_fc" valueReference="326" description="FC fuel utilization 2 K_r I_f / G_H2" causality="output" variability="continuous" initial="calculated">
      <Real min="0" max="2"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="P_bar_eff" valueReference="327" description="Battery power reference applied after the plant guard" causality="output" variability="continuous" initial="calculated">
      <Real unit="kW" min="-40" max="40"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="der(I_f)" valueReference="400" description="Time derivative of I_f (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="A/s" derivative="16"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="der(G_H2)" valueReference="401" description="Time derivative of G_H2 (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="mol/s2" derivative="17"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="der(p_O2)" valueReference="402" description="Time derivative of p_O2 (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="atm/s" derivative="18"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="der(p_H2O)" valueReference="403" description="Time derivative of p_H2O (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="atm/s" derivative="19"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="der(p_H2)" valueReference="404" description="Time derivative of p_H2 (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="atm/s" derivative="20"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="der(P_mtf)" valueReference="405" description="Time derivative of P_mtf (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="kW/s" derivative="21"/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="der(t_abf)" valueReference="406" description="Time derivative of t_abf (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="22"/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="der(t_abw)" valueReference="407" description="Time derivative of t_abw (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="23"/>
    </ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable name="der(t_abt)" valueReference="408" description="Time derivative of t_abt (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="24"/>
    </ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable name="der(t_c)" valueReference="409" description="Time derivative of t_c (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="25"/>
    </ScalarVariable>
    <!-- index 78 -->
    <ScalarVariable name="der(t_cs)" valueReference="410" description="Time derivative of t_cs (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="26"/>
    </ScalarVariable>
    <!-- index 79 -->
    <ScalarVariable name="der(t_cwm)" valueReference="411" description="Time derivative of t_cwm (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="27"/>
    </ScalarVariable>
    <!-- index 80 -->
    <ScalarVariable name="der(t_e)" valueReference="412" description="Time derivative of t_e (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="28"/>
    </ScalarVariable>
    <!-- index 81 -->
    <ScalarVariable name="der(t_es)" valueReference="413" description="Time derivative of t_es (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="29"/>
    </ScalarVariable>
    <!-- index 82 -->
    <ScalarVariable name="der(t_ewm)" valueReference="414" description="Time derivative of t_ewm (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="30"/>
    </ScalarVariable>
    <!-- index 83 -->
    <ScalarVariable name="der(v_cap)" valueReference="415" description="Time derivative of v_cap (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="V/s" derivative="31"/>
    </ScalarVariable>
    <!-- index 84 -->
    <ScalarVariable name="der(C_soc)" valueReference="416" description="Time derivative of C_soc (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="1/s" derivative="32"/>
    </ScalarVariable>
    <!-- index 85 -->
    <ScalarVariable name="der(I_ba)" valueReference="417" description="Time derivative of I_ba (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="A/s" derivative="33"/>
    </ScalarVariable>
    <!-- index 86 -->
    <ScalarVariable name="der(C_sot)" valueReference="418" description="Time derivative of C_sot (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="1/s" derivative="34"/>
    </ScalarVariable>
    <!-- index 87 -->
    <ScalarVariable name="der(C_stc)" valueReference="419" description="Time derivative of C_stc (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="kW" derivative="35"/>
    </ScalarVariable>
    <!-- index 88 -->
    <ScalarVariable name="der(C_sth)" valueReference="420" description="Time derivative of C_sth (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="kW" derivative="36"/>
    </ScalarVariable>
    <!-- index 89 -->
    <ScalarVariable name="der(t_re)" valueReference="421" description="Time derivative of t_re (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="37"/>
    </ScalarVariable>
    <!-- index 90 -->
    <ScalarVariable name="der(t_br)" valueReference="422" description="Time derivative of t_br (paper eq. 1a)" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="38"/>
    </ScalarVariable>
    <!-- index 91 -->
    <ScalarVariable name="N0" valueReference="500" description="Number of SOFC cells in the stack (a whole number &gt;= 1)" causality="parameter" variability="fixed" initial="exact">
      <Real min="1" start="154"/>
    </ScalarVariable>
    <!-- index 92 -->
    <ScalarVariable name="T_fc" valueReference="501" description="SOFC stack temperature (in [773.15, 1373.15])" causality="parameter" variability="fixed" initial="exact">
      <Real unit="K" min="773.15" max="1373.15" start="1273"/>
    </ScalarVariable>
    <!-- index 93 -->
    <ScalarVariable name="E0" valueReference="502" description="SOFC ideal standard potential per cell (in (0, 1.229])" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" min="0" max="1.229" start="1.18"/>
    </ScalarVariable>
    <!-- index 94 -->
    <ScalarVariable name="U_opt" valueReference="503" description="SOFC optimal fuel utilization (in (0, 1])" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" max="1" start="0.85"/>
    </ScalarVariable>
    <!-- index 95 -->
    <ScalarVariable name="P_mt0" valueReference="504" description="MT design electrical power (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kW" min="0" start="80"/>
    </ScalarVariable>
    <!-- index 96 -->
    <ScalarVariable name="K_mt" valueReference="505" description="MT incremental power gain per fuel flow (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kJ/kg" min="0" start="17500"/>
    </ScalarVariable>
    <!-- index 97 -->
    <ScalarVariable name="T_mt" valueReference="506" description="MT power time constant (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="20"/>
    </ScalarVariable>
    <!-- index 98 -->
    <ScalarVariable name="V_d" valueReference="507" description="EC compressor displacement per revolution (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m3" min="0" start="0.0004651369476"/>
    </ScalarVariable>
    <!-- index 99 -->
    <ScalarVariable name="eta_cp0" valueReference="508" description="EC design compressor efficiency (in (0, 1])" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" max="1" start="0.5730996803"/>
    </ScalarVariable>
    <!-- index 100 -->
    <ScalarVariable name="UA_ew" valueReference="509" description="EC evaporator water-to-shell conductance (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kW/K" min="0" start="15"/>
    </ScalarVariable>
    <!-- index 101 -->
    <ScalarVariable name="UA_cw" valueReference="510" description="EC condenser shell-to-water conductance (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kW/K" min="0" start="25"/>
    </ScalarVariable>
    <!-- index 102 -->
    <ScalarVariable name="n_sb" valueReference="511" description="Battery cells in series (a whole number &gt;= 1)" causality="parameter" variability="fixed" initial="exact">
      <Real min="1" start="100"/>
    </ScalarVariable>
    <!-- index 103 -->
    <ScalarVariable name="n_pb" valueReference="512" description="Battery strings in parallel (a whole number &gt;= 1)" causality="parameter" variability="fixed" initial="exact">
      <Real min="1" start="4"/>
    </ScalarVariable>
    <!-- index 104 -->
    <ScalarVariable name="Q_cell" valueReference="513" description="Battery cell capacity (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A.h" min="0" start="108.5662146"/>
    </ScalarVariable>
    <!-- index 105 -->
    <ScalarVariable name="R_0b" valueReference="514" description="Battery cell series resistance (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Ohm" min="0" start="0.0012"/>
    </ScalarVariable>
    <!-- index 106 -->
    <ScalarVariable name="M_st" valueReference="515" description="Total water in the cold storage (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0" start="18000"/>
    </ScalarVariable>
    <!-- index 107 -->
    <ScalarVariable name="G_stu_max" valueReference="516" description="Maximum cold-storage flow (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg/s" min="0" start="1"/>
    </ScalarVariable>
    <!-- index 108 -->
    <ScalarVariable name="UA_fc" valueReference="517" description="Fan-coil conductance (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kW/K" min="0" start="10.416666666666666"/>
    </ScalarVariable>
    <!-- index 109 -->
    <ScalarVariable name="C_fc" valueReference="518" description="Fan-coil heat capacity (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kJ/K" min="0" start="908.3333334"/>
    </ScalarVariable>
    <!-- index 110 -->
    <ScalarVariable name="U_br" valueReference="519" description="Building envelope conductance (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kW/K" min="0" start="10"/>
    </ScalarVariable>
    <!-- index 111 -->
    <ScalarVariable name="C_br" valueReference="520" description="Building heat capacity (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kJ/K" min="0" start="126520"/>
    </ScalarVariable>
    <!-- index 112 -->
    <ScalarVariable name="n_sp" valueReference="521" description="PV modules in series per string (a whole number &gt;= 1)" causality="parameter" variability="fixed" initial="exact">
      <Real min="1" start="17"/>
    </ScalarVariable>
    <!-- index 113 -->
    <ScalarVariable name="n_pp" valueReference="522" description="PV strings in parallel (a whole number &gt;= 1)" causality="parameter" variability="fixed" initial="exact">
      <Real min="1" start="16"/>
    </ScalarVariable>
    <!-- index 114 -->
    <ScalarVariable name="H_0" valueReference="523" description="Pump shut-off head (finite and positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="210"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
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
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies=""/>
      <Unknown index="39" dependencies="3 4 5 6 8 9 10 12 13 14 16 18 19 20 21 25 28 31 32 33"/>
      <Unknown index="40" dependencies="8 9"/>
      <Unknown index="41" dependencies="12 16 18 19 20"/>
      <Unknown index="42" dependencies="12 16 18 19 20"/>
      <Unknown index="43" dependencies="13 21"/>
      <Unknown index="44" dependencies="31 32 33"/>
      <Unknown index="45" dependencies="31 32 33"/>
      <Unknown index="46" dependencies="4 14 25 28"/>
      <Unknown index="47" dependencies="3 5 6"/>
      <Unknown index="48" dependencies="3 5 6 15 22 23 24 34 36 37"/>
      <Unknown index="49" dependencies="3 5 6 15 30 34 36 37"/>
      <Unknown index="50" dependencies="3 5 6 15 22 23 24 30 34 35 36 37"/>
      <Unknown index="51" dependencies="3 5 6 15 22 23 24 30 34 35 36 37"/>
      <Unknown index="52" dependencies="22 23 24"/>
      <Unknown index="53" dependencies="3 5 6 15 30 34 36 37"/>
      <Unknown index="54" dependencies="3 5 6 15 22 23 24 30 34 35 36 37"/>
      <Unknown index="55" dependencies="3 5 6 15 22 23 24 30 34 35 36 37"/>
      <Unknown index="56" dependencies="15 34 36 37"/>
      <Unknown index="57" dependencies="3 5 6 15 34 36 37"/>
      <Unknown index="58" dependencies="3 5 6 15 22 23 24 30 34 36 37"/>
      <Unknown index="59" dependencies="34 35"/>
      <Unknown index="60" dependencies="34 36"/>
      <Unknown index="61" dependencies="6 15"/>
      <Unknown index="62" dependencies="3 5 6 15"/>
      <Unknown index="63" dependencies="3 5 6"/>
      <Unknown index="64" dependencies="4 14 25 28"/>
      <Unknown index="65" dependencies="25 28"/>
      <Unknown index="66" dependencies="16 17"/>
      <Unknown index="67" dependencies="7"/>
    </Outputs>
    <Derivatives>
      <Unknown index="68" dependencies="16 17"/>
      <Unknown index="69" dependencies="1 17"/>
      <Unknown index="70" dependencies="16 17 18"/>
      <Unknown index="71" dependencies="16 19"/>
      <Unknown index="72" dependencies="16 17 20"/>
      <Unknown index="73" dependencies="2 21"/>
      <Unknown index="74" dependencies="21 22"/>
      <Unknown index="75" dependencies="3 23"/>
      <Unknown index="76" dependencies="3 5 6 15 24 34 36 37"/>
      <Unknown index="77" dependencies="4 14 25 26 28"/>
      <Unknown index="78" dependencies="25 26 27"/>
      <Unknown index="79" dependencies="26 27"/>
      <Unknown index="80" dependencies="4 14 25 28 29"/>
      <Unknown index="81" dependencies="28 29 30"/>
      <Unknown index="82" dependencies="3 5 6 15 29 30 34 36 37"/>
      <Unknown index="83" dependencies="31 33"/>
      <Unknown index="84" dependencies="33"/>
      <Unknown index="85" dependencies="7 31 32 33"/>
      <Unknown index="86" dependencies="6 15"/>
      <Unknown index="87" dependencies="3 5 6 15 22 23 24 30 34 35 36 37"/>
      <Unknown index="88" dependencies="6 15 34 36 37"/>
      <Unknown index="89" dependencies="3 5 6 15 22 23 24 30 34 35 36 37 38"/>
      <Unknown index="90" dependencies="3 5 6 8 11 15 22 23 24 30 34 35 36 37 38"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="39" dependencies="3 4 5 6 8 9 10 12 13 14 16 18 19 20 21 25 28 31 32 33 91 92 93 95 98 99 102 103 105 112 113 114"/>
      <Unknown index="40" dependencies="8 9 112 113"/>
      <Unknown index="41" dependencies="12 16 18 19 20 91 92 93"/>
      <Unknown index="42" dependencies="12 16 18 19 20 91 92 93"/>
      <Unknown index="43" dependencies="13 21 95"/>
      <Unknown index="44" dependencies="31 32 33 102 103 105"/>
      <Unknown index="45" dependencies="31 32 33 102 103 105"/>
      <Unknown index="46" dependencies="4 14 25 28 98 99"/>
      <Unknown index="47" dependencies="3 5 6 114"/>
      <Unknown index="48" dependencies="3 5 6 15 22 23 24 34 36 37 106"/>
      <Unknown index="49" dependencies="3 5 6 15 30 34 36 37 106"/>
      <Unknown index="50" dependencies="3 5 6 15 22 23 24 30 34 35 36 37 106"/>
      <Unknown index="51" dependencies="3 5 6 15 22 23 24 30 34 35 36 37 106"/>
      <Unknown index="52" dependencies="22 23 24"/>
      <Unknown index="53" dependencies="3 5 6 15 30 34 36 37 106"/>
      <Unknown index="54" dependencies="3 5 6 15 22 23 24 30 34 35 36 37 106"/>
      <Unknown index="55" dependencies="3 5 6 15 22 23 24 30 34 35 36 37 106"/>
      <Unknown index="56" dependencies="15 34 36 37 106"/>
      <Unknown index="57" dependencies="3 5 6 15 34 36 37 106"/>
      <Unknown index="58" dependencies="3 5 6 15 22 23 24 30 34 36 37 106"/>
      <Unknown index="59" dependencies="34 35 106"/>
      <Unknown index="60" dependencies="34 36 106"/>
      <Unknown index="61" dependencies="6 15"/>
      <Unknown index="62" dependencies="3 5 6 15"/>
      <Unknown index="63" dependencies="3 5 6"/>
      <Unknown index="64" dependencies="4 14 25 28 98"/>
      <Unknown index="65" dependencies="25 28 99"/>
      <Unknown index="66" dependencies="16 17 91"/>
      <Unknown index="67" dependencies="7"/>
      <Unknown index="68" dependencies="16 17 91 94"/>
      <Unknown index="69" dependencies="1 17"/>
      <Unknown index="70" dependencies="16 17 18 91"/>
      <Unknown index="71" dependencies="16 19 91"/>
      <Unknown index="72" dependencies="16 17 20 91"/>
      <Unknown index="73" dependencies="2 21 97"/>
      <Unknown index="74" dependencies="21 22"/>
      <Unknown index="75" dependencies="3 23"/>
      <Unknown index="76" dependencies="3 5 6 15 24 34 36 37 106"/>
      <Unknown index="77" dependencies="4 14 25 26 28 98 99"/>
      <Unknown index="78" dependencies="25 26 27 101"/>
      <Unknown index="79" dependencies="26 27 101"/>
      <Unknown index="80" dependencies="4 14 25 28 29 98"/>
      <Unknown index="81" dependencies="28 29 30 100"/>
      <Unknown index="82" dependencies="3 5 6 15 29 30 34 36 37 100 106"/>
      <Unknown index="83" dependencies="31 33 103"/>
      <Unknown index="84" dependencies="33 103 104"/>
      <Unknown index="85" dependencies="7 31 32 33 102 103 105"/>
      <Unknown index="86" dependencies="6 15 106"/>
      <Unknown index="87" dependencies="3 5 6 15 22 23 24 30 34 35 36 37 106"/>
      <Unknown index="88" dependencies="6 15 34 36 37 106"/>
      <Unknown index="89" dependencies="3 5 6 15 22 23 24 30 34 35 36 37 38 106 108 109"/>
      <Unknown index="90" dependencies="3 5 6 8 11 15 22 23 24 30 34 35 36 37 38 106 110 111"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

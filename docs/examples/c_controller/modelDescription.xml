<?xml version="1.0" encoding="UTF-8"?>
<!-- The C template's variables: value references 0..114 as in PDControllerC.c (parameters, inputs, outputs). -->
<fmiModelDescription fmiVersion="2.0" modelName="PDControllerC" guid="{5b1d2c0e-8f3a-4c47-9d61-0a7e2f4b9c13}"
  description="plain PD on the base pose, thruster pairs for force, wheels 1-3 for torque; arms held (satfmu template)"
  generationTool="satfmu docs/examples/c_controller" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="PDControllerC" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="1/s2"><BaseUnit s="-2"/></Unit>
    <Unit name="1"/>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="60.0" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="gain.pos.kp_bar" valueReference="0" causality="parameter" variability="fixed" initial="exact" description="normalised position stiffness: Kp = base.mass * kp_bar">
      <Real unit="1/s2" start="1.69"/>
    </ScalarVariable>
    <ScalarVariable name="gain.pos.kd_bar" valueReference="1" causality="parameter" variability="fixed" initial="exact" description="normalised position damping: Kd = base.mass * kd_bar">
      <Real unit="1/s" start="2.6"/>
    </ScalarVariable>
    <ScalarVariable name="gain.att.kp_bar" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="normalised attitude stiffness: Kp = kp_bar * base.J">
      <Real unit="1/s2" start="0.64"/>
    </ScalarVariable>
    <ScalarVariable name="gain.att.kd_bar" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="normalised attitude damping: Kd = kd_bar * base.J">
      <Real unit="1/s" start="4.8"/>
    </ScalarVariable>
    <ScalarVariable name="base_des.r[1]" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="desired base CoM position (inertial)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base_des.r[2]" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="desired base CoM position (inertial)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base_des.r[3]" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="desired base CoM position (inertial)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base_des.euler[1]" valueReference="7" causality="parameter" variability="fixed" initial="exact" description="desired base attitude, X-Y-Z Euler angles">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base_des.euler[2]" valueReference="8" causality="parameter" variability="fixed" initial="exact" description="desired base attitude, X-Y-Z Euler angles">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base_des.euler[3]" valueReference="9" causality="parameter" variability="fixed" initial="exact" description="desired base attitude, X-Y-Z Euler angles">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.mass" valueReference="10" causality="parameter" variability="fixed" initial="exact" description="base mass the gains are scaled with">
      <Real unit="kg" start="2000.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.J[1]" valueReference="11" causality="parameter" variability="fixed" initial="exact" description="base principal inertia the gains are scaled with (base axes)">
      <Real unit="kg.m2" start="1210.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.J[2]" valueReference="12" causality="parameter" variability="fixed" initial="exact" description="base principal inertia the gains are scaled with (base axes)">
      <Real unit="kg.m2" start="1190.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.J[3]" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="base principal inertia the gains are scaled with (base axes)">
      <Real unit="kg.m2" start="1080.0"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.Fmax" valueReference="14" causality="parameter" variability="fixed" initial="exact" description="largest thrust of one thruster">
      <Real unit="N" start="5.0"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q0[1]" valueReference="15" causality="parameter" variability="fixed" initial="exact" description="Arm-a joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="0.039167230449977594"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q0[2]" valueReference="16" causality="parameter" variability="fixed" initial="exact" description="Arm-a joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="0.7339148774544325"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q0[3]" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="Arm-a joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="-0.1141049315597014"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q0[4]" valueReference="18" causality="parameter" variability="fixed" initial="exact" description="Arm-a joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="-1.8621219207889321"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q0[5]" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="Arm-a joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="-0.08430779790502821"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q0[6]" valueReference="20" causality="parameter" variability="fixed" initial="exact" description="Arm-a joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="1.132818883896677"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q0[7]" valueReference="21" causality="parameter" variability="fixed" initial="exact" description="Arm-a joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="0.08155269096100004"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q0[1]" valueReference="22" causality="parameter" variability="fixed" initial="exact" description="Arm-b active joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="0.03868414076631808"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q0[2]" valueReference="23" causality="parameter" variability="fixed" initial="exact" description="Arm-b active joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="0.14992250865595894"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q0[3]" valueReference="24" causality="parameter" variability="fixed" initial="exact" description="Arm-b active joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="-0.1156096497210158"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q0[4]" valueReference="25" causality="parameter" variability="fixed" initial="exact" description="Arm-b active joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="0.03482780087745157"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q0[5]" valueReference="26" causality="parameter" variability="fixed" initial="exact" description="Arm-b active joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="-0.18403088481573845"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q0[6]" valueReference="27" causality="parameter" variability="fixed" initial="exact" description="Arm-b active joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="-0.09751405858304607"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q0[7]" valueReference="28" causality="parameter" variability="fixed" initial="exact" description="Arm-b active joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="-0.08483205990574226"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q0[8]" valueReference="29" causality="parameter" variability="fixed" initial="exact" description="Arm-b active joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="-0.13629401792529863"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q0[9]" valueReference="30" causality="parameter" variability="fixed" initial="exact" description="Arm-b active joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="0.09316455846073604"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q0[10]" valueReference="31" causality="parameter" variability="fixed" initial="exact" description="Arm-b active joint angle held (the reference model's initial pose)">
      <Real unit="rad" start="-0.06939671706695481"/>
    </ScalarVariable>
    <ScalarVariable name="base.r[1]" valueReference="32" causality="input" variability="continuous" description="measured base CoM position (inertial)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.r[2]" valueReference="33" causality="input" variability="continuous" description="measured base CoM position (inertial)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.r[3]" valueReference="34" causality="input" variability="continuous" description="measured base CoM position (inertial)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.euler[1]" valueReference="35" causality="input" variability="continuous" description="measured base attitude, X-Y-Z Euler angles">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.euler[2]" valueReference="36" causality="input" variability="continuous" description="measured base attitude, X-Y-Z Euler angles">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.euler[3]" valueReference="37" causality="input" variability="continuous" description="measured base attitude, X-Y-Z Euler angles">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.v[1]" valueReference="38" causality="input" variability="continuous" description="measured base CoM velocity (inertial)">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.v[2]" valueReference="39" causality="input" variability="continuous" description="measured base CoM velocity (inertial)">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.v[3]" valueReference="40" causality="input" variability="continuous" description="measured base CoM velocity (inertial)">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.w[1]" valueReference="41" causality="input" variability="continuous" description="measured base angular velocity (inertial)">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.w[2]" valueReference="42" causality="input" variability="continuous" description="measured base angular velocity (inertial)">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="base.w[3]" valueReference="43" causality="input" variability="continuous" description="measured base angular velocity (inertial)">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="wheel.ok[1]" valueReference="44" causality="input" variability="continuous" description="reaction wheel k works (1) or has failed (0); a failed wheel gets no torque">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="wheel.ok[2]" valueReference="45" causality="input" variability="continuous" description="reaction wheel k works (1) or has failed (0); a failed wheel gets no torque">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="wheel.ok[3]" valueReference="46" causality="input" variability="continuous" description="reaction wheel k works (1) or has failed (0); a failed wheel gets no torque">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="wheel.ok[4]" valueReference="47" causality="input" variability="continuous" description="reaction wheel k works (1) or has failed (0); a failed wheel gets no torque">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[1]" valueReference="48" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[2]" valueReference="49" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[3]" valueReference="50" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[4]" valueReference="51" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[5]" valueReference="52" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[6]" valueReference="53" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[7]" valueReference="54" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[8]" valueReference="55" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[9]" valueReference="56" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[10]" valueReference="57" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[11]" valueReference="58" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thruster.F[12]" valueReference="59" causality="output" variability="discrete" initial="calculated" description="thrust of each thruster">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel.tau[1]" valueReference="60" causality="output" variability="discrete" initial="calculated" description="motor torque on each reaction wheel">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel.tau[2]" valueReference="61" causality="output" variability="discrete" initial="calculated" description="motor torque on each reaction wheel">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel.tau[3]" valueReference="62" causality="output" variability="discrete" initial="calculated" description="motor torque on each reaction wheel">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel.tau[4]" valueReference="63" causality="output" variability="discrete" initial="calculated" description="motor torque on each reaction wheel">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q[1]" valueReference="64" causality="output" variability="discrete" initial="calculated" description="Arm-a joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q[2]" valueReference="65" causality="output" variability="discrete" initial="calculated" description="Arm-a joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q[3]" valueReference="66" causality="output" variability="discrete" initial="calculated" description="Arm-a joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q[4]" valueReference="67" causality="output" variability="discrete" initial="calculated" description="Arm-a joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q[5]" valueReference="68" causality="output" variability="discrete" initial="calculated" description="Arm-a joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q[6]" valueReference="69" causality="output" variability="discrete" initial="calculated" description="Arm-a joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armA.q[7]" valueReference="70" causality="output" variability="discrete" initial="calculated" description="Arm-a joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qd[1]" valueReference="71" causality="output" variability="discrete" initial="calculated" description="Arm-a joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qd[2]" valueReference="72" causality="output" variability="discrete" initial="calculated" description="Arm-a joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qd[3]" valueReference="73" causality="output" variability="discrete" initial="calculated" description="Arm-a joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qd[4]" valueReference="74" causality="output" variability="discrete" initial="calculated" description="Arm-a joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qd[5]" valueReference="75" causality="output" variability="discrete" initial="calculated" description="Arm-a joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qd[6]" valueReference="76" causality="output" variability="discrete" initial="calculated" description="Arm-a joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qd[7]" valueReference="77" causality="output" variability="discrete" initial="calculated" description="Arm-a joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qdd[1]" valueReference="78" causality="output" variability="discrete" initial="calculated" description="Arm-a joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qdd[2]" valueReference="79" causality="output" variability="discrete" initial="calculated" description="Arm-a joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qdd[3]" valueReference="80" causality="output" variability="discrete" initial="calculated" description="Arm-a joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qdd[4]" valueReference="81" causality="output" variability="discrete" initial="calculated" description="Arm-a joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qdd[5]" valueReference="82" causality="output" variability="discrete" initial="calculated" description="Arm-a joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qdd[6]" valueReference="83" causality="output" variability="discrete" initial="calculated" description="Arm-a joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armA.qdd[7]" valueReference="84" causality="output" variability="discrete" initial="calculated" description="Arm-a joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q[1]" valueReference="85" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q[2]" valueReference="86" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q[3]" valueReference="87" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q[4]" valueReference="88" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q[5]" valueReference="89" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q[6]" valueReference="90" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q[7]" valueReference="91" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q[8]" valueReference="92" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q[9]" valueReference="93" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armB.q[10]" valueReference="94" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint angle">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qd[1]" valueReference="95" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qd[2]" valueReference="96" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qd[3]" valueReference="97" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qd[4]" valueReference="98" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qd[5]" valueReference="99" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qd[6]" valueReference="100" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qd[7]" valueReference="101" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qd[8]" valueReference="102" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qd[9]" valueReference="103" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qd[10]" valueReference="104" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint rate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qdd[1]" valueReference="105" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qdd[2]" valueReference="106" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qdd[3]" valueReference="107" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qdd[4]" valueReference="108" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qdd[5]" valueReference="109" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qdd[6]" valueReference="110" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qdd[7]" valueReference="111" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qdd[8]" valueReference="112" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qdd[9]" valueReference="113" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="armB.qdd[10]" valueReference="114" causality="output" variability="discrete" initial="calculated" description="Arm-b active joint acceleration">
      <Real unit="rad/s2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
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
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
      <Unknown index="94"/>
      <Unknown index="95"/>
      <Unknown index="96"/>
      <Unknown index="97"/>
      <Unknown index="98"/>
      <Unknown index="99"/>
      <Unknown index="100"/>
      <Unknown index="101"/>
      <Unknown index="102"/>
      <Unknown index="103"/>
      <Unknown index="104"/>
      <Unknown index="105"/>
      <Unknown index="106"/>
      <Unknown index="107"/>
      <Unknown index="108"/>
      <Unknown index="109"/>
      <Unknown index="110"/>
      <Unknown index="111"/>
      <Unknown index="112"/>
      <Unknown index="113"/>
      <Unknown index="114"/>
      <Unknown index="115"/>
    </Outputs>
    <InitialUnknowns>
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
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
      <Unknown index="94"/>
      <Unknown index="95"/>
      <Unknown index="96"/>
      <Unknown index="97"/>
      <Unknown index="98"/>
      <Unknown index="99"/>
      <Unknown index="100"/>
      <Unknown index="101"/>
      <Unknown index="102"/>
      <Unknown index="103"/>
      <Unknown index="104"/>
      <Unknown index="105"/>
      <Unknown index="106"/>
      <Unknown index="107"/>
      <Unknown index="108"/>
      <Unknown index="109"/>
      <Unknown index="110"/>
      <Unknown index="111"/>
      <Unknown index="112"/>
      <Unknown index="113"/>
      <Unknown index="114"/>
      <Unknown index="115"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

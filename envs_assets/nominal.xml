<!--
  rollbot_gym: the nominal spherical rolling robot (no elastic elements), report sec. 3.1.

  SI units throughout (the report's mm are converted here once):
    shell outer radius R = 290 mm  -> 0.29 m        (sec. 4.1)
    shell mass M = 5 kg, thin-shell inertia 2/3 M R^2 = 0.28033 kg m^2 (Table 4.1)
    four moving masses m = 1 kg, point masses       (Table 4.1)
    home position of the masses q_init = 140 mm -> 0.14 m (Table 4.2)
  Spoke axes follow eq. 3.3: p1 = z, p2 = Ry(phi) p1, p3 = Rz(2pi/3) p2, p4 = Rz(2pi/3) p3,
  phi = arccos(-1/3). Each mass body sits at the shell centre and slides along its spoke, so
  its qpos is q_i, the distance from the centre (eq. 3.4).
  Contact (README, "Contact model"): one sphere-plane contact, condim 3 (sliding friction only,
  as Coulomb friction in Table 4.3 without rolling resistance), friction 0.3 = the static
  coefficient of Table 4.3 (the shell rolls: the contact sticks), soft-constraint stiffness
  solref 0.02 s / damping ratio 1 (0.4 mm penetration at rest, against ADAMS' IMPACT 1e8, 2.2),
  elliptic friction cone with impratio 10 so the contact does not creep.
-->
<mujoco model="rollbot_nominal">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10">
    <flag energy="enable"/>
  </option>
  <visual>
    <quality shadowsize="0" offsamples="4"/>
    <global offwidth="640" offheight="480"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512" rgb1="0.82 0.84 0.86" rgb2="0.62 0.65 0.68"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.1 0.12 0.18" width="256" height="256"/>
  </asset>

  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" mass="0"/>
    </default>
    <default class="spoke">
      <geom type="capsule" size="0.006" contype="0" conaffinity="0" group="1" mass="0" rgba="0.3 0.3 0.35 1"/>
    </default>
    <default class="mass">
      <joint type="slide" range="0.02 0.26" armature="0" damping="0" frictionloss="0"/>
      <geom type="sphere" size="0.025" contype="0" conaffinity="0" group="1" mass="0" rgba="0.85 0.35 0.15 1"/>
      <position kp="1000" kv="63" forcerange="-50 50"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" friction="0.3 0 0" condim="3" solref="0.02 1" solimp="0.9 0.95 0.001"/>

    <body name="shell" pos="0 0 0.29">
      <freejoint name="shell"/>
      <!-- Thin spherical shell: MuJoCo's shell inertia gives 2/3 M R^2 (Table 4.1). -->
      <geom name="shell" type="sphere" size="0.29" mass="5" shellinertia="true" friction="0.3 0 0" condim="3" solref="0.02 1" solimp="0.9 0.95 0.001" rgba="0.55 0.75 0.95 0.25"/>
      <camera name="track" mode="trackcom" pos="0 -1.5 0.6" xyaxes="1 0 0 0 0.371 0.928"/>
      <!-- Massless tetrahedral frame (eq. 3.3), drawn only. -->
      <geom name="spoke1" class="spoke" fromto="0 0 0  0 0 0.27"/>
      <geom name="spoke2" class="spoke" fromto="0 0 0  0.254558441227 0 -0.09"/>
      <geom name="spoke3" class="spoke" fromto="0 0 0  -0.127279220614 0.220454076851 -0.09"/>
      <geom name="spoke4" class="spoke" fromto="0 0 0  -0.127279220614 -0.220454076851 -0.09"/>
      <geom name="core" class="visual" type="sphere" size="0.02" rgba="0.3 0.3 0.35 1"/>

      <body name="mass1" childclass="mass">
        <joint name="mass1" axis="0 0 1"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="mass1"/>
      </body>
      <body name="mass2" childclass="mass">
        <joint name="mass2" axis="0.942809041582 0 -0.333333333333"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="mass2"/>
      </body>
      <body name="mass3" childclass="mass">
        <joint name="mass3" axis="-0.471404520791 0.816496580928 -0.333333333333"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="mass3"/>
      </body>
      <body name="mass4" childclass="mass">
        <joint name="mass4" axis="-0.471404520791 -0.816496580928 -0.333333333333"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="mass4"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="mass1" joint="mass1" class="mass"/>
    <position name="mass2" joint="mass2" class="mass"/>
    <position name="mass3" joint="mass3" class="mass"/>
    <position name="mass4" joint="mass4" class="mass"/>
  </actuator>

  <sensor>
    <actuatorfrc name="force_mass1" actuator="mass1"/>
    <actuatorfrc name="force_mass2" actuator="mass2"/>
    <actuatorfrc name="force_mass3" actuator="mass3"/>
    <actuatorfrc name="force_mass4" actuator="mass4"/>
    <jointvel name="vel_mass1" joint="mass1"/>
    <jointvel name="vel_mass2" joint="mass2"/>
    <jointvel name="vel_mass3" joint="mass3"/>
    <jointvel name="vel_mass4" joint="mass4"/>
  </sensor>

  <keyframe>
    <!-- Masses at q_init = 0.14 m (Table 4.2), shell resting on the floor. -->
    <key name="home" qpos="0 0 0.29 1 0 0 0  0.14 0.14 0.14 0.14" ctrl="0.14 0.14 0.14 0.14"/>
  </keyframe>
</mujoco>

<?xml version="1.0"?>
<!--
  cosim towplane: a light, low-wing-loading, 180 hp glider/cable tug.

  Written for the cosim project (not derived from a shipped JSBSim aircraft). The figures are
  textbook estimates for a high-wing, strut-braced, tail-wheel tug of Super-Cub class; see
  docs/towplane.md for where each number comes from and for the measured envelope.

  Sign conventions of the normalised commands (fcs/*-cmd-norm, all in [-1, 1]):
    elevator  +1 = trailing edge down (nose-down moment),  full scale 25 deg
    aileron   +1 = roll to the right (right wing down),    full scale 20 deg
    rudder    +1 = trailing edge left (nose-left moment),  full scale 25 deg
  Structural frame: x aft from the propeller flange, y right, z up, metres.
-->
<fdm_config name="cosim towplane" version="2.0" release="ALPHA"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="http://jsbsim.sourceforge.net/JSBSim.xsd">

  <fileheader>
    <author>cosim project</author>
    <filecreationdate>2024-01-01</filecreationdate>
    <version>1.0</version>
    <description>Light 180 hp tug for the towed-cable co-simulation</description>
    <reference refID="Roskam-AFD" author="J. Roskam" title="Airplane Flight Dynamics and Automatic Flight Controls, Part I" date="1995"/>
    <reference refID="Raymer" author="D. P. Raymer" title="Aircraft Design: A Conceptual Approach" date="2012"/>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> 16.0 </wingarea>
    <wingspan unit="M"> 11.0 </wingspan>
    <chord unit="M"> 1.455 </chord>
    <htailarea unit="M2"> 3.0 </htailarea>
    <htailarm unit="M"> 4.3 </htailarm>
    <vtailarea unit="M2"> 1.3 </vtailarea>
    <vtailarm unit="M"> 4.5 </vtailarm>
    <location name="AERORP" unit="M">
      <x> 1.80 </x> <y> 0.0 </y> <z> 0.0 </z>
    </location>
    <location name="EYEPOINT" unit="M">
      <x> 1.70 </x> <y> 0.0 </y> <z> 0.50 </z>
    </location>
    <location name="VRP" unit="M">
      <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z>
    </location>
  </metrics>

  <mass_balance>
    <!-- 700 kg without fuel (airframe, engine, pilot); 50 kg of fuel in the tank below: 750 kg. -->
    <ixx unit="KG*M2"> 1420.0 </ixx>
    <iyy unit="KG*M2"> 1290.0 </iyy>
    <izz unit="KG*M2"> 2280.0 </izz>
    <ixz unit="KG*M2"> 0.0 </ixz>
    <emptywt unit="KG"> 700.0 </emptywt>
    <location name="CG" unit="M">
      <x> 1.80 </x> <y> 0.0 </y> <z> 0.0 </z>
    </location>
  </mass_balance>

  <ground_reactions>
    <contact type="BOGEY" name="LEFT_MAIN">
      <location unit="M"> <x> 1.35 </x> <y> -0.95 </y> <z> -1.30 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.02 </rolling_friction>
      <spring_coeff unit="N/M"> 60000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 6000 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> LEFT </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="RIGHT_MAIN">
      <location unit="M"> <x> 1.35 </x> <y> 0.95 </y> <z> -1.30 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.02 </rolling_friction>
      <spring_coeff unit="N/M"> 60000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 6000 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> RIGHT </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="TAIL_WHEEL">
      <location unit="M"> <x> 6.20 </x> <y> 0.0 </y> <z> -0.35 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.03 </rolling_friction>
      <spring_coeff unit="N/M"> 20000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 2000 </damping_coeff>
      <max_steer unit="DEG"> 20 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="STRUCTURE" name="LEFT_TIP">
      <location unit="M"> <x> 1.90 </x> <y> -5.50 </y> <z> 0.60 </z> </location>
      <static_friction> 1.0 </static_friction>
      <dynamic_friction> 1.0 </dynamic_friction>
      <spring_coeff unit="N/M"> 60000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 6000 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="RIGHT_TIP">
      <location unit="M"> <x> 1.90 </x> <y> 5.50 </y> <z> 0.60 </z> </location>
      <static_friction> 1.0 </static_friction>
      <dynamic_friction> 1.0 </dynamic_friction>
      <spring_coeff unit="N/M"> 60000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 6000 </damping_coeff>
    </contact>
  </ground_reactions>

  <external_reactions>
    <!-- Cable hitch: aft fuselage, ahead of the tail wheel and 0.3 m below the CG.
         The wrapper writes magnitude 1 and the NED force components in lbf to x/y/z
         (JSBSim does not renormalise the direction). -->
    <force name="tow" frame="LOCAL">
      <location unit="M"> <x> 5.60 </x> <y> 0.0 </y> <z> -0.30 </z> </location>
      <direction> <x> 0.0 </x> <y> 0.0 </y> <z> 1.0 </z> </direction>
    </force>
  </external_reactions>

  <propulsion>
    <engine file="engIO360C">
      <feed> 0 </feed>
      <thruster file="propC8v">
        <sense> 1 </sense>
        <location unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
        <orientation unit="DEG"> <roll> 0.0 </roll> <pitch> 0.0 </pitch> <yaw> 0.0 </yaw> </orientation>
      </thruster>
    </engine>
    <tank type="FUEL" number="0">
      <location unit="M"> <x> 1.80 </x> <y> 0.0 </y> <z> 0.50 </z> </location>
      <capacity unit="KG"> 100.0 </capacity>
      <contents unit="KG"> 50.0 </contents>
    </tank>
  </propulsion>

  <flight_control name="towplane direct-link FCS">
    <!-- Pure gains, no actuator dynamics: the surfaces follow the commands in the same frame. -->
    <channel name="Pitch">
      <summer name="fcs/pitch-trim-sum">
        <input> fcs/elevator-cmd-norm </input>
        <input> fcs/pitch-trim-cmd-norm </input>
        <clipto> <min> -1 </min> <max> 1 </max> </clipto>
      </summer>
      <aerosurface_scale name="fcs/elevator-control">
        <input> fcs/pitch-trim-sum </input>
        <range> <min> -0.4363 </min> <max> 0.4363 </max> </range>
        <output> fcs/elevator-pos-rad </output>
      </aerosurface_scale>
    </channel>
    <channel name="Roll">
      <summer name="fcs/roll-trim-sum">
        <input> fcs/aileron-cmd-norm </input>
        <input> fcs/roll-trim-cmd-norm </input>
        <clipto> <min> -1 </min> <max> 1 </max> </clipto>
      </summer>
      <aerosurface_scale name="fcs/aileron-control">
        <input> fcs/roll-trim-sum </input>
        <range> <min> -0.3491 </min> <max> 0.3491 </max> </range>
        <output> fcs/aileron-pos-rad </output>
      </aerosurface_scale>
    </channel>
    <channel name="Yaw">
      <summer name="fcs/yaw-trim-sum">
        <input> fcs/rudder-cmd-norm </input>
        <input> fcs/yaw-trim-cmd-norm </input>
        <clipto> <min> -1 </min> <max> 1 </max> </clipto>
      </summer>
      <aerosurface_scale name="fcs/rudder-control">
        <input> fcs/yaw-trim-sum </input>
        <range> <min> -0.4363 </min> <max> 0.4363 </max> </range>
        <output> fcs/rudder-pos-rad </output>
      </aerosurface_scale>
    </channel>
  </flight_control>

  <aerodynamics>

    <!-- Wing-body lift coefficient against body angle of attack (no flaps).
         Lift-curve slope 4.8 /rad (Helmbold, aspect ratio 7.56), C_L = 0.25 at alpha = 0
         (cambered section plus wing incidence), C_L,max = 1.60 at 16.6 deg (0.29 rad), round top,
         gradual loss beyond the stall. -->
    <function name="aero/cl-alpha">
      <description>Wing-body lift coefficient, static, against alpha</description>
      <table>
        <independentVar lookup="row"> aero/alpha-rad </independentVar>
        <tableData>
          -0.50   -0.60
          -0.25   -0.85
          -0.10   -0.230
           0.00    0.250
           0.10    0.730
           0.15    0.970
           0.20    1.210
           0.22    1.300
           0.24    1.385
           0.26    1.475
           0.27    1.535
           0.28    1.580
           0.29    1.600
           0.30    1.580
           0.32    1.480
           0.35    1.300
           0.45    1.050
           0.60    0.950
           0.90    0.700
           1.57    0.00
        </tableData>
      </table>
    </function>

    <!-- Total lift coefficient without the rate terms; it sets the induced drag. -->
    <function name="aero/cl-total">
      <sum>
        <property> aero/cl-alpha </property>
        <product> <value> 0.43 </value> <property> fcs/elevator-pos-rad </property> </product>
      </sum>
    </function>

    <axis name="LIFT">
      <function name="aero/force/Lift_alpha">
        <description>Lift due to alpha</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> aero/cl-alpha </property>
        </product>
      </function>
      <function name="aero/force/Lift_elevator">
        <description>Lift due to elevator</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> fcs/elevator-pos-rad </property>
          <value> 0.43 </value>
        </product>
      </function>
      <function name="aero/force/Lift_pitch_rate">
        <description>Lift due to pitch rate</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> velocities/q-aero-rad_sec </property>
          <property> aero/ci2vel </property>
          <value> 3.9 </value>
        </product>
      </function>
      <function name="aero/force/Lift_alpha_rate">
        <description>Lift due to alpha rate</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> aero/alphadot-rad_sec </property>
          <property> aero/ci2vel </property>
          <value> 1.7 </value>
        </product>
      </function>
    </axis>

    <axis name="DRAG">
      <!-- Parabolic polar C_D = 0.030 + C_L^2 / (pi e A), e = 0.78, A = 7.56, plus a small
           side-slip term. -->
      <function name="aero/force/Drag_polar">
        <description>Parasite plus induced drag</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <sum>
            <value> 0.030 </value>
            <product>
              <value> 0.0540 </value>
              <property> aero/cl-total </property>
              <property> aero/cl-total </property>
            </product>
          </sum>
        </product>
      </function>
      <function name="aero/force/Drag_beta">
        <description>Drag due to side slip</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> aero/beta-rad </property>
          <property> aero/beta-rad </property>
          <value> 0.17 </value>
        </product>
      </function>
    </axis>

    <axis name="SIDE">
      <function name="aero/force/Side_beta">
        <description>Side force due to beta</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> aero/beta-rad </property>
          <value> -0.31 </value>
        </product>
      </function>
      <function name="aero/force/Side_rudder">
        <description>Side force due to rudder</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> fcs/rudder-pos-rad </property>
          <value> 0.187 </value>
        </product>
      </function>
    </axis>

    <axis name="ROLL">
      <function name="aero/moment/Roll_beta">
        <description>Dihedral effect</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/beta-rad </property>
          <value> -0.089 </value>
        </product>
      </function>
      <function name="aero/moment/Roll_damp">
        <description>Roll damping</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/p-aero-rad_sec </property>
          <value> -0.47 </value>
        </product>
      </function>
      <function name="aero/moment/Roll_yaw_rate">
        <description>Roll due to yaw rate</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/r-aero-rad_sec </property>
          <property> aero/cl-total </property>
          <value> 0.25 </value>
        </product>
      </function>
      <function name="aero/moment/Roll_aileron">
        <description>Roll due to aileron (positive command rolls right)</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/aileron-pos-rad </property>
          <value> 0.178 </value>
        </product>
      </function>
      <function name="aero/moment/Roll_rudder">
        <description>Roll due to rudder</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/rudder-pos-rad </property>
          <value> 0.0147 </value>
        </product>
      </function>
    </axis>

    <axis name="PITCH">
      <function name="aero/moment/Pitch_zero">
        <description>Zero-alpha pitching moment about the CG</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <value> 0.04 </value>
        </product>
      </function>
      <function name="aero/moment/Pitch_alpha">
        <description>Static stability</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <property> aero/alpha-rad </property>
          <value> -0.89 </value>
        </product>
      </function>
      <function name="aero/moment/Pitch_elevator">
        <description>Pitch due to elevator (positive = trailing edge down)</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <property> fcs/elevator-pos-rad </property>
          <value> -1.28 </value>
        </product>
      </function>
      <function name="aero/moment/Pitch_damp">
        <description>Pitch damping</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <property> aero/ci2vel </property>
          <property> velocities/q-aero-rad_sec </property>
          <value> -12.4 </value>
        </product>
      </function>
      <function name="aero/moment/Pitch_alpha_rate">
        <description>Pitch due to alpha rate</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <property> aero/ci2vel </property>
          <property> aero/alphadot-rad_sec </property>
          <value> -5.2 </value>
        </product>
      </function>
    </axis>

    <axis name="YAW">
      <function name="aero/moment/Yaw_beta">
        <description>Weathercock stability</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/beta-rad </property>
          <value> 0.065 </value>
        </product>
      </function>
      <function name="aero/moment/Yaw_roll_rate">
        <description>Adverse yaw due to roll rate</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/p-aero-rad_sec </property>
          <property> aero/cl-total </property>
          <value> -0.075 </value>
        </product>
      </function>
      <function name="aero/moment/Yaw_damp">
        <description>Yaw damping</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> aero/bi2vel </property>
          <property> velocities/r-aero-rad_sec </property>
          <value> -0.099 </value>
        </product>
      </function>
      <function name="aero/moment/Yaw_aileron">
        <description>Adverse yaw due to aileron</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/aileron-pos-rad </property>
          <value> -0.053 </value>
        </product>
      </function>
      <function name="aero/moment/Yaw_rudder">
        <description>Yaw due to rudder (positive = trailing edge left, nose left)</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <property> fcs/rudder-pos-rad </property>
          <value> -0.0657 </value>
        </product>
      </function>
    </axis>
  </aerodynamics>

</fdm_config>

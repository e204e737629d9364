<mujoco model="base">
  <compiler angle="radian" inertiagrouprange="0 0" autolimits="true" />
  <option impratio="20" cone="elliptic" timestep="0.002" iterations="50" ls_iterations="50" />
  <size nconmax="5000" njmax="5000" />
  <asset>
  </asset>
  <visual>
    <map znear="0.001" />
  </visual>
  <actuator>
    <motor ctrllimited="true" ctrlrange="-32.0 32.0" joint="robot0_Actuator1" name="robot0_torq_j1" />
    <motor ctrllimited="true" ctrlrange="-32.0 32.0" joint="robot0_Actuator2" name="robot0_torq_j2" />
    <motor ctrllimited="true" ctrlrange="-32.0 32.0" joint="robot0_Actuator3" name="robot0_torq_j3" />
    <motor ctrllimited="true" ctrlrange="-32.0 32.0" joint="robot0_Actuator4" name="robot0_torq_j4" />
    <motor ctrllimited="true" ctrlrange="-32.0 32.0" joint="robot0_Actuator5" name="robot0_torq_j5" />
    <motor ctrllimited="true" ctrlrange="-13.0 13.0" joint="robot0_Actuator6" name="robot0_torq_j6" />
    <motor ctrllimited="true" ctrlrange="-13.0 13.0" joint="robot0_Actuator7" name="robot0_torq_j7" />
    <position name="gripper0_right_finger_1" ctrllimited="true" kp="20" joint="gripper0_right_finger_joint" ctrlrange="0 0.8" />
    <position name="gripper0_right_finger_2" ctrllimited="true" kp="20" joint="gripper0_right_right_outer_knuckle_joint" ctrlrange="0 0.8" />
  </actuator>
  <worldbody>
    <body name="table" pos="-0.2 -0.35 0.775">
      <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="12.0" diaginertia="0.09249999999999999 0.6425000000000001 0.7300000000000001" />
      <geom pos="0 0 0" size="0.4 0.15 0.025" type="box" group="0" name="table_collision" friction="1 0.005 0.0001" rgba="0.5 0.5 0 1" contype="1" conaffinity="0" />
      <site pos="0.0 0.0 0.025" name="table_top" size="0.001 0.001 0.001" rgba="0 0 0 0" />
    </body>
    <light pos="1.0 1.0 1.5" dir="-0.2 -0.2 -1" specular="0.3 0.3 0.3" directional="true" castshadow="false" />
    <camera mode="fixed" name="frontview" pos="1.6 0.0 1.45" quat="0.56 0.43 0.43 0.56" />
    <camera mode="fixed" name="birdview" pos="-0.2 0.0 3.0" quat="0.7071 0 0 0.7071" />
    <camera mode="fixed" name="agentview" pos="0.5986131746834771 -4.392035683362857e-09 1.5903500240372423" quat="0.6380177736282349 0.3048497438430786 0.30484986305236816 0.6380177736282349" />
    <camera mode="fixed" name="sideview" pos="-0.05651774593317116 1.2761224129427358 1.4879572214102434" quat="0.009905065491771751 0.006877963156909582 0.5912228352893879 0.806418094001364" />
    <body mocap="true" pos="0.0 0.0 -1.0" name="left_eef_target">
      <inertial pos="0.0 0.0 -1.0" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
    </body>
    <body mocap="true" pos="0.0 0.0 -1.0" name="right_eef_target">
      <inertial pos="0.0 0.0 -1.0" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
    </body>
    <body name="robot0_base" pos="-0.56 0.0 0.912">
      <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
      <camera mode="fixed" name="robot0_robotview" pos="1.0 0 0.4" quat="0.653 0.271 0.271 0.653" />
      <body name="robot0_fixed_base_link" pos="0 0 0">
        <inertial pos="-0.0021478829529723437 -0.0007742598514366066 0.08523241174755983" quat="0.7069873350666512 0.021388710952956913 0.0037029240103821828 0.7068930042466822" mass="1.3252427842073253" diaginertia="0.0036476331874991832 0.0035811838830136374 0.0014669884916954478" />
        <site name="robot0_right_center" pos="0 0 0" size="0.01" rgba="1 0.3 0.3 1" group="2" />
        <body name="robot0_shoulder_link" pos="0 0 0.15643" quat="-3.67321e-06 1 0 0">
          <inertial pos="-2.3e-05 -0.010364 -0.07336" quat="0.7070507380750399 0.04512458328372486 -0.04535438319859613 0.7042627391078463" mass="1.3773" diaginertia="0.00488868 0.00457 0.00135132" />
          <joint name="robot0_Actuator1" pos="0 0 0" axis="0 0 1" damping="0.1" frictionloss="0.1" armature="5.0" />
          <body name="robot0_HalfArm1_Link" pos="0 0.005375 -0.12838" quat="0.707105 0.707108 0 0">
            <inertial pos="-4.4e-05 -0.09958 -0.013278" quat="0.48234803764726575 0.516286040296127 -0.5168620403410837 0.48336603772672065" mass="1.1636" diaginertia="0.0113017 0.011088 0.00102532" />
            <joint name="robot0_Actuator2" pos="0 0 0" axis="0 0 1" limited="true" range="-2.41 2.41" damping="0.1" frictionloss="0.1" armature="2.5" />
            <body name="robot0_HalfArm2_Link" pos="0 -0.21038 -0.006375" quat="0.707105 -0.707108 0 0">
              <inertial pos="-4.4e-05 -0.006641 -0.117892" quat="0.7061437973926575 0.021372193867873063 -0.02091279399968444 0.7074367970216691" mass="1.1636" diaginertia="0.0111633 0.010932 0.00100671" />
              <joint name="robot0_Actuator3" pos="0 0 0" axis="0 0 1" damping="0.1" frictionloss="0.1" armature="1.6666666666666667" />
              <body name="robot0_forearm_link" pos="0 0.006375 -0.21038" quat="0.707105 0.707108 0 0">
                <inertial pos="-1.8e-05 -0.075478 -0.015006" quat="0.4836781436255858 0.5159611532118494 -0.515859153181561 0.4834551435593672" mass="0.9302" diaginertia="0.00834839 0.008147 0.000598606" />
                <joint name="robot0_Actuator4" pos="0 0 0" axis="0 0 1" limited="true" range="-2.66 2.66" damping="0.1" frictionloss="0.1" armature="1.25" />
                <body name="robot0_SphericalWrist1_Link" pos="0 -0.20843 -0.006375" quat="0.707105 -0.707108 0 0">
                  <inertial pos="1e-06 -0.009432 -0.063883" quat="0.7035584863950276 0.07074924891147437 -0.07074924891147437 0.7035584863950276" mass="0.6781" diaginertia="0.00165901 0.001596 0.000346988" />
                  <joint name="robot0_Actuator5" pos="0 0 0" axis="0 0 1" damping="0.1" frictionloss="0.1" armature="1.0" />
                  <body name="robot0_SphericalWrist2_Link" pos="0 0.00017505 -0.10593" quat="0.707105 0.707108 0 0">
                    <inertial pos="1e-06 -0.045483 -0.00965" quat="0.444259972348816 0.5501209657599221 -0.5501209657599221 0.444259972348816" mass="0.6781" diaginertia="0.00170087 0.001641 0.00035013" />
                    <joint name="robot0_Actuator6" pos="0 0 0" axis="0 0 1" limited="true" range="-2.23 2.23" damping="0.01" frictionloss="0.1" armature="0.8333333333333334" />
                    <body name="robot0_Bracelet_Link" pos="0 -0.10593 -0.00017505" quat="0.707105 -0.707108 0 0">
                      <inertial pos="-0.000281 -0.011402 -0.029798" quat="0.6019612330701042 0.4066301574409247 -0.3811691475828144 0.5718432214088746" mass="0.5006" diaginertia="0.000657515 0.000586793 0.000320693" />
                      <joint name="robot0_Actuator7" pos="0 0 0" axis="0 0 1" damping="0.01" frictionloss="0.1" armature="0.7142857142857143" />
                      <body name="robot0_right_hand" pos="0 0 -0.0615" quat="0 0.707105 -0.707108 0">
                        <inertial pos="0.0 0.0 -0.0615" quat="0.0 0.7071052811843601 -0.707108281185553 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                        <camera mode="fixed" name="robot0_eye_in_hand" pos="0.05 0 0" quat="0 0.707108 0.707108 0" fovy="75" />
                        <body name="gripper0_right_robotiq_85_adapter_link" pos="0.0 0 0">
                          <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.01" diaginertia="0.001 0.001 0.001" />
                          <site name="gripper0_right_ft_frame" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 1" type="sphere" group="1" />
                          <body name="gripper0_right_eef" pos="0 0 0.145" quat="0.707105 0 0 -0.707105">
                            <inertial pos="0.0 0.0 0.145" quat="0.7071067811865475 0.0 0.0 -0.7071067811865475" mass="0.0" diaginertia="0.0 0.0 0.0" />
                            <site name="gripper0_right_grip_site" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 0.5" type="sphere" group="1" />
                            <site name="gripper0_right_ee_x" pos="0.1 0 0" size="0.005 .1" quat="0.707105  0 0.707108 0 " rgba="1 0 0 0" type="cylinder" group="1" />
                            <site name="gripper0_right_ee_y" pos="0 0.1 0" size="0.005 .1" quat="0.707105 0.707108 0 0" rgba="0 1 0 0" type="cylinder" group="1" />
                            <site name="gripper0_right_ee_z" pos="0 0 0.1" size="0.005 .1" quat="1 0 0 0" rgba="0 0 1 0" type="cylinder" group="1" />
                            <site name="gripper0_right_grip_site_cylinder" pos="0 0 0" size="0.005 10" rgba="0 1 0 0.3" type="cylinder" group="1" />
                          </body>
                          <body name="gripper0_right_left_outer_knuckle" pos="0 -0.0306011 0.054904" quat="0 0 0 1">
                            <inertial pos="0.000163875 0.0554825 -0.0100755" quat="0.9205407216164806 0.3906228818705462 -0.0036295289023831256 0.002317439299176133" mass="0.0311462" diaginertia="5.11372e-05 4.89464e-05 4.95906e-06" />
                            <joint name="gripper0_right_finger_joint" pos="0 0 0" axis="1 0 0" limited="true" range="0 0.8" />
                            <geom type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_left_outer_finger_collision" solref="0.01 0.25" contype="0" conaffinity="2" size="0.006000070296567458 0.01350000000000002 0.029760021237942597" pos="2.7905800353086054e-19 0.034557390811273424 0.019462489351950423" quat="0.705635672136094 -0.045588356068666715 0.045588356068666715 0.705635672136094" />
                            <body name="gripper0_right_left_inner_finger" pos="0 0.0376 0.043">
                              <inertial pos="0.000199506 0.0032692 0.00175282" quat="0.9336210884548753 0.3582500339419948 -0.002734410259068611 0.0010485100993399047" mass="0.0156391" diaginertia="1.57977e-05 1.51089e-05 1.4647e-06" />
                              <joint name="gripper0_right_left_inner_finger_joint" pos="0 0 0" axis="1 0 0" limited="true" range="-0.8757 0.8757" />
                              <geom type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_left_inner_finger_collision" solref="0.01 0.25" contype="0" conaffinity="2" size="0.0075 0.013450975373735772 0.02710267083957168" pos="-3.5761333986382535e-19 -0.013762784878812015 0.01765631940505133" quat="0.9870246687661863 0.16056868700652735 0.0 0.0" />
                              <geom size="0.011 0.003175 0.01875" pos="0 -0.0220203 0.03242" type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_left_fingertip_collision" solref="0.01 0.25" contype="0" conaffinity="2" />
                              <geom size="0.010 0.001 0.01675" pos="0 -0.0245203 0.03242" type="box" group="0" name="gripper0_right_left_fingerpad_collision" rgba="0 0 0.5 1" contype="0" conaffinity="3" />
                            </body>
                          </body>
                          <body name="gripper0_right_left_inner_knuckle" pos="0 -0.0127 0.06142" quat="0 0 0 1">
                            <inertial pos="0.000123012 0.0507851 0.00103969" quat="0.4972028365905855 0.5024958348510022 -0.5079428330608057 0.49222083822795637" mass="0.0271177" diaginertia="2.83809e-05 2.61936e-05 2.81319e-06" />
                            <joint name="gripper0_right_left_inner_knuckle_joint" pos="0 0 0" axis="1 0 0" limited="true" range="0 0.8757" />
                          </body>
                          <body name="gripper0_right_right_outer_knuckle" pos="0 0.0306011 0.054904">
                            <inertial pos="0.000163875 0.0554825 -0.0100755" quat="0.9205407216164806 0.3906228818705462 -0.0036295289023831256 0.002317439299176133" mass="0.0311462" diaginertia="5.11372e-05 4.89464e-05 4.95906e-06" />
                            <joint name="gripper0_right_right_outer_knuckle_joint" pos="0 0 0" axis="1 0 0" limited="true" range="0 0.8" />
                            <geom type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_right_outer_finger_collision" solref="0.01 0.25" contype="0" conaffinity="2" size="0.006000070296567458 0.01350000000000002 0.029760021237942597" pos="2.7905800353086054e-19 0.034557390811273424 0.019462489351950423" quat="0.705635672136094 -0.045588356068666715 0.045588356068666715 0.705635672136094" />
                            <body name="gripper0_right_right_inner_finger" pos="0 0.0376 0.043">
                              <inertial pos="0.000199506 0.0032692 0.00175282" quat="0.9336210884548753 0.3582500339419948 -0.002734410259068611 0.0010485100993399047" mass="0.0156391" diaginertia="1.57977e-05 1.51089e-05 1.4647e-06" />
                              <joint name="gripper0_right_right_inner_finger_joint" pos="0 0 0" axis="1 0 0" limited="true" range="-0.8757 0.8757" />
                              <geom type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_right_inner_finger_collision" solref="0.01 0.25" contype="0" conaffinity="2" size="0.0075 0.013450975373735772 0.02710267083957168" pos="-3.5761333986382535e-19 -0.013762784878812015 0.01765631940505133" quat="0.9870246687661863 0.16056868700652735 0.0 0.0" />
                              <geom size="0.011 0.003175 0.01875" pos="0 -0.0220203 0.03242" type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_right_fingertip_collision" solref="0.01 0.25" contype="0" conaffinity="2" />
                              <geom size="0.010 0.001 0.01675" pos="0 -0.0245203 0.03242" type="box" group="0" name="gripper0_right_right_fingerpad_collision" rgba="0 0 0.5 1" contype="0" conaffinity="3" />
                            </body>
                          </body>
                          <body name="gripper0_right_right_inner_knuckle" pos="0 0.0127 0.06142">
                            <inertial pos="0.000123012 0.0507851 0.00103969" quat="0.4972028365905855 0.5024958348510022 -0.5079428330608057 0.49222083822795637" mass="0.0271177" diaginertia="2.83809e-05 2.61936e-05 2.81319e-06" />
                            <joint name="gripper0_right_right_inner_knuckle_joint" pos="0 0 0" axis="1 0 0" limited="true" range="0 0.8757" />
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="fixed_mount0_base" pos="0.0 0.0 0.01">
        <inertial pos="0.0 0.0 0.01" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
        <body name="fixed_mount0_controller_box" pos="0 0 0">
          <inertial pos="-0.325 0.0 -0.38" quat="1.0 0.0 0.0 0.0" mass="46.64" diaginertia="1.71363 1.27988 0.809981" />
        </body>
        <body name="fixed_mount0_pedestal_feet" pos="0 0 0">
          <inertial pos="-0.1225 0.0 -0.758" quat="1.0 0.0 0.0 0.0" mass="167.09" diaginertia="8.16095 9.59375 15.0785" />
        </body>
        <body name="fixed_mount0_torso" pos="0 0 0">
          <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.0001" diaginertia="1e-08 1e-08 1e-08" />
        </body>
        <body name="fixed_mount0_pedestal" pos="0 0 0">
          <inertial pos="0.0 0.0 0.0" quat="0.6592669623548686 -0.2595049851818765 -0.2609449850996503 0.6556919625590065" mass="60.864" diaginertia="6.0869 5.81635 4.20915" />
        </body>
      </body>
    </body>
    <body name="Door_main" pos="-0.12000000000000001 -0.35 1.1" quat="0.6615607555677605 0.0 0.0 -0.7498915699570264">
      <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
      <body name="Door_frame" pos="0 0.22 0" quat="0.707388 0 0 -0.706825">
        <inertial pos="0.3 0.0 0.0" quat="0.5 0.5 0.5 0.5" mass="7.85398" diaginertia="0.923301 0.764585 0.168533" />
        <geom size="0.03 0.3" type="capsule" rgba="0.5 0 0 1" group="0" name="Door_r_frame" contype="4" conaffinity="0" pos="0.555 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
        <geom size="0.03 0.3" type="capsule" rgba="0.5 0 0 1" group="0" name="Door_l_frame" contype="4" conaffinity="0" pos="0.045 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
        <body name="Door_door" pos="0.3 0 0">
          <inertial pos="0.0296816 -0.00152345 0.0" quat="0.7010717463996103 0.0 0.0 0.7130907420519498" mass="2.43455" diaginertia="0.0913751 0.0521615 0.043714" />
          <joint name="Door_hinge" pos="0.255 0 0" axis="0 0 1" range="0.0 0.4" damping="0.1" frictionloss="0.0" limited="true" />
          <geom size="0.22 0.02 .29" type="box" friction="1 1 1" group="0" name="Door_panel" rgba="0.5 0 0 1" contype="2" conaffinity="0" />
          <body name="Door_latch" pos="-0.175 0 -0.025">
            <inertial pos="-0.017762 0.0138544 0.0" quat="0.3656530843848801 0.605347139701121 -0.36522008428495295 0.6053651397052751" mass="0.1" diaginertia="0.0483771 0.0410001 0.0111013" />
            <joint name="Door_latch_joint" pos="0 0 0" axis="0 1 0" range="-1.57 1.57" frictionloss="0.1" damping="0" limited="true" springref="0" stiffness="1" />
            <geom size="0.025 0.06875" type="capsule" group="0" name="Door_handle_base" rgba="0.5 0 0 1" contype="2" conaffinity="0" pos="0.0 -0.03125 0.0" quat="0.7071067811865476 -0.7071067811865475 0.0 0.0" />
            <geom size="0.075 0.015 0.02" pos="0.075 -0.10 0" type="box" group="0" name="Door_handle" rgba="0.5 0 0 1" contype="2" conaffinity="0" />
            <geom size="0.025 0.0125 0.03125" pos="-0.03125 0.05 0" quat="0.707388 0 0.706825 0" type="box" group="0" name="Door_latch" rgba="0.5 0 0 1" contype="0" conaffinity="4" />
            <geom size="0.025 0.0125" pos="-0.0625 0.05 0" quat="0.707388 0.706825 0 0" type="cylinder" group="0" name="Door_latch_tip" rgba="0.5 0 0 1" contype="0" conaffinity="4" />
            <site name="Door_handle" pos="0.125 -0.10 0" size="0.02" rgba="0 0 1 0" />
          </body>
        </body>
      </body>
      <site pos="0 0 0" size="0.002 0.002 0.002" rgba="1 0 0 0" type="sphere" group="0" name="Door_default_site" />
    </body>
  </worldbody>
  <equality>
  </equality>
  <sensor>
    <force name="gripper0_right_force_ee" site="gripper0_right_ft_frame" />
    <torque name="gripper0_right_torque_ee" site="gripper0_right_ft_frame" />
  </sensor>
  <tendon>
    <fixed name="gripper0_right_finger2_12_cpl" range="-1 1" stiffness="0.4" springlength="0.001" limited="true">
      <joint joint="gripper0_right_finger_joint" coef="1" />
      <joint joint="gripper0_right_left_inner_finger_joint" coef="-3" />
      <joint joint="gripper0_right_left_inner_knuckle_joint" coef="1" />
    </fixed>
    <fixed name="gripper0_right_finger1_12_cpl" range="-1 1" stiffness="0.4" springlength="0.001" limited="true">
      <joint joint="gripper0_right_right_outer_knuckle_joint" coef="1" />
      <joint joint="gripper0_right_right_inner_finger_joint" coef="-3" />
      <joint joint="gripper0_right_right_inner_knuckle_joint" coef="1" />
    </fixed>
  </tendon>
  <contact />
  <keyframe>
    <key name="init" qpos="0.0 0.65 0.0 1.89 0.0 0.6 -1.5707963267948966 -0.026 -0.267 -0.2 -0.026 -0.267 -0.2 0.0 0.0" />
  </keyframe>
</mujoco>

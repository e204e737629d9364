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
    <motor ctrllimited="true" ctrlrange="-176.0 176.0" joint="robot0_joint_1" name="robot0_torq_j1" />
    <motor ctrllimited="true" ctrlrange="-176.0 176.0" joint="robot0_joint_2" name="robot0_torq_j2" />
    <motor ctrllimited="true" ctrlrange="-110.0 110.0" joint="robot0_joint_3" name="robot0_torq_j3" />
    <motor ctrllimited="true" ctrlrange="-110.0 110.0" joint="robot0_joint_4" name="robot0_torq_j4" />
    <motor ctrllimited="true" ctrlrange="-110.0 110.0" joint="robot0_joint_5" name="robot0_torq_j5" />
    <motor ctrllimited="true" ctrlrange="-40.0 40.0" joint="robot0_joint_6" name="robot0_torq_j6" />
    <motor ctrllimited="true" ctrlrange="-40.0 40.0" joint="robot0_joint_7" name="robot0_torq_j7" />
    <position name="gripper0_right_finger_1" ctrllimited="true" kp="20" joint="gripper0_right_finger_joint" ctrlrange="0 0.7" />
    <position name="gripper0_right_finger_2" ctrllimited="true" kp="20" joint="gripper0_right_right_outer_knuckle_joint" ctrlrange="-0.7 0" />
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
        <inertial pos="-0.012511184081631972 1.1829859674420922e-05 0.06919517091205254" quat="0.44127480814275394 0.5524046866374598 0.5542896997960938 0.439190772420715" mass="4.017144528611141" diaginertia="0.0184754609893337 0.017813443175651058 0.014825370137991524" />
        <body name="robot0_link_1" pos="0 0 0.15">
          <inertial pos="0.0 -0.03 0.12" quat="0.42890426942016163 0.5621753531356186 -0.5621753531356186 0.42890426942016163" mass="3.4525" diaginertia="0.0218946 0.02183 0.00663837" />
          <site name="robot0_right_center" pos="0 0 0" size="0.01" rgba="1 0.3 0.3 1" group="2" />
          <joint name="robot0_joint_1" pos="0 0 0" axis="0 0 1" limited="true" range="-2.96706 2.96706" damping="0.1" frictionloss="0.1" armature="5.0" />
          <body name="robot0_link_2" pos="0 0 0.19" quat="0 0 0.707107 0.707107">
            <inertial pos="0.0003 0.059 0.042" quat="0.701370911998464 0.08988238872238907 0.08988238872238907 0.701370911998464" mass="3.4821" diaginertia="0.02179 0.0217049 0.00684512" />
            <joint name="robot0_joint_2" pos="0 0 0" axis="0 0 1" limited="true" range="-2.0944 2.0944" damping="0.1" frictionloss="0.1" armature="2.5" />
            <body name="robot0_link_3" pos="0 0.21 0" quat="0 0 0.707107 0.707107">
              <inertial pos="0.0 0.03 0.13" quat="0.5629197502162375 0.4279268101165066 -0.4279268101165066 0.5629197502162375" mass="4.05623" diaginertia="0.0321488 0.03204 0.00799117" />
              <joint name="robot0_joint_3" pos="0 0 0" axis="0 0 1" limited="true" range="-2.96706 2.96706" damping="0.1" frictionloss="0.1" armature="1.6666666666666667" />
              <body name="robot0_link_4" pos="0 0 0.19" quat="0.707107 0.707107 0 0">
                <inertial pos="0.0 0.067 0.034" quat="0.9918868352748872 -0.12712397888820476 0.0 0.0" mass="3.4822" diaginertia="0.02178 0.0216947 0.00684029" />
                <joint name="robot0_joint_4" pos="0 0 0" axis="0 0 1" limited="true" range="-2.0944 2.0944" damping="0.1" frictionloss="0.1" armature="1.25" />
                <body name="robot0_link_5" pos="0 0.21 0" quat="0 0 0.707107 0.707107">
                  <inertial pos="0.0001 0.021 0.076" quat="0.3653521024619154 0.6054071697846484 -0.6054071697846484 0.3653521024619154" mass="2.1633" diaginertia="0.0131987 0.01287 0.0036293" />
                  <joint name="robot0_joint_5" pos="0 0 0" axis="0 0 1" limited="true" range="-2.96706 2.96706" damping="0.1" frictionloss="0.1" armature="1.0" />
                  <body name="robot0_link_6" pos="0 0.0607 0.19" quat="0.707107 0.707107 0 0">
                    <inertial pos="0.0 0.0006 0.0004" quat="0.9961119014083354 0.08809699128046858 0.0 0.0" mass="2.3466" diaginertia="0.006509 0.00631585 0.00447015" />
                    <joint name="robot0_joint_6" pos="0 0 0" axis="0 0 1" limited="true" range="-2.0944 2.0944" damping="0.1" frictionloss="0.1" armature="0.8333333333333334" />
                    <body name="robot0_link_7" pos="0 0.081 0.0607" quat="0 0 0.707107 0.707107">
                      <inertial pos="0.0 0.0 0.02" quat="0.9230682837881569 0.0 0.0 0.38463611825254634" mass="3.129" diaginertia="0.0152362 0.0140538 0.002872" />
                      <joint name="robot0_joint_7" pos="0 0 0" axis="0 0 1" limited="true" range="-3.05433 3.05433" damping="0.1" frictionloss="0.1" armature="0.7142857142857143" />
                      <body name="robot0_right_hand" pos="0 0 0.044" quat="0 0 0 1">
                        <inertial pos="0.0 0.0 0.044" quat="0.0 0.0 0.0 1.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                        <camera mode="fixed" name="robot0_eye_in_hand" pos="0.05 0 0" quat="0 0.707108 0.707108 0" fovy="75" />
                        <body name="gripper0_right_right_gripper" pos="0 0 -0.0625" quat="0 -0.707105 0.707108 0 ">
                          <inertial pos="9.683036099409092e-05 -1.0376970995213854e-07 -0.09747783744442479" quat="0.008461026841147608 0.7073374238522481 -0.7067746627767564 -0.00847088541186568" mass="0.3104537121549638" diaginertia="0.0002790643411793457 0.00024361922318427132 0.00019700922859885005" />
                          <site name="gripper0_right_ft_frame" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 1" type="sphere" group="1" />
                          <body name="gripper0_right_eef" pos="0 0 -0.27" quat="0 1 0 0">
                            <inertial pos="0.0 0.0 -0.27" quat="0.0 1.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                            <site name="gripper0_right_grip_site" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 0.5" type="sphere" group="1" />
                            <site name="gripper0_right_ee_x" pos="0.1 0 0" size="0.005 .1" quat="0.707105  0 0.707108 0 " rgba="1 0 0 0" type="cylinder" group="1" />
                            <site name="gripper0_right_ee_y" pos="0 0.1 0" size="0.005 .1" quat="0.707105 0.707108 0 0" rgba="0 1 0 0" type="cylinder" group="1" />
                            <site name="gripper0_right_ee_z" pos="0 0 0.1" size="0.005 .1" quat="1 0 0 0" rgba="0 0 1 0" type="cylinder" group="1" />
                            <site name="gripper0_right_grip_site_cylinder" pos="0 0 0" size="0.005 10" rgba="0 1 0 0.3" type="cylinder" group="1" />
                          </body>
                          <body name="gripper0_right_left_outer_knuckle" pos="0.030601 2.43684e-05 -0.11643" quat="-0.64507 0.290316 -0.290085 0.644556">
                            <inertial pos="0.000163875 0.0458404 0.0117804" quat="0.8813679942155604 0.47242299689947637 -0.002445099983952749 -0.000996121993462427" mass="0.0311462" diaginertia="2.96023e-05 2.79814e-05 4.39017e-06" />
                            <joint name="gripper0_right_finger_joint" pos="0 0 0" axis="-1 0 0" limited="true" range="0 0.7" />
                            <geom type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_left_outer_finger_collision" contype="0" conaffinity="2" size="0.008373361936559498 0.0135076781026635 0.049225619081460406" pos="-0.00022499109222698504 0.05854497798807125 0.010181863751964905" quat="0.5730193844177698 0.4143051835078599 -0.41454843108007094 0.5728434326140546" />
                            <body name="gripper0_right_left_inner_finger" pos="0 0.0999754 -0.00221853" quat="0.935013 -0.354613 0 0">
                              <inertial pos="0.000119314 0.0339244 -0.021841" quat="0.5454369766012996 0.4301969815449801 -0.442937980998404 0.5667759756858779" mass="0.0261503" diaginertia="1.62408e-05 1.59131e-05 2.38936e-06" />
                              <joint name="gripper0_right_left_inner_finger_joint" pos="0 0 0" axis="1 0 0" limited="true" range="-0.8757 0.8757" />
                              <geom type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_left_inner_finger_collision" contype="0" conaffinity="2" size="0.007500000298023234 0.013227465811081635 0.02801108300250424" pos="-0.00019999826326966288 0.018113314335948053 -0.014530193234795846" quat="0.8221512300471558 0.5692691410325612 0.0 0.0" />
                              <geom size="0.015 0.035 0.00375" pos="0 0.0457554 -0.0272203" type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_left_fingertip_collision" solref="0.01 0.25" contype="0" conaffinity="2" />
                              <geom size="0.014 0.033 0.001" pos="0 0.045 -0.031" type="box" group="0" name="gripper0_right_left_fingerpad_collision" rgba="0 0 0.5 1" contype="0" conaffinity="3" />
                            </body>
                          </body>
                          <body name="gripper0_right_left_inner_knuckle" pos="0.0127 1.01133e-05 -0.122945" quat="-0.64507 0.290316 -0.290085 0.644556">
                            <inertial pos="0.000123012 0.0507851 0.00103969" quat="0.4972028365905855 0.5024958348510022 -0.5079428330608057 0.49222083822795637" mass="0.0271177" diaginertia="2.83809e-05 2.61936e-05 2.81319e-06" />
                            <joint name="gripper0_right_left_inner_knuckle_joint" pos="0 0 0" axis="1 0 0" limited="true" range="-0.8757 0.8757" />
                          </body>
                          <body name="gripper0_right_right_outer_knuckle" pos="-0.030601 -2.43684e-05 -0.11643" quat="0.644556 -0.290085 -0.290316 0.64507">
                            <inertial pos="0.000163875 0.0458404 0.0117804" quat="0.8813679942155604 0.47242299689947637 -0.002445099983952749 -0.000996121993462427" mass="0.0311462" diaginertia="2.96023e-05 2.79814e-05 4.39017e-06" />
                            <joint name="gripper0_right_right_outer_knuckle_joint" pos="0 0 0" axis="1 0 0" limited="true" range="-0.725 0.725" />
                            <geom type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_right_outer_finger_collision" contype="0" conaffinity="2" size="0.008373361936559498 0.0135076781026635 0.049225619081460406" pos="-0.00022499109222698504 0.05854497798807125 0.010181863751964905" quat="0.5730193844177698 0.4143051835078599 -0.41454843108007094 0.5728434326140546" />
                            <body name="gripper0_right_right_inner_finger" pos="0 0.0999754 -0.00221853" quat="0.935013 -0.354613 0 0">
                              <inertial pos="0.000119314 0.0339244 -0.021841" quat="0.5454369766012996 0.4301969815449801 -0.442937980998404 0.5667759756858779" mass="0.0261503" diaginertia="1.62408e-05 1.59131e-05 2.38936e-06" />
                              <joint name="gripper0_right_right_inner_finger_joint" pos="0 0 0" axis="1 0 0" limited="true" range="-0.8757 0.8757" />
                              <geom type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_right_inner_finger_collision" contype="0" conaffinity="2" size="0.007500000298023234 0.013227465811081635 0.02801108300250424" pos="-0.00019999826326966288 0.018113314335948053 -0.014530193234795846" quat="0.8221512300471558 0.5692691410325612 0.0 0.0" />
                              <geom size="0.015 0.035 0.00375" pos="0 0.0457554 -0.0272203" type="box" group="0" rgba="0 0 0.5 1" name="gripper0_right_right_fingertip_collision" solref="0.01 0.25" contype="0" conaffinity="2" />
                              <geom size="0.014 0.033 0.001" pos="0 0.045 -0.031" type="box" group="0" name="gripper0_right_right_fingerpad_collision" rgba="0 0 0.5 1" contype="0" conaffinity="3" />
                            </body>
                          </body>
                          <body name="gripper0_right_right_inner_knuckle" pos="-0.0127 -1.01133e-05 -0.122945" quat="-0.644556 0.290085 0.290316 -0.64507">
                            <inertial pos="0.000123012 0.0507851 0.00103969" quat="0.4972028365905855 0.5024958348510022 -0.5079428330608057 0.49222083822795637" mass="0.0271177" diaginertia="2.83809e-05 2.61936e-05 2.81319e-06" />
                            <joint name="gripper0_right_right_inner_knuckle_joint" pos="0 0 0" axis="1 0 0" limited="true" range="-0.8757 0.8757" />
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
    <tendon name="gripper0_right_finger2_12_cpl" tendon1="gripper0_right_finger2_12_cpl" />
    <tendon name="gripper0_right_finger2_23_cpl" tendon1="gripper0_right_finger2_23_cpl" />
    <tendon name="gripper0_right_finger1_12_cpl" tendon1="gripper0_right_finger1_12_cpl" />
    <tendon name="gripper0_right_finger1_23_cpl" tendon1="gripper0_right_finger1_23_cpl" />
  </equality>
  <sensor>
    <force name="gripper0_right_force_ee" site="gripper0_right_ft_frame" />
    <torque name="gripper0_right_torque_ee" site="gripper0_right_ft_frame" />
  </sensor>
  <tendon>
    <fixed name="gripper0_right_finger2_12_cpl" range="0 1" limited="true">
      <joint joint="gripper0_right_finger_joint" coef="1" />
      <joint joint="gripper0_right_left_inner_finger_joint" coef="1.5" />
    </fixed>
    <fixed name="gripper0_right_finger2_23_cpl" range="0 1" limited="true">
      <joint joint="gripper0_right_left_inner_finger_joint" coef="1" />
      <joint joint="gripper0_right_left_inner_knuckle_joint" coef="3.5" />
    </fixed>
    <fixed name="gripper0_right_finger1_12_cpl" range="0 1" limited="true">
      <joint joint="gripper0_right_right_outer_knuckle_joint" coef="1" />
      <joint joint="gripper0_right_right_inner_finger_joint" coef="-1.5" />
    </fixed>
    <fixed name="gripper0_right_finger1_23_cpl" range="0 1" limited="true">
      <joint joint="gripper0_right_right_inner_finger_joint" coef="1" />
      <joint joint="gripper0_right_right_inner_knuckle_joint" coef="3.5" />
    </fixed>
  </tendon>
  <contact />
  <keyframe>
    <key name="init" qpos="0.0 0.65 0.0 -1.89 0.0 0.6 0.0 0.012 0.065 0.065 -0.012 0.065 0.065 0.0 0.0" />
  </keyframe>
</mujoco>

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
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="robot0_right_j0" name="robot0_torq_right_j0" />
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="robot0_right_j1" name="robot0_torq_right_j1" />
    <motor ctrllimited="true" ctrlrange="-40.0 40.0" joint="robot0_right_j2" name="robot0_torq_right_j2" />
    <motor ctrllimited="true" ctrlrange="-40.0 40.0" joint="robot0_right_j3" name="robot0_torq_right_j3" />
    <motor ctrllimited="true" ctrlrange="-9.0 9.0" joint="robot0_right_j4" name="robot0_torq_right_j4" />
    <motor ctrllimited="true" ctrlrange="-9.0 9.0" joint="robot0_right_j5" name="robot0_torq_right_j5" />
    <motor ctrllimited="true" ctrlrange="-9.0 9.0" joint="robot0_right_j6" name="robot0_torq_right_j6" />
    <position ctrllimited="true" ctrlrange="-0.0115 0.020833" joint="gripper0_right_r_finger_joint" kp="1000" name="gripper0_right_gripper_r_finger_joint" forcelimited="true" forcerange="-20 20" />
    <position ctrllimited="true" ctrlrange="-0.020833 0.0115" joint="gripper0_right_l_finger_joint" kp="1000" name="gripper0_right_gripper_l_finger_joint" forcelimited="true" forcerange="-20 20" />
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
      <body name="robot0_right_arm_base_link" pos="0 0 0">
        <inertial pos="-0.0006241 -2.8025e-05 0.065404" quat="-0.20928498877238386 0.6744409638179293 0.22733498780404657 0.6705579640262425" mass="2.0687" diaginertia="0.00740351 0.00681776 0.00672942" />
        <site name="robot0_right_center" pos="0 0 0" size="0.01" rgba="1 0.3 0.3 1" group="2" />
        <body name="robot0_right_l0" pos="0 0 0.08">
          <inertial pos="0.024366 0.010969 0.14363" quat="0.8948233356826679 0.008999583376090046 -0.170275063876729 0.412573154772067" mass="5.3213" diaginertia="0.0651588 0.0510944 0.0186218" />
          <joint axis="0 0 1" limited="true" name="robot0_right_j0" pos="0 0 0" range="-3.0503 3.0503" frictionloss="0.1" damping="0.1" armature="5.0" />
          <body name="robot0_head" pos="0 0 0.2965">
            <inertial pos="0.0053207 -2.6549e-05 0.1021" quat="0.999993326518511 7.084052313089649e-05 -0.0035985711750079435 -0.0006262472044826693" mass="1.5795" diaginertia="0.0118334 0.00827089 0.00496574" />
            <body name="robot0_screen" pos="0.03 0 0.105" quat="0.5 0.5 0.5 0.5">
              <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.0001" diaginertia="1e-08 1e-08 1e-08" />
            </body>
            <body name="robot0_head_camera" pos="0.0228027 0 0.216572" quat="0.342813 -0.618449 0.618449 -0.342813">
              <inertial pos="0.0228027 0.0 0.216572" quat="0.34281302791526597 -0.6184490503603083 0.6184490503603083 -0.34281302791526597" mass="0.0" diaginertia="0.0 0.0 0.0" />
            </body>
          </body>
          <body name="robot0_right_torso_itb" pos="-0.055 0 0.22" quat="0.707107 0 -0.707107 0">
            <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.0001" diaginertia="1e-08 1e-08 1e-08" />
          </body>
          <body name="robot0_right_l1" pos="0.081 0.05 0.237" quat="0.5 -0.5 0.5 0.5">
            <inertial pos="-0.0030849 -0.026811 0.092521" quat="0.4248880189998964 0.89198703988736 0.13236400591897698 -0.07942960355188702" mass="4.505" diaginertia="0.0224339 0.0221624 0.0097097" />
            <joint axis="0 0 1" limited="true" name="robot0_right_j1" pos="0 0 0" range="-3.8095 2.2736" frictionloss="0.1" damping="0.1" armature="2.5" />
            <body name="robot0_right_l2" pos="0 -0.14 0.1425" quat="0.707107 0.707107 0 0">
              <inertial pos="-0.00016044 -0.014967 0.13582" quat="0.7078312356222993 -0.05247611746820829 0.051600717176805734 0.7025372338600362" mass="1.745" diaginertia="0.0257928 0.025506 0.00292515" />
              <joint axis="0 0 1" limited="true" name="robot0_right_j2" pos="0 0 0" range="-3.0426 3.0426" frictionloss="0.1" damping="0.1" armature="1.6666666666666667" />
              <body name="robot0_right_l3" pos="0 -0.042 0.26" quat="0.707107 -0.707107 0 0">
                <inertial pos="-0.0048135 -0.0281 -0.084154" quat="0.9029988484727379 0.3853909353296703 -0.0880900852180881 0.16824697176740255" mass="2.5097" diaginertia="0.0102404 0.0096997 0.00369622" />
                <joint axis="0 0 1" limited="true" name="robot0_right_j3" pos="0 0 0" range="-3.0439 3.0439" frictionloss="0.1" damping="0.1" armature="1.25" />
                <body name="robot0_right_l4" pos="0 -0.125 -0.1265" quat="0.707107 0.707107 0 0">
                  <inertial pos="-0.0018844 0.0069001 0.1341" quat="0.8036124544138163 0.031257017674714484 -0.029833416869719652 0.5935823356493706" mass="1.1136" diaginertia="0.0136549 0.0135493 0.00127353" />
                  <joint axis="0 0 1" limited="true" name="robot0_right_j4" pos="0 0 0" range="-2.9761 2.9761" frictionloss="0.1" damping="0.1" armature="1.0" />
                  <body name="robot0_right_arm_itb" pos="-0.055 0 0.075" quat="0.707107 0 -0.707107 0">
                    <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.0001" diaginertia="1e-08 1e-08 1e-08" />
                  </body>
                  <body name="robot0_right_l5" pos="0 0.031 0.275" quat="0.707107 -0.707107 0 0">
                    <inertial pos="0.0061133 -0.023697 0.076416" quat="0.404075870002859 0.9134997061137303 0.04731248477887889 0.0015833494906132184" mass="1.5625" diaginertia="0.00474131 0.00422857 0.00190672" />
                    <joint axis="0 0 1" limited="true" name="robot0_right_j5" pos="0 0 0" range="-2.9761 2.9761" damping="0.2" frictionloss="0.1" armature="0.8333333333333334" />
                    <body name="robot0_right_hand_camera" pos="0.039552 -0.033 0.0695" quat="0.707107 0 0.707107 0">
                      <inertial pos="0.039552 -0.033 0.0695" quat="0.7071067811865475 0.0 0.7071067811865475 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                    </body>
                    <body name="robot0_right_wrist" pos="0 0 0.10541" quat="0.707107 0.707107 0 0">
                      <inertial pos="0.0 0.0 0.10541" quat="0.7071067811865475 0.7071067811865475 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                    </body>
                    <body name="robot0_right_l6" pos="0 -0.11 0.1053" quat="0.0616248 0.06163 -0.704416 0.704416">
                      <inertial pos="-8.0726e-06 0.0085838 -0.0049566" quat="0.4790438215856708 0.5156358079574088 -0.513068808913458 0.4913218170128735" mass="0.3292" diaginertia="0.000360258 0.000311068 0.000214974" />
                      <joint axis="0 0 1" limited="true" name="robot0_right_j6" pos="0 0 0" range="-4.7124 4.7124" damping="0.1" frictionloss="0.1" armature="0.7142857142857143" />
                      <body name="robot0_right_hand" pos="0 0 0.024" quat="0.707105 0 0 0.707108">
                        <inertial pos="0.0 0.0 0.024" quat="0.7071052811843601 0.0 0.0 0.707108281185553" mass="0.0" diaginertia="0.0 0.0 0.0" />
                        <camera mode="fixed" name="robot0_eye_in_hand" pos="0.05 0 0" quat="0 0.707108 0.707108 0" fovy="75" />
                        <body name="gripper0_right_gripper_base" pos="0 0 0">
                          <inertial pos="0.0 0.0 0.0" quat="-0.5 0.5 0.5 0.5" mass="0.3" diaginertia="3e-08 2e-08 2e-08" />
                          <site name="gripper0_right_ft_frame" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 1" type="sphere" group="1" />
                          <body name="gripper0_right_eef" pos="0 0 0.109" quat="0.707105 0 0 -0.707105">
                            <inertial pos="0.0 0.0 0.109" quat="0.7071067811865475 0.0 0.0 -0.7071067811865475" mass="0.0" diaginertia="0.0 0.0 0.0" />
                            <site name="gripper0_right_grip_site" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 0.5" type="sphere" group="1" />
                            <site name="gripper0_right_ee_x" pos="0.1 0 0" size="0.005 .1" quat="0.707105  0 0.707108 0 " rgba="1 0 0 0" type="cylinder" group="1" />
                            <site name="gripper0_right_ee_y" pos="0 0.1 0" size="0.005 .1" quat="0.707105 0.707108 0 0" rgba="0 1 0 0" type="cylinder" group="1" />
                            <site name="gripper0_right_ee_z" pos="0 0 0.1" size="0.005 .1" quat="1 0 0 0" rgba="0 0 1 0" type="cylinder" group="1" />
                            <site name="gripper0_right_grip_site_cylinder" pos="0 0 0" size="0.005 10" rgba="0 1 0 0.3" type="cylinder" group="1" />
                          </body>
                          <body name="gripper0_right_l_finger" pos="0 0.01 0.0444">
                            <inertial pos="0.0 0.0 0.0" quat="0.0 0.0 0.0 -1.0" mass="0.02" diaginertia="0.01 0.01 0.01" />
                            <joint name="gripper0_right_l_finger_joint" pos="0 0 0" axis="0 1 0" type="slide" limited="true" range="-0.0115 0.020833" damping="100" armature="1.0" frictionloss="1.0" />
                            <geom size="0.005 0.00675 0.0375" pos="0 0.01725 0.04" quat="0 0 0 -1" type="box" group="0" conaffinity="2" contype="0" name="gripper0_right_l_finger_g0" friction="0 0 0" rgba="0 0 0.5 1" />
                            <geom size="0.005 0.025 0.0085" pos="-0.005 -0.003 0.0083" quat="0 0 0 -1" type="box" group="0" conaffinity="2" contype="0" name="gripper0_right_l_finger_g1" friction="0 0 0" rgba="0 0 0.5 1" />
                            <body name="gripper0_right_l_finger_tip" pos="0 0.01725 0.075">
                              <inertial pos="0.0 0.0 0.0" quat="0.0 0.0 0.0 1.0" mass="0.01" diaginertia="0.01 0.01 0.01" />
                              <geom size="0.004 0.004 0.0185" pos="0 -0.0045 -0.015" quat="0 0 0 -1" type="box" group="0" conaffinity="2" contype="0" name="gripper0_right_l_fingertip_g0" friction="0 0 0" rgba="0 0 0.5 1" />
                              <geom size="0.0035 0.004 0.0165" pos="0 -0.0047 -0.017" type="box" conaffinity="3" contype="0" name="gripper0_right_l_fingerpad_g0" friction="0 0 0" rgba="0 0 0.5 1" />
                            </body>
                          </body>
                          <body name="gripper0_right_r_finger" pos="0 -0.01 0.0444">
                            <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.02" diaginertia="0.01 0.01 0.01" />
                            <joint name="gripper0_right_r_finger_joint" pos="0 0 0" axis="0 1 0" type="slide" limited="true" range="-0.020833 0.0115" damping="100" armature="1.0" frictionloss="1.0" />
                            <geom size="0.005 0.00675 0.0375" pos="0 -0.01725 0.04" type="box" group="0" conaffinity="2" contype="0" name="gripper0_right_r_finger_g0" friction="0 0 0" rgba="0 0 0.5 1" />
                            <geom size="0.005 0.025 0.0085" pos="0.005 0.003 0.0083" type="box" group="0" conaffinity="2" contype="0" name="gripper0_right_r_finger_g1" friction="0 0 0" rgba="0 0 0.5 1" />
                            <body name="gripper0_right_r_finger_tip" pos="0 -0.01725 0.075">
                              <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.01" diaginertia="0.01 0.01 0.01" />
                              <geom size="0.004 0.004 0.0185" pos="0 0.0045 -0.015" type="box" group="0" conaffinity="2" contype="0" name="gripper0_right_r_fingertip_g0" friction="0 0 0" rgba="0 0 0.5 1" />
                              <geom size="0.0035 0.004 0.0165" pos="0 0.0047 -0.017" type="box" conaffinity="3" contype="0" name="gripper0_right_r_fingerpad_g0" friction="0 0 0" rgba="0 0 0.5 1" />
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                  <body name="robot0_right_l4_2" pos="0 0 0">
                    <inertial pos="1e-08 1e-08 1e-08" quat="0.8204732553337782 0.33985110576270017 -0.17592005474685732 0.4247081321704654" mass="1e-08" diaginertia="1e-08 1e-08 1e-08" />
                  </body>
                </body>
              </body>
              <body name="robot0_right_l2_2" pos="0 0 0">
                <inertial pos="1e-08 1e-08 1e-08" quat="0.8204732553337782 0.33985110576270017 -0.17592005474685732 0.4247081321704654" mass="1e-08" diaginertia="1e-08 1e-08 1e-08" />
              </body>
            </body>
            <body name="robot0_right_l1_2" pos="0 0 0">
              <inertial pos="1e-08 1e-08 1e-08" quat="0.8204732553337782 0.33985110576270017 -0.17592005474685732 0.4247081321704654" mass="1e-08" diaginertia="1e-08 1e-08 1e-08" />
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
  <tendon />
  <contact />
  <keyframe>
    <key name="init" qpos="0.0 -1.18 0.0 2.18 0.0 0.57 -1.57 0.020833 -0.020833 0.0 0.0" />
  </keyframe>
</mujoco>

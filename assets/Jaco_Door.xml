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
    <motor ctrllimited="true" ctrlrange="-30.5 30.5" joint="robot0_j2s7s300_joint_1" name="robot0_torq_j1" />
    <motor ctrllimited="true" ctrlrange="-30.5 30.5" joint="robot0_j2s7s300_joint_2" name="robot0_torq_j2" />
    <motor ctrllimited="true" ctrlrange="-30.5 30.5" joint="robot0_j2s7s300_joint_3" name="robot0_torq_j3" />
    <motor ctrllimited="true" ctrlrange="-30.5 30.5" joint="robot0_j2s7s300_joint_4" name="robot0_torq_j4" />
    <motor ctrllimited="true" ctrlrange="-30.5 30.5" joint="robot0_j2s7s300_joint_5" name="robot0_torq_j5" />
    <motor ctrllimited="true" ctrlrange="-6.8 6.8" joint="robot0_j2s7s300_joint_6" name="robot0_torq_j6" />
    <motor ctrllimited="true" ctrlrange="-6.8 6.8" joint="robot0_j2s7s300_joint_7" name="robot0_torq_j7" />
    <position name="gripper0_right_thumb" ctrllimited="true" kp="20" joint="gripper0_right_joint_thumb" ctrlrange="0 1.51" forcelimited="true" forcerange="-0.3 0.3" />
    <position name="gripper0_right_index" ctrllimited="true" kp="20" joint="gripper0_right_joint_index" ctrlrange="0 1.51" forcelimited="true" forcerange="-0.3 0.3" />
    <position name="gripper0_right_pinky" ctrllimited="true" kp="20" joint="gripper0_right_joint_pinky" ctrlrange="0 1.51" forcelimited="true" forcerange="-0.3 0.3" />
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
      <body name="robot0_j2s7s300_link_0" pos="0 0 0">
        <inertial pos="0.0 0.0 0.05" quat="1.0 0.0 0.0 0.0" mass="4.0" diaginertia="0.4 0.4 0.4" />
        <site name="robot0_right_center" pos="0 0 0" size="0.01" rgba="1 0.3 0.3 1" group="2" />
        <body name="robot0_j2s7s300_link_1" pos="0 0 0.15675" quat="0 0 1 0">
          <inertial pos="0.0 -0.002 -0.0605" quat="1.0 0.0 0.0 0.0" mass="0.7477" diaginertia="0.00152032 0.00152032 0.00059816" />
          <joint name="robot0_j2s7s300_joint_1" pos="0 0 0" axis="0 0 1" limited="true" range="-6.28319 6.28319" damping="0.1" frictionloss="0.01" armature="5.0" />
          <body name="robot0_j2s7s300_link_2" pos="0 0.0016 -0.11875" quat="0 0 -0.707107 0.707107">
            <inertial pos="0.0 -0.103563 0.0" quat="0.7071067811865475 0.7071067811865475 0.0 0.0" mass="0.8447" diaginertia="0.00247074 0.00247074 0.000380115" />
            <joint name="robot0_j2s7s300_joint_2" pos="0 0 0" axis="0 0 1" limited="true" range="0.820305 5.46288" damping="0.1" frictionloss="0.01" armature="2.5" />
            <body name="robot0_j2s7s300_link_3" pos="0 -0.205 0" quat="0.707107 -0.707107 0 0">
              <inertial pos="0.0 0.0 -0.102245" quat="1.0 0.0 0.0 0.0" mass="0.8447" diaginertia="0.00247074 0.00247074 0.000380115" />
              <joint name="robot0_j2s7s300_joint_3" pos="0 0 0" axis="0 0 1" limited="true" range="-6.28319 6.28319" damping="0.1" frictionloss="0.01" armature="1.6666666666666667" />
              <body name="robot0_j2s7s300_link_4" pos="0 0 -0.205" quat="0 0 0.707107 0.707107">
                <inertial pos="0.0 0.081 -0.0086" quat="0.7071067811865475 0.7071067811865475 0.0 0.0" mass="0.6763" diaginertia="0.00142022 0.00142022 0.000304335" />
                <joint name="robot0_j2s7s300_joint_4" pos="0 0 0" axis="0 0 1" limited="true" range="0.523599 5.75959" damping="0.1" frictionloss="0.01" armature="1.25" />
                <body name="robot0_j2s7s300_link_5" pos="0 0.2073 -0.0114" quat="0 0 -0.707107 0.707107">
                  <inertial pos="0.0 0.00288489 -0.0541933" quat="1.0 0.0 0.0 0.0" mass="0.463" diaginertia="0.000432132 0.000432132 9.26e-05" />
                  <joint name="robot0_j2s7s300_joint_5" pos="0 0 0" axis="0 0 1" limited="true" range="-6.28319 6.28319" damping="0.1" frictionloss="0.01" armature="1.0" />
                  <body name="robot0_j2s7s300_link_6" pos="0 0 -0.10375" quat="0 0 0.707107 0.707107">
                    <inertial pos="0.0 0.0497209 -0.00285628" quat="0.7071067811865475 0.7071067811865475 0.0 0.0" mass="0.463" diaginertia="0.000432132 0.000432132 9.26e-05" />
                    <joint name="robot0_j2s7s300_joint_6" pos="0 0 0" axis="0 0 1" limited="true" range="1.13446 5.14872" damping="0.01" frictionloss="0.01" armature="0.8333333333333334" />
                    <body name="robot0_j2s7s300_link_7" pos="0 0.10375 0" quat="0 0 -0.707107 0.707107">
                      <inertial pos="0.0 0.0 -0.06" quat="0.5 0.5 -0.5 0.5" mass="1e-06" diaginertia="1e-06 1e-06 1e-06" />
                      <joint name="robot0_j2s7s300_joint_7" pos="0 0 0" axis="0 0 1" limited="true" range="-6.28319 6.28319" damping="0.01" frictionloss="0.01" armature="0.7142857142857143" />
                      <body name="robot0_right_hand" pos="0 0 0" quat="0 1 0 0">
                        <inertial pos="0.0 0.0 0.0" quat="0.0 1.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                        <camera mode="fixed" name="robot0_eye_in_hand" pos="0.08 0 0" quat="0 0.707108 0.707108 0" fovy="75" />
                        <body name="gripper0_right_right_gripper" pos="0 0 0">
                          <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="1e-06" diaginertia="1e-08 1e-08 1e-08" />
                          <body name="gripper0_right_palm" pos="0 0 0" quat="0 -1 0 0">
                            <inertial pos="0.0 0.0 -0.06" quat="0.5 0.5 -0.5 0.5" mass="0.99" diaginertia="0.0005816 0.000345324 0.000345324" />
                            <site name="gripper0_right_ft_frame" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 1" type="sphere" group="1" />
                            <body name="gripper0_right_eef" pos="0 0 -0.1775" quat="0 0.707105 0.707108 0 ">
                              <inertial pos="0.0 0.0 -0.1775" quat="0.0 0.7071052811843601 0.707108281185553 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                              <site name="gripper0_right_grip_site" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 0.5" type="sphere" group="1" />
                              <site name="gripper0_right_ee_x" pos="0.1 0 0" size="0.005 .1" quat="0.707105  0 0.707108 0 " rgba="1 0 0 0" type="cylinder" group="1" />
                              <site name="gripper0_right_ee_y" pos="0 0.1 0" size="0.005 .1" quat="0.707105 0.707108 0 0" rgba="0 1 0 0" type="cylinder" group="1" />
                              <site name="gripper0_right_ee_z" pos="0 0 0.1" size="0.005 .1" quat="1 0 0 0" rgba="0 0 1 0" type="cylinder" group="1" />
                              <site name="gripper0_right_grip_site_cylinder" pos="0 0 0" size="0.005 10" rgba="0 1 0 0.3" type="cylinder" group="1" />
                            </body>
                          </body>
                          <body name="gripper0_right_thumb_proximal" pos="0.002786 -0.03126 0.114668" quat="0.95922726  0.262085 0.02762996 -0.10213274">
                            <inertial pos="0.022 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.01" diaginertia="7.89997e-07 7.89997e-07 8e-08" />
                            <joint name="gripper0_right_joint_thumb" pos="0 0 0" axis="1 0 0" ref="1.1" limited="true" range="0 1.51" damping="0.15" />
                            <geom name="gripper0_right_thumb_proximal_collision" type="box" group="0" friction="1 0.5 0.01" rgba="0 0 0.5 1" contype="0" conaffinity="2" size="0.013242319818302511 0.011471078731119664 0.028976102759882088" pos="2.06737493392961e-06 -0.008064690775029595 0.02161678991797313" quat="0.7071064526889104 0.0007497038663603628 -0.0006815905713896675 0.7071063837529075" />
                            <body name="gripper0_right_thumb_distal" pos="0 -0.003 0.044">
                              <inertial pos="0.022 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.01" diaginertia="7.89997e-07 7.89997e-07 8e-08" />
                              <joint name="gripper0_right_joint_thumb_distal" pos="0 0 0" axis="-1 0 0" ref="-0.5" limited="true" range="0 2" damping="0.1" />
                              <geom name="gripper0_right_thumb_distal_collision" type="box" group="0" friction="1 0.5 0.01" rgba="0 0 0.5 1" contype="0" conaffinity="2" size="0.010053697136333271 0.011250000447034869 0.026570650265344872" pos="1.6462542454790926e-06 -0.004601557527676351 0.017090304334895258" quat="0.7071058350468915 0.001224851163693974 -0.0011567379304231462 0.7071057203414693" />
                              <geom type="box" group="0" pos="0 -0.003 0.021" quat="0.9914449 0.1305262 0 0" size="0.01 0.005 0.02" name="gripper0_right_thumb_tip_collision" solref="0.01 0.25" friction="2 0.05 0.001" rgba="0 0 0.5 1" contype="0" conaffinity="2" />
                              <geom type="box" group="0" pos="0 0.0015 0.023" quat="0.9914449 0.1305262 0 0" size="0.008 0.001 0.018" name="gripper0_right_thumb_pad_collision" rgba="0 0 0.5 1" contype="0" conaffinity="3" />
                            </body>
                          </body>
                          <body name="gripper0_right_index_proximal" pos="0.022256 0.027073 0.114668" quat="0.96181018 -0.25771638 0.0238668 -0.08907205">
                            <inertial pos="0.022 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.01" diaginertia="7.89997e-07 7.89997e-07 8e-08" />
                            <joint name="gripper0_right_joint_index" pos="0 0 0" axis="-1 0 0" ref="1.1" limited="true" range="0 1.51" damping="0.15" />
                            <geom name="gripper0_right_index_proximal_collision" type="box" group="0" friction="1 0.5 0.01" rgba="0 0 0.5 1" contype="0" conaffinity="2" size="0.013242319818302511 0.011471078731119664 0.028976102759882088" pos="-4.354854595044779e-06 0.008064707939043654 0.02161678317469644" quat="-0.7065427659339134 0.00043489717012462625 0.0009968451037834503 0.707669511192017" />
                            <body name="gripper0_right_index_distal" pos="0 0.003 0.044">
                              <inertial pos="0.022 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.01" diaginertia="7.89997e-07 7.89997e-07 8e-08" />
                              <joint name="gripper0_right_joint_index_distal" pos="0 0 0" axis="1 0 0" ref="-0.5" limited="true" range="0 2" damping="0.1" />
                              <geom name="gripper0_right_index_distal_collision" type="box" group="0" friction="1 0.5 0.01" rgba="0 0 0.5 1" contype="0" conaffinity="2" size="0.010053697136333271 0.011250000447034869 0.026570650265344872" pos="-6.280767436641987e-06 0.004601573366803912 0.01709029899539177" quat="-0.7065419365806036 0.0009104229378524287 0.0014716136164834026 0.707669059191068" />
                              <geom type="box" group="0" pos="0 0.003 0.021" quat="0.9914449 -0.1305262 0 0" size="0.01 0.005 0.02" name="gripper0_right_index_tip_collision" solref="0.01 0.25" friction="2 0.05 0.001" rgba="0 0 0.5 1" contype="0" conaffinity="2" />
                              <geom type="box" group="0" pos="0 -0.0015 0.023" quat="0.9914449 -0.1305262 0 0" size="0.008 0.001 0.018" name="gripper0_right_index_pad_collision" rgba="0 0 0.5 1" contype="0" conaffinity="3" />
                            </body>
                          </body>
                          <body name="gripper0_right_pinky_proximal" pos="-0.022256 0.027073 0.114816" quat="0.96181018 -0.25771638 -0.0238668 0.08907205">
                            <inertial pos="0.022 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.01" diaginertia="7.89997e-07 7.89997e-07 8e-08" />
                            <joint name="gripper0_right_joint_pinky" pos="0 0 0" axis="-1 0 0" ref="1.1" limited="true" range="0 1.51" damping="0.15" />
                            <geom name="gripper0_right_pinky_proximal_collision" type="box" group="0" friction="1 0.5 0.01" rgba="0 0 0.5 1" contype="0" conaffinity="2" size="0.013242319818302511 0.011471078731119664 0.028976102759882088" pos="-4.354854595044779e-06 0.008064707939043654 0.02161678317469644" quat="-0.7065427659339134 0.00043489717012462625 0.0009968451037834503 0.707669511192017" />
                            <body name="gripper0_right_pinky_distal" pos="0 0.003 0.044">
                              <inertial pos="0.022 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.01" diaginertia="7.89997e-07 7.89997e-07 8e-08" />
                              <joint name="gripper0_right_joint_pinky_distal" pos="0 0 0" axis="1 0 0" ref="-0.5" limited="true" range="0 2" damping="0.1" />
                              <geom name="gripper0_right_pinky_distal_collision" type="box" group="0" friction="1 0.5 0.01" rgba="0 0 0.5 1" contype="0" conaffinity="2" size="0.010053697136333271 0.011250000447034869 0.026570650265344872" pos="-6.280767436641987e-06 0.004601573366803912 0.01709029899539177" quat="-0.7065419365806036 0.0009104229378524287 0.0014716136164834026 0.707669059191068" />
                              <geom type="box" group="0" pos="0 0.003 0.021" quat="0.9914449 -0.1305262 0 0" size="0.01 0.005 0.02" name="gripper0_right_pinky_tip_collision" solref="0.01 0.25" friction="2 0.05 0.001" rgba="0 0 0.5 1" contype="0" conaffinity="2" />
                              <geom type="box" group="0" pos="0 -0.0015 0.023" quat="0.9914449 -0.1305262 0 0" size="0.008 0.001 0.018" name="gripper0_right_pinky_pad_collision" rgba="0 0 0.5 1" contype="0" conaffinity="3" />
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
    <tendon name="gripper0_right_thumb_cpl" tendon1="gripper0_right_thumb_cpl" />
    <tendon name="gripper0_right_index_12_cpl" tendon1="gripper0_right_index_12_cpl" />
    <tendon name="gripper0_right_pinky_12_cpl" tendon1="gripper0_right_pinky_12_cpl" />
  </equality>
  <sensor>
    <force name="gripper0_right_force_ee" site="gripper0_right_ft_frame" />
    <torque name="gripper0_right_torque_ee" site="gripper0_right_ft_frame" />
  </sensor>
  <tendon>
    <fixed name="gripper0_right_thumb_cpl" range="-5 5" stiffness="3.0" springlength="0.2" frictionloss="0.4" limited="true">
      <joint joint="gripper0_right_joint_thumb" coef="0.4" />
      <joint joint="gripper0_right_joint_thumb_distal" coef="-0.4" />
    </fixed>
    <fixed name="gripper0_right_index_12_cpl" range="-5 5" stiffness="3.0" springlength="0.2" frictionloss="0.4" limited="true">
      <joint joint="gripper0_right_joint_index" coef="0.4" />
      <joint joint="gripper0_right_joint_index_distal" coef="-0.4" />
    </fixed>
    <fixed name="gripper0_right_pinky_12_cpl" range="-5 5" stiffness="3.0" springlength="0.2" frictionloss="0.4" limited="true">
      <joint joint="gripper0_right_joint_pinky" coef="0.4" />
      <joint joint="gripper0_right_joint_pinky_distal" coef="-0.4" />
    </fixed>
  </tendon>
  <contact />
  <keyframe>
    <key name="init" qpos="3.192 3.68 -0.0 1.17 0.05 3.76 3.142 0.5 0.0 0.5 0.0 0.5 0.0 0.0 0.0" />
  </keyframe>
</mujoco>

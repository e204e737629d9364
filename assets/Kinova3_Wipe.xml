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
  </actuator>
  <worldbody>
    <body name="table" pos="0.15 0.0 0.875">
      <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="20.000000000000004" diaginertia="1.0708333333333335 0.4208333333333334 1.4833333333333336" />
      <geom pos="0 0 0" size="0.25 0.4 0.025" type="box" group="0" name="table_collision" friction="0.03 0.005 0.0001" rgba="0.5 0.5 0 1" contype="1" conaffinity="0" />
      <site pos="0.0 0.0 0.025" name="table_top" size="0.001 0.001 0.001" rgba="0 0 0 0" />
    </body>
    <light pos="1.0 1.0 1.5" dir="-0.2 -0.2 -1" specular="0.3 0.3 0.3" directional="true" castshadow="false" />
    <camera mode="fixed" name="frontview" pos="1.6 0.0 1.45" quat="0.56 0.43 0.43 0.56" />
    <camera mode="fixed" name="birdview" pos="-0.2 0.0 3.0" quat="0.7071 0 0 0.7071" />
    <camera mode="fixed" name="agentview" pos="0.5 0.0 1.35" quat="0.653 0.271 0.271 0.653" />
    <camera mode="fixed" name="sideview" pos="-0.05651774593317116 1.2761224129427358 1.4879572214102434" quat="0.009905065491771751 0.006877963156909582 0.5912228352893879 0.806418094001364" />
    <body mocap="true" pos="0.0 0.0 -1.0" name="left_eef_target">
      <inertial pos="0.0 0.0 -1.0" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
    </body>
    <body mocap="true" pos="0.0 0.0 -1.0" name="right_eef_target">
      <inertial pos="0.0 0.0 -1.0" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
    </body>
    <body name="robot0_base" pos="-0.41000000000000003 0.0 0.912">
      <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
      <camera mode="fixed" name="robot0_robotview" pos="1.0 0 0.4" quat="0.653 0.271 0.271 0.653" />
      <body name="robot0_fixed_base_link" pos="0 0 0">
        <inertial pos="-0.0021478829529723437 -0.0007742598514366066 0.08523241174755983" quat="0.7069873350666512 0.021388710952956913 0.0037029240103821828 0.7068930042466822" mass="1.3252427842073253" diaginertia="0.0036476331874991832 0.0035811838830136374 0.0014669884916954478" />
        <site name="robot0_right_center" pos="0 0 0" size="0.01" rgba="1 0.3 0.3 1" group="2" />
        <body name="robot0_shoulder_link" pos="0 0 0.15643" quat="-3.67321e-06 1 0 0">
          <inertial pos="-2.3e-05 -0.010364 -0.07336" quat="0.7070507380750399 0.04512458328372486 -0.04535438319859613 0.7042627391078463" mass="1.3773" diaginertia="0.00488868 0.00457 0.00135132" />
          <geom name="robot0_shoulder_link_collider" type="capsule" group="0" fromto="-3.5e-05 -0.018477 -0.116288 0.0 -0.005114 -0.052595" size="0.061777" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
          <joint name="robot0_Actuator1" pos="0 0 0" axis="0 0 1" damping="0.1" frictionloss="0.1" armature="5.0" />
          <body name="robot0_HalfArm1_Link" pos="0 0.005375 -0.12838" quat="0.707105 0.707108 0 0">
            <inertial pos="-4.4e-05 -0.09958 -0.013278" quat="0.48234803764726575 0.516286040296127 -0.5168620403410837 0.48336603772672065" mass="1.1636" diaginertia="0.0113017 0.011088 0.00102532" />
            <geom name="robot0_HalfArm1_Link_collider" type="capsule" group="0" fromto="-4e-06 -0.18102 -0.007261 3.8e-05 -0.002637 -0.028318" size="0.049648" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
            <joint name="robot0_Actuator2" pos="0 0 0" axis="0 0 1" limited="true" range="-2.41 2.41" damping="0.1" frictionloss="0.1" armature="2.5" />
            <body name="robot0_HalfArm2_Link" pos="0 -0.21038 -0.006375" quat="0.707105 -0.707108 0 0">
              <inertial pos="-4.4e-05 -0.006641 -0.117892" quat="0.7061437973926575 0.021372193867873063 -0.02091279399968444 0.7074367970216691" mass="1.1636" diaginertia="0.0111633 0.010932 0.00100671" />
              <geom name="robot0_HalfArm2_Link_collider" type="box" group="0" pos="3.5e-05 -0.008977 -0.129077" quat="-0.47897292 0.52123688 0.517399999 0.480826682" size="0.124595 0.043974 0.04185" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
              <joint name="robot0_Actuator3" pos="0 0 0" axis="0 0 1" damping="0.1" frictionloss="0.1" armature="1.6666666666666667" />
              <body name="robot0_forearm_link" pos="0 0.006375 -0.21038" quat="0.707105 0.707108 0 0">
                <inertial pos="-1.8e-05 -0.075478 -0.015006" quat="0.4836781436255858 0.5159611532118494 -0.515859153181561 0.4834551435593672" mass="0.9302" diaginertia="0.00834839 0.008147 0.000598606" />
                <geom name="robot0_forearm_link_collider" type="capsule" group="0" fromto="-3.7e-05 -0.17707 -0.009335 -0.000192 -0.00146 -0.02908" size="0.048269" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
                <joint name="robot0_Actuator4" pos="0 0 0" axis="0 0 1" limited="true" range="-2.66 2.66" damping="0.1" frictionloss="0.1" armature="1.25" />
                <body name="robot0_SphericalWrist1_Link" pos="0 -0.20843 -0.006375" quat="0.707105 -0.707108 0 0">
                  <inertial pos="1e-06 -0.009432 -0.063883" quat="0.7035584863950276 0.07074924891147437 -0.07074924891147437 0.7035584863950276" mass="0.6781" diaginertia="0.00165901 0.001596 0.000346988" />
                  <geom name="robot0_SphericalWrist1_Link_collider" type="capsule" group="0" fromto="-0.000141 -0.023845 -0.100445 2.8e-05 -0.003521 -0.034401" size="0.042392" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
                  <joint name="robot0_Actuator5" pos="0 0 0" axis="0 0 1" damping="0.1" frictionloss="0.1" armature="1.0" />
                  <body name="robot0_SphericalWrist2_Link" pos="0 0.00017505 -0.10593" quat="0.707105 0.707108 0 0">
                    <inertial pos="1e-06 -0.045483 -0.00965" quat="0.444259972348816 0.5501209657599221 -0.5501209657599221 0.444259972348816" mass="0.6781" diaginertia="0.00170087 0.001641 0.00035013" />
                    <geom name="robot0_SphericalWrist2_Link_collider" type="capsule" group="0" fromto="8.9e-05 -0.087868 0.000946 -0.000354 -0.005058 -0.027628" size="0.040341" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
                    <joint name="robot0_Actuator6" pos="0 0 0" axis="0 0 1" limited="true" range="-2.23 2.23" damping="0.01" frictionloss="0.1" armature="0.8333333333333334" />
                    <body name="robot0_Bracelet_Link" pos="0 -0.10593 -0.00017505" quat="0.707105 -0.707108 0 0">
                      <inertial pos="-0.000281 -0.011402 -0.029798" quat="0.6019612330701042 0.4066301574409247 -0.3811691475828144 0.5718432214088746" mass="0.5006" diaginertia="0.000657515 0.000586793 0.000320693" />
                      <geom name="robot0_Bracelet_Link_collider" type="box" group="0" pos="0.000717 -0.025956 -0.040089" quat="0.990876349 0.134399527 0.001126255 -0.009977984" size="0.043591 0.050476 0.017526" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
                      <joint name="robot0_Actuator7" pos="0 0 0" axis="0 0 1" damping="0.01" frictionloss="0.1" armature="0.7142857142857143" />
                      <body name="robot0_right_hand" pos="0 0 -0.0615" quat="0 0.707105 -0.707108 0">
                        <inertial pos="0.0 0.0 -0.0615" quat="0.0 0.7071052811843601 -0.707108281185553 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                        <camera mode="fixed" name="robot0_eye_in_hand" pos="0.05 0 0" quat="0 0.707108 0.707108 0" fovy="75" />
                        <body name="gripper0_right_wiping_gripper" pos="0 0 0.015" quat="0.707107 0 0 -0.707107">
                          <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.03" diaginertia="0.01 0.01 0.01" />
                          <site name="gripper0_right_ft_frame" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 1" type="sphere" group="1" />
                          <geom type="box" group="0" pos="0.055 0.02 0.0" size="0.005 0.01 0.015" name="gripper0_right_wiping_surface1a" solimp="0.2 0.9 0.01" solmix="10000" solref="0.05 1" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <geom type="box" group="0" pos="-0.055 0.02 0.0" size="0.005 0.01 0.015" name="gripper0_right_wiping_surface1g" solimp="0.2 0.9 0.01" solmix="10000" solref="0.05 1" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <geom type="sphere" group="0" pos="0.06 0.025 0.015" size="0.001" name="gripper0_right_wiping_corner1" solimp="0.0 0.1 0.01" solmix="10000" solref="1 2" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <site type="sphere" pos="0.06 0.025 0.015" size="0.001" name="gripper0_right_wiping_corner1_site" />
                          <geom type="sphere" group="0" pos="-0.06 0.025 0.015" size="0.001" name="gripper0_right_wiping_corner2" solimp="0.0 0.1 0.01" solmix="10000" solref="1 2" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <site type="sphere" pos="-0.06 0.025 0.015" size="0.001" name="gripper0_right_wiping_corner2_site" />
                          <geom type="box" group="0" pos="0.055 -0.02 0.0" size="0.005 0.01 0.015" name="gripper0_right_wiping_surface2a" solimp="0.2 0.9 0.01" solmix="10000" solref="0.05 1" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <geom type="box" group="0" pos="-0.055 -0.02 0.0" size="0.005 0.01 0.015" name="gripper0_right_wiping_surface2g" solimp="0.2 0.9 0.01" solmix="10000" solref="0.05 1" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <geom type="sphere" group="0" pos="0.06 -0.025 0.015" size="0.001" name="gripper0_right_wiping_corner3" solimp="0.0 0.1 0.01" solmix="10000" solref="1 2" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <site type="sphere" pos="0.06 -0.025 0.015" size="0.001" name="gripper0_right_wiping_corner3_site" />
                          <geom type="sphere" group="0" pos="-0.06 -0.025 0.015" size="0.001" name="gripper0_right_wiping_corner4" solimp="0.0 0.1 0.01" solmix="10000" solref="1 2" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <site type="sphere" pos="-0.06 -0.025 0.015" size="0.001" name="gripper0_right_wiping_corner4_site" />
                          <body name="gripper0_right_eef" pos="0 0 0.015" quat="1 0 0 0">
                            <inertial pos="0.0 0.0 0.015" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                            <site name="gripper0_right_grip_site" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 0.5" type="sphere" group="1" />
                            <site name="gripper0_right_ee_x" pos="0.1 0 0" size="0.005 .1" quat="0.707105  0 0.707108 0 " rgba="1 0 0 0" type="cylinder" group="1" />
                            <site name="gripper0_right_ee_y" pos="0 0.1 0" size="0.005 .1" quat="0.707105 0.707108 0 0" rgba="0 1 0 0" type="cylinder" group="1" />
                            <site name="gripper0_right_ee_z" pos="0 0 0.1" size="0.005 .1" quat="1 0 0 0" rgba="0 0 1 0" type="cylinder" group="1" />
                            <site name="gripper0_right_grip_site_cylinder" pos="0 0 0" size="0.005 10" rgba="0 1 0 0.3" type="cylinder" group="1" />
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
  </worldbody>
  <equality>
  </equality>
  <sensor>
    <force name="gripper0_right_force_ee" site="gripper0_right_ft_frame" />
    <torque name="gripper0_right_torque_ee" site="gripper0_right_ft_frame" />
    <touch name="gripper0_right_touch1" site="gripper0_right_wiping_corner1_site" />
    <touch name="gripper0_right_touch2" site="gripper0_right_wiping_corner2_site" />
    <touch name="gripper0_right_touch3" site="gripper0_right_wiping_corner3_site" />
    <touch name="gripper0_right_touch4" site="gripper0_right_wiping_corner4_site" />
  </sensor>
  <tendon />
  <contact />
  <keyframe>
    <key name="init" qpos="0.0 0.65 0.0 1.89 0.0 0.6 -1.5707963267948966" />
  </keyframe>
</mujoco>

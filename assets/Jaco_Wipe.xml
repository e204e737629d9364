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
      <body name="robot0_j2s7s300_link_0" pos="0 0 0">
        <inertial pos="0.0 0.0 0.05" quat="1.0 0.0 0.0 0.0" mass="4.0" diaginertia="0.4 0.4 0.4" />
        <site name="robot0_right_center" pos="0 0 0" size="0.01" rgba="1 0.3 0.3 1" group="2" />
        <body name="robot0_j2s7s300_link_1" pos="0 0 0.15675" quat="0 0 1 0">
          <inertial pos="0.0 -0.002 -0.0605" quat="1.0 0.0 0.0 0.0" mass="0.7477" diaginertia="0.00152032 0.00152032 0.00059816" />
          <geom name="robot0_j2s7s300_link_1_collider" type="capsule" group="0" fromto="-2.2e-05 -0.027893 -0.110463 -0.000383 -9e-05 -0.033684" size="0.047118" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
          <joint name="robot0_j2s7s300_joint_1" pos="0 0 0" axis="0 0 1" limited="true" range="-6.28319 6.28319" damping="0.1" frictionloss="0.01" armature="5.0" />
          <body name="robot0_j2s7s300_link_2" pos="0 0.0016 -0.11875" quat="0 0 -0.707107 0.707107">
            <inertial pos="0.0 -0.103563 0.0" quat="0.7071067811865475 0.7071067811865475 0.0 0.0" mass="0.8447" diaginertia="0.00247074 0.00247074 0.000380115" />
            <geom name="robot0_j2s7s300_link_2_collider" type="capsule" group="0" fromto="0.001271 -0.165617 0.002118 -0.000538 -0.00625 -0.028561" size="0.046881" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
            <joint name="robot0_j2s7s300_joint_2" pos="0 0 0" axis="0 0 1" limited="true" range="0.820305 5.46288" damping="0.1" frictionloss="0.01" armature="2.5" />
            <body name="robot0_j2s7s300_link_3" pos="0 -0.205 0" quat="0.707107 -0.707107 0 0">
              <inertial pos="0.0 0.0 -0.102245" quat="1.0 0.0 0.0 0.0" mass="0.8447" diaginertia="0.00247074 0.00247074 0.000380115" />
              <geom name="robot0_j2s7s300_link_3_collider" type="capsule" group="0" fromto="0.000538 0.028686 -0.198625 -0.001271 -0.001993 -0.039258" size="0.046881" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
              <joint name="robot0_j2s7s300_joint_3" pos="0 0 0" axis="0 0 1" limited="true" range="-6.28319 6.28319" damping="0.1" frictionloss="0.01" armature="1.6666666666666667" />
              <body name="robot0_j2s7s300_link_4" pos="0 0 -0.205" quat="0 0 0.707107 0.707107">
                <inertial pos="0.0 0.081 -0.0086" quat="0.7071067811865475 0.7071067811865475 0.0 0.0" mass="0.6763" diaginertia="0.00142022 0.00142022 0.000304335" />
                <geom name="robot0_j2s7s300_link_4_collider" type="capsule" group="0" fromto="-3.5e-05 0.001006 -0.026427 -8e-05 0.168209 -0.011815" size="0.04183" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
                <joint name="robot0_j2s7s300_joint_4" pos="0 0 0" axis="0 0 1" limited="true" range="0.523599 5.75959" damping="0.1" frictionloss="0.01" armature="1.25" />
                <body name="robot0_j2s7s300_link_5" pos="0 0.2073 -0.0114" quat="0 0 -0.707107 0.707107">
                  <inertial pos="0.0 0.00288489 -0.0541933" quat="1.0 0.0 0.0 0.0" mass="0.463" diaginertia="0.000432132 0.000432132 9.26e-05" />
                  <geom name="robot0_j2s7s300_link_5_collider" type="capsule" group="0" fromto="-9.1e-05 0.029196 -0.095636 -0.000604 -0.001231 -0.026956" size="0.03813" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
                  <joint name="robot0_j2s7s300_joint_5" pos="0 0 0" axis="0 0 1" limited="true" range="-6.28319 6.28319" damping="0.1" frictionloss="0.01" armature="1.0" />
                  <body name="robot0_j2s7s300_link_6" pos="0 0 -0.10375" quat="0 0 0.707107 0.707107">
                    <inertial pos="0.0 0.0497209 -0.00285628" quat="0.7071067811865475 0.7071067811865475 0.0 0.0" mass="0.463" diaginertia="0.000432132 0.000432132 9.26e-05" />
                    <geom name="robot0_j2s7s300_link_6_collider" type="capsule" group="0" fromto="-9.1e-05 0.007989 -0.029071 -0.000604 0.076669 0.001356" size="0.03813" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
                    <joint name="robot0_j2s7s300_joint_6" pos="0 0 0" axis="0 0 1" limited="true" range="1.13446 5.14872" damping="0.01" frictionloss="0.01" armature="0.8333333333333334" />
                    <body name="robot0_j2s7s300_link_7" pos="0 0.10375 0" quat="0 0 -0.707107 0.707107">
                      <inertial pos="0.0 0.0 -0.06" quat="0.5 0.5 -0.5 0.5" mass="1e-06" diaginertia="1e-06 1e-06 1e-06" />
                      <joint name="robot0_j2s7s300_joint_7" pos="0 0 0" axis="0 0 1" limited="true" range="-6.28319 6.28319" damping="0.01" frictionloss="0.01" armature="0.7142857142857143" />
                      <body name="robot0_right_hand" pos="0 0 0" quat="0 1 0 0">
                        <inertial pos="0.0 0.0 0.0" quat="0.0 1.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                        <camera mode="fixed" name="robot0_eye_in_hand" pos="0.08 0 0" quat="0 0.707108 0.707108 0" fovy="75" />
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
    <key name="init" qpos="3.192 3.68 -0.0 1.17 0.05 3.76 3.142" />
  </keyframe>
</mujoco>
